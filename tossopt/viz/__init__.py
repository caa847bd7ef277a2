"""Playback and figures of throws: meshcat (live or as an HTML file) and matplotlib.

The only part of tossopt that imports meshcat and matplotlib; ``import tossopt`` never loads it.
Playback: ``play(plan_or_result)`` and ``save_html(plan_or_result, path)``. Figures (in
``tossopt.viz.figures``): ``joint_trajectories``, ``cost_landscape``, ``reach_map``,
``error_map``, ``robustness_bars``; the seed's cost behind ``cost_landscape`` is
``tossopt.viz.seed_cost``. Each name is loaded on first use (meshcat and matplotlib take a while to
import), so ``tossopt.viz.output`` checks a path without loading either.
"""

from __future__ import annotations

import importlib
from typing import Any

_HOMES = {
    "ThrowMotion": "motion",
    "motion_of": "motion",
    "Playback": "playback",
    "meshcat_server": "playback",
    "play": "playback",
    "save_html": "playback",
    "Camera": "scene",
    "build_scene": "scene",
    "default_camera": "scene",
    "cost_landscape": "figures",
    "error_map": "figures",
    "joint_trajectories": "figures",
    "reach_map": "figures",
    "seed_cost_grid": "seed_cost",
    "writable_file": "output",
}
_MODULES = ("figures", "motion", "output", "playback", "scene", "seed_cost")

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
    "writable_file",
]


def __getattr__(name: str) -> Any:
    if name in _HOMES:
        return getattr(importlib.import_module(f".{_HOMES[name]}", __name__), name)
    if name in _MODULES:
        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module 'tossopt.viz' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*__all__, *_MODULES, "__doc__", "__name__", "__file__", "__path__"})
