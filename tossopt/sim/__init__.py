"""Physics check of a throw plan: MuJoCo scene, arm and gripper control, release controllers.

``simulate(plan)`` replays a plan with a contact gripper and a free ball and measures where the
ball lands, the way the seed measured it. MuJoCo is imported only here, never by the planner.
"""

from __future__ import annotations

from .control import ArmController, ArmGains
from .gripper import Gripper, GripperSettings, OpeningDelay, measure_opening_delay
from .release import CompensatedRelease, LaunchAngleRelease
from .result import SimResult
from .scene import Scene, SceneOptions, build_scene
from .simulate import RELEASE_MODES, simulate

__all__ = [
    "RELEASE_MODES",
    "ArmController",
    "ArmGains",
    "CompensatedRelease",
    "Gripper",
    "GripperSettings",
    "LaunchAngleRelease",
    "OpeningDelay",
    "Scene",
    "SceneOptions",
    "SimResult",
    "build_scene",
    "measure_opening_delay",
    "simulate",
]
