"""Why a request was refused, in words: a pure function of what the search found.

The search (:mod:`.search`) solves the evidence (the farthest throw at the target's heading and
height, at the requested angle and at any angle; throws to the target at the steepest and the
shallowest approach angle) and tries each as a start; :func:`diagnose` only reads it.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InfeasibleThrow

if TYPE_CHECKING:
    from .search import Record
    from .starts import PlannerParts


def binding_limits(planner: PlannerParts, x: np.ndarray) -> str:
    """Which limits are at their bound in a solution, in words."""
    problem = planner.problem
    lim = problem.limits
    dq = np.asarray(x[problem.layout["q"].stop:problem.layout["dq"].stop])
    words = []
    at_speed = [f"A{i + 1}" for i in np.flatnonzero(np.abs(dq) / lim.velocity > 0.995)]
    if at_speed:
        words.append("joint speed of " + ", ".join(at_speed))
    q_pre, q_post, _, _ = problem.stroke_of(x)
    low, high = problem.lbx[problem.layout["q"]], problem.ubx[problem.layout["q"]]
    ends = np.stack([q_pre, q_post])
    at_range = sorted({f"A{i + 1}" for i in np.flatnonzero(np.any((ends < low + 1e-4) | (ends > high - 1e-4),
                                                                    axis=0))})
    if at_range:
        words.append("joint range of " + ", ".join(at_range))
    return "; ".join(words) or "the combination of limits"


def diagnose(planner: PlannerParts, record: Record) -> InfeasibleThrow:
    """The refusal of ``record``'s request, from the evidence the search put in it."""
    target, request = record.target, record.request
    distance = record.distance
    name = f"{planner.robot.name} ({planner.robot.limits.name} limits, {planner.stroke} stroke)"
    reach = record.reach.distance if record.reach is not None else 0.0
    angles = record.angles
    if reach <= 0:
        reason = f"no throw arrives at {request.describe()} at this heading and height"
    elif distance > reach:
        binding = binding_limits(planner, record.reach.solution) if record.reach and record.reach.solution is not None \
            else "the combination of limits"
        reason = (f"too far: the farthest throw found at this heading and height at {request.describe()} "
                  f"reaches {reach:.2f} m (binding: {binding})")
    elif angles is not None and not (angles[0] <= request.high and request.low <= angles[1]):
        reason = "the approach angle cannot be met at this distance"
    elif record.budget_spent:  # the evidence explains nothing, and the table's throws were cut short
        reason = "no throw found within the search budget (budget=None searches without a bound)"
    else:
        reason = "no throw found for this request"
    undecided = reason.startswith("no throw found within")
    parts = [f"cannot throw to target ({target[0]:.3f}, {target[1]:.3f}, {target[2]:.3f}) m "
             f"({distance:.2f} m from the base) at approach {request.describe()} with {name}: {reason}."]
    any_angle = record.reach_any_angle.distance if record.reach_any_angle is not None else None
    if any_angle is not None and any_angle > reach:
        parts.append(f"At any approach angle the farthest throw found here reaches {any_angle:.2f} m.")
    if angles is not None:
        parts.append(f"Approach angles found to reach this target: {math.degrees(angles[0]):.1f}° to "
                     f"{math.degrees(angles[1]):.1f}°; try one in that range.")
    elif not undecided:
        parts.append("No approach angle was found that reaches this target.")
    if angles is None and not undecided:
        relaxed = " or limits='seed' (relaxed, not physical)" if planner.robot.limits.name == "datasheet" else ""
        parts.append(f"Try a closer target{relaxed}.")
    return InfeasibleThrow(" ".join(parts), reason=reason, max_distance=reach or None, feasible_angles=angles,
                           budget_spent=undecided)
