"""The search for a throw, in one place: which starts the problem is solved from, in which order.

0. A target beyond the reach map (:mod:`.reach`) around it, beyond the reach solved at its own
   height and angle, and without a table throw inside the table's bounds, is refused at once.
1. The caller's warm start (a previous plan): the same table row's closed-form throw to the new
   target if the table gave it as it stood, then the plan turned to the new target's heading,
   with its multipliers (and its tighter release first, if it needed one).
2. On a fixed stroke line, a request no point of the line meets is refused here, its evidence
   in closed form too (:mod:`.line`, :mod:`.line_evidence`); else the line's own throws to the
   target come first. Then the release table's best throws for the request (:mod:`.table`),
   from distinct configurations (the atlas's candidates around it first, :mod:`.atlas`), each
   polished by IPOPT under every constraint (or checked as it stands when it meets them); the
   first that passes the checks is the plan. For a throw robust to the release instant, then the
   plain throw of the same request (after the table's, whose robust scoring meets the timing
   equations: the plain throw seldom lies near a robust one, and it costs a whole plain plan first).
3. Only if none does: the evidence a refusal would report, each a solved throw that is tried
   as a start in turn: the farthest throw at the target's heading and height (the reach
   problem), then throws to the target itself at any approach angle, pushed to the steepest
   and the shallowest. A refusal's figures are therefore throws that exist (the search has
   just tried them as starts); the searches are local, so they are lower bounds, not limits.

A throw a check refuses is solved again for what refused it (:mod:`.retries`: a tighter release,
slower ramps, the stroke's torques bounded). The constants below and there are the whole of the
search's tuning.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InfeasibleThrow, PlanCheckFailed
from ..validation import AngleRequest, parse_approach_angle
from . import line, line_evidence, reach
from .problem import parameters
from .reach import Reach
from .retries import MAX_ITER, RELEASE_TIGHTENING, TORQUE_SHARES, recovered
from .starts import (
    STARTS,
    PlannerParts,
    Start,
    as_solved,
    candidate_starts,
    scored_angles,
    start_vector,
    starts_for,
    table_starts,
    turned,
)

if TYPE_CHECKING:
    from ..plans import Plan

__all__ = ["MAX_ITER", "RELEASE_TIGHTENING", "STARTS", "TORQUE_SHARES", "Record", "Start", "as_solved", "run",
           "scored_angles", "search", "start_vector", "turned"]

MORE_STARTS = 8
"""Table throws tried after the first :data:`~.starts.STARTS` when each of those failed and some
failed a check, not the solve (IPOPT found throws there: on the Panda and the xArm 7 whole batches
failed checks, where the coverage reference hit at its 10th, 14th; the reach grid's (2.12, −2.12,
−0.5) m at −45° plans at the 10th)."""
AS_IS_VIOLATION = 1e-9
"""A start that violates no constraint of the problem by more than this (a table throw often
does: the closed form is exact in the landing and the angle) is checked as it stands before
IPOPT polishes it; IPOPT's own tolerance is 1e-10, the checks' landing tolerance 1 mm."""

SAME = 1e-6
"""Largest difference of any variable between two solutions that are one throw (IPOPT converges
to 1e-10 in the constraints: starts that reach one optimum agree far closer; on the xArm 7, 5 of
12 table starts of (3.1, 0, 0) m at −45° reached one throw, up to whole turns of its ±360°
joints, each then retried four times)."""

ANY_ANGLE = parse_approach_angle(None)
STEEPEST = math.radians(-89.0)


@dataclass
class Record:
    """What one search tried: its solves, failures and iterations, and the evidence it solved."""

    request: AngleRequest
    target: np.ndarray
    failures: list[str] = field(default_factory=list)
    iterations: int = 0
    starts: int = 0
    budget: int | None = None
    budget_spent: bool = False
    started_at: float = 0.0
    solve_time: float = 0.0
    """IPOPT's time over the record's starts [s]."""
    reach: Reach | None = None
    reach_any_angle: Reach | None = None
    angles: tuple[float, float] | None = None
    jitter: float = 0.0
    """The release jitter [s] the plan must bear (0: none)."""
    refused: list[tuple[np.ndarray, float, float]] = field(default_factory=list)
    """The solutions the checks refused, with the release and ramp shares they were solved at: a
    start that IPOPT takes to one of them again is not checked, nor retried, again."""

    @property
    def heading(self) -> float:
        return math.atan2(self.target[1], self.target[0])

    @property
    def distance(self) -> float:
        return math.hypot(self.target[0], self.target[1])

    def left(self) -> int | None:
        return None if self.budget is None else self.budget - self.iterations


# -- the search -----------------------------------------------------------------------------------
def search(planner: PlannerParts, record: Record, given: Iterable[Start], *, evidence: bool = True) -> Plan | None:
    """The plan of the first start that solves and passes the checks, in the order of the
    module's docstring; ``None`` with the evidence of a refusal in ``record`` (without step 3
    unless ``evidence``)."""
    given = list(given)
    if not given and out_of_reach(planner, record):
        return None
    plan = run(planner, record, iter(given))  # (the line and the table are scored only if these do not plan)
    if plan is not None:
        return plan
    along = line.throws_to(planner, record.target, record.request)  # (None but on a fixed stroke line)
    if line.excludes(along):  # a fixed line's verdict, without a solve
        if evidence:
            found = line_evidence.evidence(planner, record.target, record.request,
                                           lambda x: passes_checks(planner, record.target, x))
            record.reach, record.reach_any_angle, record.angles = found.reach, found.reach_any_angle, found.angles
        return None
    plan = run(planner, record, itertools.chain(line_starts(planner, along), lazy_table_starts(planner, record),
                                                plain_starts(planner, record)))
    if plan is not None:  # (a spent budget ends the table's throws, not the refusal's evidence)
        return plan
    plan = run(planner, record, stricter_starts(planner, record), budgeted=False)
    if plan is not None or not evidence:
        return plan
    return run(planner, record, evidence_starts(planner, record), budgeted=False)


def line_starts(planner: PlannerParts, along: line.Throws | None) -> Iterator[Start]:
    """On a fixed stroke line, the line's own throws to the target (:func:`.line.starts`)."""
    yield from (Start(x, "the line's throw") for x in line.starts(planner, along, STARTS))


def lazy_table_starts(planner: PlannerParts, record: Record) -> Iterator[Start]:
    """:func:`.starts.starts_for` the record's request; then, if each of the table's failed and
    some failed a check that the problem does not model (the torques, the ball's way out past
    the fingers, the motion's clearance), the next :data:`MORE_STARTS`."""
    def some_failed_checks() -> bool:
        tried = record.failures[-STARTS:]
        return len(tried) == STARTS and any("check failed" in f for f in tried)

    return starts_for(planner, record.target, record.request, extra=MORE_STARTS, wanted=some_failed_checks)


def plain_starts(planner: PlannerParts, record: Record) -> Iterator[Start]:
    """For a problem robust to the release instant: the plain throw of the same request (every
    constraint but the release timing's already holds there)."""
    if not planner.problem.robust:
        return
    plain = planner.variant(False)
    try:
        found = plain.plan(record.target, record.request.as_argument(), diagnose=False)
    except InfeasibleThrow:
        return
    x = np.zeros(planner.problem.size)
    for name, part in plain.problem.layout.items():
        x[planner.problem.layout[name]] = found.solution[part]
    yield Start(x, "plain throw", tightening=found.release_tightening)


def stricter_starts(planner: PlannerParts, record: Record) -> Iterator[Start]:
    """Throws of the same request found under stricter limit profiles of the same robot (each a
    throw under these limits too: a looser profile never refuses what a stricter one plans),
    by their searches up to the evidence (step 3 of this search is the same under looser limits)."""
    for other in planner.stricter():
        tried = Record(record.request, record.target, budget=record.budget, started_at=time.perf_counter(),
                       jitter=record.jitter)
        found = search(other, tried, [], evidence=False)
        if found is None:
            continue
        # Without its multipliers: the bounds active under the stricter limits are not active here.
        yield Start(np.array(found.solution), f"throw under {other.robot.limits.name} limits",
                    tightening=found.release_tightening)


def run(planner: PlannerParts, record: Record, starts: Iterator[Start], *, max_iter: int = MAX_ITER,
        budgeted: bool = True) -> Plan | None:
    """The plan of the first of ``starts`` that solves and passes the checks (or ``None``);
    ``budgeted``: stop when the record's budget is spent (and say so)."""
    request, target = record.request, record.target
    for start in starts:
        left = record.left() if budgeted else None
        if left is not None and left <= 0:
            record.budget_spent = True
            return None
        record.starts += 1
        if start.as_is:
            try:
                return planner.finish(record, as_solved(planner, start.x), start)
            except PlanCheckFailed as exc:
                record.failures.append(f"{start.source}: check failed: {exc}")
                continue
        cap = max_iter if left is None else min(max_iter, left)
        params = parameters(target, request.tan_low, request.tan_high, settings=planner.problem.settings,
                            tightening=start.tightening, acceleration_share=start.acceleration_share)
        if start.multipliers is None and planner.problem.violation(
                start.x, params, exact_angle=request.exact) <= AS_IS_VIOLATION:
            try:
                return planner.finish(record, as_solved(planner, start.x, "Feasible_Start"), start)
            except PlanCheckFailed as exc:
                record.failures.append(f"{start.source}, as it stands: check failed: {exc}")
        began = time.perf_counter()
        solution = planner.problem.solve(start.x, params, exact_angle=request.exact, max_iter=cap,
                                         multipliers=start.multipliers)
        record.solve_time += time.perf_counter() - began
        record.iterations += solution.iterations
        if not solution.success:
            record.failures.append(f"{start.source}: {solution.status}")
            if solution.iterations >= cap and cap < max_iter:
                record.budget_spent = True
            continue
        if any((tightening, share) == (start.tightening, start.acceleration_share) and one_throw(planner, x, solution.x)
               for x, tightening, share in record.refused):
            record.failures.append(f"{start.source}: the throw of an earlier start, refused by the checks")
            continue
        try:
            return planner.finish(record, solution, start)
        except PlanCheckFailed as exc:
            record.failures.append(f"{start.source}: check failed: {exc}")
            record.refused.append((solution.x, start.tightening, start.acceleration_share))
            plan = recovered(planner, record, solution, start, str(exc))
        if plan is not None:
            return plan
    return None


def one_throw(planner: PlannerParts, a: np.ndarray, b: np.ndarray) -> bool:
    """Whether two solutions are one throw: within :data:`SAME` in every variable, the joint
    positions up to whole turns (a joint whose range spans more than a turn reaches one pose twice)."""
    difference = a - b
    q = planner.problem.layout["q"]
    difference[q] = (difference[q] + math.pi) % (2 * math.pi) - math.pi
    return bool(np.max(np.abs(difference)) < SAME)


def passes_checks(planner: PlannerParts, target: np.ndarray, x: np.ndarray) -> bool:
    """Whether a throw (a solution vector of the problem for ``target`` at any angle) passes the checks."""
    try:
        planner.finish(Record(ANY_ANGLE, target), as_solved(planner, x), Start(x, "throw"))
    except PlanCheckFailed:
        return False
    return True


# -- evidence, tried as starts ----------------------------------------------------------------------
def out_of_reach(planner: PlannerParts, record: Record) -> bool:
    """Whether the target is beyond the reach map's corners around it, the reach solved at its own
    height and angle (put in ``record``) and the table's throws within every bound it scores (the
    map's optima are local), and beyond the reach at any angle too (for an angle request)."""
    height = float(record.target[2])
    corner = planner.reach_map.clearly_beyond(record.distance, height, record.request)
    if corner is None:
        return False
    record.reach = reach.solve(planner, record.heading, height, record.request, warm=corner)
    if record.distance <= record.reach.distance or candidate_starts(planner, record.target, record.request, 1) or any(
            s.source == "table" for s in table_starts(planner, record.target, record.request, count=1)):
        return False
    if record.request.low > STEEPEST or record.request.high < 0.0:
        farthest = planner.reach_map.clearly_beyond(record.distance, height, ANY_ANGLE, factor=reach.BEYOND_ANY_ANGLE)
        if farthest is None:
            return False
        record.reach_any_angle = reach.solve(planner, record.heading, height, ANY_ANGLE, warm=farthest)
        if record.distance <= record.reach_any_angle.distance:
            return False  # within reach at some other angle: the angle range is worth a search
    return True


def evidence_starts(planner: PlannerParts, record: Record) -> Iterator[Start]:
    """Solve the refusal's evidence into ``record`` and yield each of its throws as a start."""
    layout = planner.problem.layout
    height = float(record.target[2])
    if record.reach is None:
        record.reach = planner.reach_at(record.heading, height, record.request)
    if record.reach.solution is not None and record.reach.distance >= record.distance:
        x = record.reach.solution.copy()
        x[layout["reach"]] = 0.0
        yield Start(x, "farthest throw")
    if record.request.exact or record.request.low > STEEPEST or record.request.high < 0.0:
        if record.distance > record.reach.distance and record.reach_any_angle is None:
            # The farthest throw at the requested angle is a start of the farthest at any angle.
            warm = record.reach if record.reach.solution is not None else None
            record.reach_any_angle = reach.solve(planner, record.heading, height, ANY_ANGLE, warm=warm,
                                                 warm_heading=record.heading)
        # Throws to the target itself decide, whatever the (local) reach at any angle says.
        throws = angle_range(planner, record)
        request = record.request
        # A checked throw whose angle meets the request is a plan as it stands; the rest are starts.
        inside = [t for t in throws if request.low - 1e-9 <= approach_of(planner, t[0]) <= request.high + 1e-9]
        for x, source in inside:
            yield Start(x, source, as_is=True)
        for x, source in throws:
            yield Start(x, source)


def angle_range(planner: PlannerParts, record: Record) -> list[tuple[np.ndarray, str]]:
    """Throws to ``record.target`` at any approach angle that pass every check: the first the
    table's starts give, pushed by IPOPT to the steepest and the shallowest angle (an end that
    fails the checks is left out); ``record.angles`` is set to the range they span. Returns the
    throws, ends first."""
    problem, target = planner.problem, record.target
    anywhere = Record(ANY_ANGLE, target)
    found = run(planner, anywhere, starts_for(planner, target, ANY_ANGLE), budgeted=False)
    if found is None:
        return []
    throws = []
    for objective in ("steepest", "shallowest"):
        params = parameters(target, math.tan(STEEPEST), 0.0, objective=objective, settings=problem.settings)
        pushed = problem.solve(found.solution, params, exact_angle=False, max_iter=MAX_ITER)
        if not (pushed.success or pushed.violation < 1e-8):
            continue
        try:
            planner.finish(anywhere, pushed, Start(pushed.x, f"{objective} throw"))
        except PlanCheckFailed:
            continue
        throws.append((pushed.x, f"{objective} throw"))
    throws.append((np.array(found.solution), "any-angle throw"))
    angles = [approach_of(planner, x) for x, _ in throws]
    record.angles = (min(angles), max(angles))
    return throws


def approach_of(planner: PlannerParts, x: np.ndarray) -> float:
    """The approach angle [rad] of a solution's throw."""
    _, _, vz_land, horizontal = planner.problem.release(x)
    return math.atan2(float(vz_land), float(horizontal))
