"""Playback and figures of throws: meshcat (live or as an HTML file) and matplotlib.

The only part of tossopt that imports meshcat and matplotlib; ``import tossopt`` never loads it.
Playback: ``play(plan_or_result)`` and ``save_html(plan_or_result, path)``. Figures (in
``tossopt.viz.figures``, loaded on first use): ``joint_trajectories``, ``cost_landscape``,
``reach_map``, ``error_map``.
"""

from __future__ import annotations

from typing import Any

from .motion import ThrowMotion, motion_of
from .playback import Playback, meshcat_server, play, save_html
from .scene import Camera, build_scene, default_camera

_FIGURES = ("cost_landscape", "error_map", "joint_trajectories", "reach_map", "seed_cost_grid")

__all__ = [
    "Camera",
    "Playback",
    "ThrowMotion",
    "build_scene",
    "cost_landscape",
    "default_camera",
    "error_map",
    "joint_trajectories",
    "meshcat_server",
    "motion_of",
    "play",
    "reach_map",
    "save_html",
    "seed_cost_grid",
]


def __getattr__(name: str) -> Any:
    # matplotlib takes a while to import: load the figures only when one is asked for.
    if name in _FIGURES:
        from . import figures

        return getattr(figures, name)
    raise AttributeError(f"module 'tossopt.viz' has no attribute {name!r}")
