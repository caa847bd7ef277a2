"""What a robot can and cannot throw: the farthest throw, the approach-angle range, and why a
request fails. Used by :class:`tossopt.planner.Planner` before it raises :class:`InfeasibleThrow`.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from . import problem as pr
from .ballistics import GRAVITY
from .errors import InfeasibleThrow
from .validation import AngleRequest, check_target, parse_approach_angle

if TYPE_CHECKING:
    from .planner import Planner

REACH_MAX_ITER = 100
"""IPOPT's iteration cap for each reach solve of a quick (``thorough=False``) :func:`max_reach`."""
RANGE_SEARCH_BUDGET = 120
"""Solver iterations :func:`approach_range` gives its search for a throw at any angle."""
PUSH_MAX_ITER = 60
"""IPOPT's iteration cap for each push of :func:`approach_range` to the steepest or shallowest angle."""


def max_reach(planner: Planner, heading: float, height: float,
              approach_angle: float | tuple[float, float] | None = -math.pi / 4, *,
              thorough: bool = True) -> tuple[float, np.ndarray]:
    """The farthest horizontal distance [m] from the base axis the robot can throw to.

    The reach problem is local: the answer is the farthest of the solves from the library's
    farthest throws near this height and angle and (``thorough``, or without a library) two
    pattern starts, a lower bound of the true reach. ``thorough=False`` (the planner's own
    diagnosis) also caps IPOPT's iterations of each solve.

    Args:
        heading: direction from the base [rad]. height: target height [m].
        approach_angle: as in :func:`plan`.

    Returns:
        ``(distance, x)``: the distance (0.0 if nothing was found) and the solution vector.
    """
    request = parse_approach_angle(approach_angle)
    base = np.array([0.0, 0.0, float(height)])
    params = pr.parameters(base, request.tan_low, request.tan_high, heading=heading, **planner.release_settings,
                           objective="reach")
    best, best_x = 0.0, np.zeros(pr.N_X)
    probe = np.array([2.0 * math.cos(heading), 2.0 * math.sin(heading), float(height)])
    far = np.array([40.0 * math.cos(heading), 40.0 * math.sin(heading), float(height)])
    # The farthest solved throws of the library first, then the pattern starts.
    starts = []
    if planner.library is not None:
        indices = planner.library.farthest(float(height), request.typical)
        starts = [s.x for s in planner.library_starts(far, request, indices)]
    if thorough or not starts:
        starts += planner.starts(probe)[:2]
    max_iter = None if thorough else REACH_MAX_ITER
    for x0 in starts:
        x0 = x0.copy()
        x0[pr.IDX_REACH] = max(float(x0[pr.IDX_REACH]), 1.0)
        x, _, ok, _, _ = planner.problem.solve(x0, params, exact_angle=request.exact, free_reach=True,
                                               max_iter=max_iter)
        # The reach objective converges slowly; any feasible point is a valid (lower) figure.
        ok = ok or planner.problem.violation(x, params, exact_angle=request.exact) < 1e-8
        if ok and x[pr.IDX_REACH] > best:
            best, best_x = float(x[pr.IDX_REACH]), x
    return best, best_x

def approach_range(planner: Planner, target: Any) -> tuple[float, float] | None:
    """The range ``(steepest, shallowest)`` of approach angles [rad] that reach ``target``.

    Found from one throw at any angle (a search of at most :data:`RANGE_SEARCH_BUDGET` solver
    iterations), pushed to either end (each push capped at :data:`PUSH_MAX_ITER` IPOPT
    iterations, so the range may come out a little narrow); ``None`` if no throw is found.
    """
    target_arr = check_target(target)
    try:
        any_angle = planner.plan(target_arr, None, diagnose=False, budget=RANGE_SEARCH_BUDGET)
    except InfeasibleThrow:
        return None
    ends = [any_angle.approach_angle]
    for objective in ("steepest", "shallowest"):
        params = pr.parameters(target_arr, math.tan(math.radians(-89.0)), 0.0, objective=objective,
                               **planner.release_settings)
        x, _, ok, _, _ = planner.problem.solve(any_angle.solution, params, exact_angle=False,
                                               max_iter=PUSH_MAX_ITER)
        # Capped: a feasible point short of the end still reaches the target at its angle.
        if ok or planner.problem.violation(x, params, exact_angle=False) < 1e-8:
            ends.append(math.atan2(_landing_vz(planner, x), _landing_horizontal(planner, x)))
    return (min(ends), max(ends))

def diagnose(planner: Planner, target: np.ndarray, request: AngleRequest, failures: list[str],
             known_reach: tuple[float, np.ndarray] | None = None, *, budget_spent: bool = False
             ) -> InfeasibleThrow:
    """An :class:`InfeasibleThrow` that says why the request cannot be met.

    ``known_reach``: the :meth:`max_reach` answer at this heading and height, if known.
    ``budget_spent``: the search's iteration budget cut a solve short or kept one from starting.
    """
    heading = math.atan2(target[1], target[0])
    distance = math.hypot(target[0], target[1])
    if known_reach is None:
        known_reach = max_reach(planner, heading, float(target[2]), request.as_argument(), thorough=False)
    reach, x = known_reach
    # Beyond the reach at the requested angle: is it within reach at any angle? (If nothing was
    # found at that angle, the angle-range search below answers that at once.)
    within = True
    if 0.0 < reach < distance:
        within = distance <= max(reach, max_reach(planner, heading, float(target[2]), None, thorough=False)[0]) + 0.05
    angles = approach_range(planner, target) if within else None
    name = f"{planner.robot.name} ({planner.robot.limits.name} limits, {planner.stroke} stroke)"
    arrives = "found that arrives" if budget_spent else "arrives"
    binding = binding_limits(planner, x) if reach > 0 else (
        f"no throw {arrives} at {request.describe()} at this heading and height")
    if reach <= 0:
        reason = binding
    elif distance > reach:
        reason = (f"too far: at most {reach:.2f} m at this heading and height (the farthest throw found); "
                  f"binding: {binding}")
    else:
        reason = "the approach angle cannot be met at this distance" if angles is None or not (
            angles[0] <= request.high and request.low <= angles[1]) else "no start converged"
    if budget_spent and (reach <= 0 or distance <= reach):
        reason += " within the search budget (plan(..., budget=None) searches without a bound)"
    parts = [
        f"cannot throw to target ({target[0]:.3f}, {target[1]:.3f}, {target[2]:.3f}) m "
        f"({distance:.2f} m from the base) at approach {request.describe()} with {name}: {reason}."
    ]
    if angles is not None:
        parts.append(
            f"Approach angles that reach this target: {math.degrees(angles[0]):.1f}° to "
            f"{math.degrees(angles[1]):.1f}°."
        )
    else:
        # The angle-range search is bounded (RANGE_SEARCH_BUDGET): say what was found.
        parts.append("No approach angle was found that reaches this target.")
    if angles is not None:
        parts.append("Try an approach angle in that range.")
    elif planner.robot.limits.name == "datasheet":
        parts.append("Try a closer target, or limits='seed' (not physical).")
    else:
        parts.append("Try a closer target.")
    return InfeasibleThrow(" ".join(parts), reason=reason, max_distance=reach or None,
                           feasible_angles=angles, budget_spent=budget_spent)


def _landing_vz(planner: Planner, x: np.ndarray) -> float:
    _, _, _, vel = planner.problem.release_state(x)
    return float(np.array(vel).ravel()[2] - GRAVITY * x[pr.IDX_FLIGHT])


def _landing_horizontal(planner: Planner, x: np.ndarray) -> float:
    _, _, _, vel = planner.problem.release_state(x)
    v = np.array(vel).ravel()
    return float(math.hypot(v[0], v[1]))


def binding_limits(planner: Planner, x: np.ndarray) -> str:
    """Which limits are at their bound in a (reach) solution, in words."""
    lim = planner.robot.limits
    u = x[pr.IDX_POST] - x[pr.IDX_PRE]
    speed = np.abs(u / x[pr.IDX_TAU]) / lim.velocity
    acc = np.abs(u * x[pr.IDX_ACC]) / lim.acceleration
    words = []
    at_speed = [f"A{i + 1}" for i in np.flatnonzero(speed > 0.995)]
    if at_speed:
        words.append("joint speed of " + ", ".join(at_speed))
    at_acc = [f"A{i + 1}" for i in np.flatnonzero(acc > 0.995)]
    if at_acc:
        words.append("joint acceleration of " + ", ".join(at_acc))
    margin = planner.problem.settings.position_margin
    ends = np.concatenate([x[pr.IDX_PRE], x[pr.IDX_POST]])
    lo, hi = np.tile(lim.position_lower, 2) + margin, np.tile(lim.position_upper, 2) - margin
    at_range = sorted({f"A{i % 7 + 1}" for i in np.flatnonzero((ends < lo + 1e-4) | (ends > hi - 1e-4))})
    if at_range:
        words.append("joint range of " + ", ".join(at_range))
    return "; ".join(words) or "the combination of limits"
