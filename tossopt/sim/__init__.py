"""Physics check of a throw plan: MuJoCo scene, arm and gripper control, release controllers.

``simulate(plan)`` replays a plan with a contact gripper and a free ball and measures where the
ball lands, the way the seed measured it. MuJoCo is imported only here, never by the planner.
"""

from __future__ import annotations

from .control import ArmController, ArmGains
from .gripper import (
    GraspMotion,
    Gripper,
    GripperSettings,
    OpeningDelay,
    ReleaseTiming,
    measure_opening_delay,
    measure_release,
)
from .perturb import PERTURBATION_KINDS, JointSensor, Perturbation
from .release import CompensatedRelease, LaunchAngleRelease
from .result import SimResult
from .scene import Scene, SceneOptions, build_scene
from .simulate import RELEASE_MODES, grasp_motion, release_load, simulate

__all__ = [
    "RELEASE_MODES",
    "ArmController",
    "ArmGains",
    "CompensatedRelease",
    "GraspMotion",
    "Gripper",
    "GripperSettings",
    "JointSensor",
    "LaunchAngleRelease",
    "OpeningDelay",
    "PERTURBATION_KINDS",
    "Perturbation",
    "ReleaseTiming",
    "Scene",
    "SceneOptions",
    "SimResult",
    "build_scene",
    "grasp_motion",
    "measure_opening_delay",
    "measure_release",
    "release_load",
    "simulate",
]
