"""Throws a check refused, solved again for what refused them.

A throw whose ball would graze a finger on its way out is solved again with a tighter finger
cone and drift bound (:data:`RELEASE_TIGHTENING`); one whose torques exceed their limits, with
slower ramps (:data:`TORQUE_SHARES`), then with the stroke's torques bounded in the problem
(:mod:`.loads`); a retried throw refused for the other reason, both. Each solve starts from the
last one's solution and multipliers.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING, Protocol

import numpy as np

from ..errors import PlanCheckFailed
from .problem import Solution, parameters
from .starts import as_solved

if TYPE_CHECKING:
    from ..plans import Plan
    from ..validation import AngleRequest
    from .starts import PlannerParts, Start

MAX_ITER = 150
"""IPOPT's iteration cap of one polish (table starts that converge take 10–60)."""
RELEASE_TIGHTENING = (0.4, 0.12, 0.03)
"""Shares of the finger cone and drift bound tried in turn when the ball would graze a finger (0.03:
the Panda's (−1.47, 1.15, 0.48) m at −72°…−48°, 0.0–0.3 mm short at 0.12)."""
TORQUE_SHARES = (0.6, 0.3)
"""Shares of the acceleration limits the stroke's ramps are solved again at, in turn, when a
throw's torques exceed their limits (the new arms' refusals failed on torque most of all)."""


class Tried(Protocol):
    """What the retries read of a search's record (:class:`.search.Record`), and add to."""

    request: AngleRequest
    target: np.ndarray
    failures: list[str]
    iterations: int


def recovered(planner: PlannerParts, record: Tried, solution: Solution, start: Start,
              failure: str) -> Plan | None:
    """The throw a check refused, solved again for what refused it, unless the start has been
    already: slowed (:func:`_slowed`), then with the stroke's torques bounded (:func:`_loaded`)
    for its torques; tightened (:func:`_tightened`) for a ball that grazes a finger. A slowed
    throw may graze a finger and a tightened one exceed a torque: each retry recovers from the
    other's failure in turn (so at most each, once)."""
    if "torque" in failure and start.acceleration_share == 1.0 and not start.loaded:
        plan = _slowed(planner, record, solution, start)
        if plan is None and "torque" in record.failures[-1]:
            plan = _loaded(planner, record, solution, start)
        return plan
    if "after release" in failure and start.tightening == 1.0:
        return _tightened(planner, record, solution, start)
    return None


def _tightened(planner: PlannerParts, record: Tried, solution: Solution, start: Start) -> Plan | None:
    """The same throw solved with a tighter finger cone and drift bound (the ball grazed a finger)."""
    return _retried(planner, record, solution, start, "tightening", RELEASE_TIGHTENING, "tightened to")


def _slowed(planner: PlannerParts, record: Tried, solution: Solution, start: Start) -> Plan | None:
    """The same throw solved with its stroke's ramps at a share of the acceleration limits
    (:data:`TORQUE_SHARES`, in turn): the torque check refused it, and torques are checked,
    not constrained, in the problem. Stops at a failure that is not the torques'."""
    return _retried(planner, record, solution, start, "acceleration_share", TORQUE_SHARES, "slowed to",
                    stop_unless="torque")


def _loaded(planner: PlannerParts, record: Tried, solution: Solution, start: Start) -> Plan | None:
    """The same throw solved with the stroke's torques bounded (the planner's ``loaded_problem``), at
    full ramps, then at each of :data:`TORQUE_SHARES`: slower ramps did not bring them within limits."""
    return _retried(planner, record, solution, replace(start, loaded=True), "acceleration_share",
                    (1.0, *TORQUE_SHARES), "torques bounded, ramps at", stop_unless="torque")


def _retried(planner: PlannerParts, record: Tried, solution: Solution, start: Start, share_of: str,
             shares: tuple[float, ...], verb: str, *, stop_unless: str | None = None) -> Plan | None:
    """A refused throw solved again with the start's ``share_of`` (``tightening`` or
    ``acceleration_share``) at each of ``shares`` in turn, each from the last one solved and its
    multipliers (a tightened solve took about 80 iterations from the solution alone, 11 with
    them; the torque-bounded problem has other constraints: from the solution alone); the first
    that passes the checks, or ``None`` (at once when a failure lacks ``stop_unless``)."""
    request, target = record.request, record.target
    x, multipliers = solution.x, solution.multipliers if np.any(solution.lam_g) else None
    for share in shares:
        varied = replace(start, x=x, source=f"{start.source}, {verb} {share:g}", multipliers=None, as_is=False)
        varied = replace(varied, tightening=share) if share_of == "tightening" else replace(
            varied, acceleration_share=share)
        params = parameters(target, request.tan_low, request.tan_high, settings=planner.problem.settings,
                            tightening=varied.tightening, acceleration_share=varied.acceleration_share)
        problem = planner.loaded_problem if varied.loaded else planner.problem
        solved = problem.solve(x, params, exact_angle=request.exact, max_iter=MAX_ITER,
                               multipliers=None if varied.loaded else multipliers)
        record.iterations += solved.iterations
        if not solved.success:
            continue
        if varied.loaded:  # the plain problem's solution, without the loaded one's multipliers
            solved = replace(as_solved(planner, solved.x, solved.status), iterations=solved.iterations)
        try:
            return planner.finish(record, solved, varied)
        except PlanCheckFailed as exc:
            record.failures.append(f"{varied.source}: check failed: {exc}")
            plan = recovered(planner, record, solved, varied, str(exc))
            if plan is not None:
                return plan
            if stop_unless is not None and stop_unless not in str(exc):
                return None
            x, multipliers = solved.x, solved.multipliers if np.any(solved.lam_g) else None
    return None


