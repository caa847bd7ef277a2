"""tossopt: throw planning for a KUKA LBR iiwa with a parallel gripper.

``tossopt.plan(target, approach_angle)`` returns a checked throw within the robot's joint
limits; ``tossopt.simulate(plan)`` replays it in MuJoCo; ``tossopt.viz`` plays it back.
"""

from __future__ import annotations

from typing import Any

from .errors import InfeasibleThrow, InvalidRequest, PlanCheckFailed, TossoptError, UnknownRobot
from .robot import Limits, Robot, load_robot

__version__ = "0.1.0"

__all__ = [
    "InfeasibleThrow",
    "InvalidRequest",
    "Limits",
    "PlanCheckFailed",
    "Plan",
    "Planner",
    "Release",
    "Robot",
    "TossoptError",
    "UnknownRobot",
    "__version__",
    "load_robot",
    "plan",
    "simulate",
]


def __getattr__(name: str) -> Any:
    # The planner builds CasADi functions and MuJoCo is heavy: import them on first use.
    if name in ("plan", "Plan", "Planner", "Release"):
        from . import planner

        return getattr(planner, name)
    if name == "simulate":
        from .sim import simulate

        return simulate
    raise AttributeError(f"module 'tossopt' has no attribute {name!r}")
