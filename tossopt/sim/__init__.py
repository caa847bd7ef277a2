"""Physics check of a throw plan: MuJoCo scene, arm and gripper control, release controllers.

``simulate(plan)`` replays a plan with a contact gripper and a free ball and measures where the
ball lands, the way the seed measured it. MuJoCo is imported only here, never by the planner.

The parts: ``scene`` (the MuJoCo model), ``control`` (the arm), ``gripper`` (the fingers),
``grasp`` (the grasp frame's motion at release), ``rig`` and ``delays`` (the release rig and the
gripper delays measured in it), ``release`` (when to open), ``perturb`` (what the cell does
differently), and ``simulate`` with its steps: ``settings``, ``rollout``, ``schedule``,
``measure``, into a ``result``.
"""

from __future__ import annotations

from .control import ArmController, ArmGains
from .delays import OpeningDelay, measure_opening_delay, measure_release
from .grasp import GraspMotion, grasp_motion, release_load
from .gripper import Gripper, GripperSettings
from .perturb import PERTURBATION_KINDS, JointSensor, Perturbation
from .release import CompensatedRelease, LaunchAngleRelease
from .result import SimResult
from .rig import ReleaseTiming
from .scene import Scene, SceneOptions, build_scene
from .settings import RELEASE_MODES
from .simulate import simulate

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
