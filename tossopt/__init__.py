"""tossopt: throw planning for robot arms with a parallel gripper (iiwa, Panda, UR5, xArm 7, any URDF).

``tossopt.plan(target, approach_angle)`` returns a checked throw within the robot's joint
limits; ``tossopt.simulate(plan)`` replays it in MuJoCo; ``tossopt.viz`` plays it back.
"""

from __future__ import annotations

import importlib
from typing import Any

from .errors import (
    InfeasibleThrow,
    InvalidRequest,
    PlanCheckFailed,
    SimulationFailed,
    TossoptError,
    UnknownRobot,
    UnsafeTrajectory,
)
from .robot import Limits, Robot, load_robot

__version__ = "0.1.0"

# The planner builds CasADi functions and MuJoCo is heavy: these load on first use.
_LAZY = {"plan": "planning.planner", "Planner": "planning.planner", "load_plan": "planning.replay",
         "Plan": "plans", "Release": "plans", "simulate": "sim"}

_SUBPACKAGES = ("viz", "sim", "eval", "checks", "planning", "baselines", "export")

__all__ = [
    "InfeasibleThrow",
    "InvalidRequest",
    "Limits",
    "PlanCheckFailed",
    "Plan",
    "Planner",
    "Release",
    "Robot",
    "SimulationFailed",
    "TossoptError",
    "UnknownRobot",
    "UnsafeTrajectory",
    "__version__",
    "load_plan",
    "load_robot",
    "plan",
    "simulate",
]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    if name in _SUBPACKAGES:  # ``tossopt.viz.save_html`` after a plain ``import tossopt``
        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module 'tossopt' has no attribute {name!r}")


def __dir__() -> list[str]:
    # The public names (the lazy ones included), not this module's imports and helpers.
    return sorted({*__all__, "__doc__", "__file__", "__name__", "__path__"})
