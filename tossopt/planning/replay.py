"""Plans saved with :meth:`tossopt.Plan.save`, planned again."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..errors import InvalidRequest
from ..plans import Plan
from .planner import get_planner


def load_plan(path: str | Path) -> Plan:
    """Replay a plan saved with :meth:`Plan.save`: the same request planned again with the
    same robot, limits and stroke, starting from the saved solution (and its multipliers).

    Raises:
        InvalidRequest: the file is missing, is not a saved plan, or names an unknown robot.
    """
    try:
        data = json.loads(Path(path).read_text())
        robot, limits, stroke = data["robot"], data["limits"], data["stroke"]
        low, high = (float(v) for v in data["approach_angle_request"])
        target, solution = data["target"], np.asarray(data["solution"], float)
        multipliers = {k: np.asarray(v, float) for k, v in data.get("multipliers", {}).items()} or None
        jitter = float(data.get("checks", {}).get("release_jitter", 0.0))
    except OSError as exc:
        raise InvalidRequest(f"cannot read a saved plan from {str(path)!r}: {exc.strerror or exc}") from None
    except (ValueError, KeyError, TypeError) as exc:
        raise InvalidRequest(f"{str(path)!r} is not a plan saved by Plan.save ({type(exc).__name__}: {exc})") from None
    request: float | tuple[float, float] = low if low == high else (low, high)
    planner = get_planner(robot, limits, stroke, robust=jitter > 0)
    if multipliers is not None and {k: v.shape for k, v in multipliers.items()} != {
            "lam_x": (planner.problem.size,), "lam_g": (planner.problem.lbg.size,)}:
        multipliers = None  # saved by another version of the problem: the solution alone
    return planner.plan(target, request, initial_guess=solution, initial_multipliers=multipliers,
                        release_jitter=jitter)
