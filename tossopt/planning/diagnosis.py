"""Why a request was refused: the evidence a refusal reports, and the refusal itself.

:func:`gather` solves what a refusal reports (the farthest throw at the target's heading and
height, at the requested angle and at any angle; the approach angles found to reach the target),
and :func:`diagnose` turns that evidence into an :class:`InfeasibleThrow`: a pure function of
what was found, so every figure in the message comes from a solved throw.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InfeasibleThrow
from ..validation import parse_approach_angle
from . import search
from .problem import parameters

if TYPE_CHECKING:
    from .planner import Planner

RANGE_BUDGET = 600
"""IPOPT iterations :func:`angle_range` may spend finding a throw at any angle."""
PUSH_ITER = 80
"""IPOPT's cap for each push of a found throw to the steepest or shallowest angle."""


@dataclass(frozen=True)
class Evidence:
    """What was solved for a refusal.

    Attributes:
        reach: the farthest throw [m] at the target's heading and height at the requested angle (0: none found).
        reach_any_angle: the same at any angle (``None`` where not asked: the target is within ``reach``).
        angles: ``(steepest, shallowest)`` approach angles [rad] of throws found to this target, or ``None``.
        binding: the limits at their bounds in the farthest throw, in words.
    """

    reach: float
    reach_any_angle: float | None
    angles: tuple[float, float] | None
    binding: str


def gather(planner: Planner, record: search.Record) -> Evidence:
    """Solve the farthest throws and the angle range a refusal of ``record``'s request reports."""
    target, request = record.target, record.request
    heading, distance, height = math.atan2(target[1], target[0]), math.hypot(target[0], target[1]), float(target[2])
    farthest = search.reach(planner, heading, height, request)
    any_angle = None
    if distance > farthest.distance and not (request.low <= math.radians(-88.0) and request.high >= 0.0):
        any_angle = search.reach(planner, heading, height, parse_approach_angle(None)).distance
    angles = None if any_angle is not None and distance > any_angle else angle_range(planner, record)
    binding = binding_limits(planner, farthest.solution) if farthest.solution is not None else ""
    return Evidence(farthest.distance, any_angle, angles, binding)


def angle_range(planner: Planner, record: search.Record) -> tuple[float, float] | None:
    """The steepest and shallowest approach angles [rad] of throws found to ``record.target``:
    a throw at any angle, pushed by IPOPT to either end (each end a solved, feasible throw)."""
    target = record.target
    anywhere = search.Record(parse_approach_angle(None), target, budget=RANGE_BUDGET)
    layout, problem = planner.problem.layout, planner.problem
    found = []
    for start in search.table_starts(planner, target, anywhere.request):
        if anywhere.left() is not None and anywhere.left() <= 0:  # type: ignore[operator]
            break
        params = parameters(target, math.tan(math.radians(-89.0)), 0.0, settings=problem.settings)
        solution = problem.solve(start.x, params, exact_angle=False, max_iter=search.MAX_ITER)
        anywhere.spend(solution)
        if solution.success:
            found.append(solution.x)
            break
    if not found:
        return None
    ends = []
    for objective in ("steepest", "shallowest"):
        params = parameters(target, math.tan(math.radians(-89.0)), 0.0, objective=objective,
                            settings=problem.settings)
        solution = problem.solve(found[0], params, exact_angle=False, max_iter=PUSH_ITER)
        x = solution.x if (solution.success or solution.violation < 1e-8) else found[0]
        ends.append(_approach(planner, x))
    del layout
    return (min(ends), max(ends))


def _approach(planner: Planner, x: np.ndarray) -> float:
    _, _, vz_land, horizontal = planner.problem.release(x)
    return math.atan2(float(vz_land), float(horizontal))


def binding_limits(planner: Planner, x: np.ndarray) -> str:
    """Which limits are at their bound in a solution, in words."""
    lim, problem = planner.problem.limits, planner.problem
    dq = x[problem.layout["dq"]]
    acc = float(problem.part(x, "acc"))
    words = []
    at_speed = [f"A{i + 1}" for i in np.flatnonzero(np.abs(dq) / lim.velocity > 0.995)]
    if at_speed:
        words.append("joint speed of " + ", ".join(at_speed))
    at_acc = [f"A{i + 1}" for i in np.flatnonzero(np.abs(dq) * acc / lim.acceleration > 0.995)]
    if at_acc:
        words.append("joint acceleration of " + ", ".join(at_acc))
    q_pre, q_post, _, _ = problem.stroke_of(x)
    low, high = problem.lbx[problem.layout["q"]], problem.ubx[problem.layout["q"]]
    ends = np.stack([q_pre, q_post])
    at_range = sorted({f"A{i + 1}" for i in np.flatnonzero(np.any((ends < low + 1e-4) | (ends > high - 1e-4), axis=0))})
    if at_range:
        words.append("joint range of " + ", ".join(at_range))
    return "; ".join(words) or "the combination of limits"


def diagnose(planner: Planner, record: search.Record, evidence: Evidence) -> InfeasibleThrow:
    """The refusal of ``record``'s request, from ``evidence`` (no solving here)."""
    target, request = record.target, record.request
    distance = math.hypot(target[0], target[1])
    name = f"{planner.robot.name} ({planner.robot.limits.name} limits, {planner.stroke} stroke)"
    angles = evidence.angles
    if evidence.reach <= 0:
        reason = f"no throw arrives at {request.describe()} at this heading and height"
    elif distance > evidence.reach:
        reason = (f"too far: at most {evidence.reach:.2f} m at this heading and height at {request.describe()} "
                  f"(the farthest throw found; binding: {evidence.binding})")
    elif angles is not None and not (angles[0] <= request.high and request.low <= angles[1]):
        reason = "the approach angle cannot be met at this distance"
    else:
        reason = "no throw found for this request"
    if record.budget_spent:
        reason += " within the search budget (budget=None searches without a bound)"
    parts = [f"cannot throw to target ({target[0]:.3f}, {target[1]:.3f}, {target[2]:.3f}) m "
             f"({distance:.2f} m from the base) at approach {request.describe()} with {name}: {reason}."]
    if evidence.reach_any_angle is not None and evidence.reach_any_angle > evidence.reach:
        parts.append(f"At any approach angle the farthest throw found here is {evidence.reach_any_angle:.2f} m.")
    if angles is not None:
        parts.append(f"Approach angles found to reach this target: {math.degrees(angles[0]):.1f}° to "
                     f"{math.degrees(angles[1]):.1f}°; try one in that range.")
    elif planner.robot.limits.name == "datasheet":
        parts.append("No approach angle was found that reaches this target. Try a closer target.")
    else:
        parts.append("No approach angle was found that reaches this target. Try a closer target.")
    reach = evidence.reach if evidence.reach > 0 else None
    return InfeasibleThrow(" ".join(parts), reason=reason, max_distance=reach, feasible_angles=angles,
                           budget_spent=record.budget_spent)
