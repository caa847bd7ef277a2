"""Playback and figures of throws: meshcat (live or as an HTML file) and matplotlib.

The only part of tossopt that imports meshcat and matplotlib; ``import tossopt`` never loads it.
"""

from __future__ import annotations

from .motion import ThrowMotion, motion_of
from .playback import Camera, Playback, build_scene, default_camera, meshcat_server, play, save_html

__all__ = [
    "Camera",
    "Playback",
    "ThrowMotion",
    "build_scene",
    "default_camera",
    "meshcat_server",
    "motion_of",
    "play",
    "save_html",
]
