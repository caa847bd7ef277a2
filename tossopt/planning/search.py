"""The search for a throw, in one place: which starts the problem is solved from, in which order.

1. The caller's warm start (a previous plan), turned to the new target's heading, with its
   multipliers.
2. The release table's best throws for the request (:mod:`.table`), from distinct
   configurations, each polished by IPOPT under every constraint; the first that passes the
   checks is the plan.
3. A throw whose ball would graze a finger on its way out is solved again with a tighter
   finger cone and drift bound (:data:`RELEASE_TIGHTENING`).

When no start gives a plan, :func:`evidence` gathers what a refusal reports (the farthest throw
at this heading and height, the workable approach angles at this target), each from throws
that were actually solved, so the refusal's figures can be planned.

The constants below are the whole of the search's tuning.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ..errors import PlanCheckFailed
from .problem import Solution, parameters

if TYPE_CHECKING:
    from ..plans import Plan
    from ..validation import AngleRequest
    from .planner import Planner

STARTS = 8
"""Table throws polished per request, best first (the coverage benchmark measures how many a
request needs; past 8 almost none is found that the first 8 missed)."""
MAX_ITER = 150
"""IPOPT's iteration cap of one polish (table starts that converge take 10–60)."""
SCORED_ANGLES = 7
"""Approach angles a range (or ``None``) is scored at, evenly spread over it."""
RELEASE_TIGHTENING = (0.4, 0.12)
"""Shares of the finger cone and drift bound tried, in turn, when the ball would graze a finger."""
REACH_STARTS = 3
"""Table throws the reach problem is solved from (the farthest-scored ones)."""


@dataclass
class Record:
    """What one search tried: its solves, failures and iterations (the evidence of a refusal)."""

    request: AngleRequest
    target: np.ndarray
    failures: list[str] = field(default_factory=list)
    iterations: int = 0
    starts: int = 0
    budget: int | None = None
    budget_spent: bool = False
    solve_time: float = 0.0

    def left(self) -> int | None:
        return None if self.budget is None else self.budget - self.iterations

    def spend(self, solution: Solution) -> None:
        self.iterations += solution.iterations


@dataclass(frozen=True)
class Start:
    """A start vector of the problem, its multipliers (a warm start) and where it came from."""

    x: np.ndarray
    source: str
    multipliers: dict[str, np.ndarray] | None = None
    tightening: float = 1.0


def scored_angles(request: AngleRequest) -> np.ndarray:
    """The approach angles [rad] the table scores a request at."""
    if request.exact:
        return np.array([request.low])
    high = min(request.high, math.radians(-5.0))
    low = max(request.low, math.radians(-85.0))
    if high <= low:
        return np.array([0.5 * (request.low + request.high)])
    return np.linspace(low, high, SCORED_ANGLES)


def table_starts(planner: Planner, target: np.ndarray, request: AngleRequest, count: int = STARTS) -> list[Start]:
    """The table's best ``count`` throws for the request, from distinct configurations."""
    distance, heading = math.hypot(target[0], target[1]), math.atan2(target[1], target[0])
    scored = planner.table.score(distance, float(target[2]), heading, scored_angles(request))
    starts, seen = [], set()
    layout = planner.problem.layout
    for k in range(len(scored)):
        row = int(scored.index[k])
        if row in seen:
            continue
        seen.add(row)
        x = np.zeros(planner.problem.size)
        x[layout["q"]], x[layout["dq"]] = scored.q[k], scored.dq[k]
        for name in ("wind", "follow", "flight", "acc", "jerk"):
            x[layout[name]] = getattr(scored, name)[k]
        x[layout["peak"]] = min(float(scored.peak[k]) ** 2, 1.0)
        starts.append(Start(x, "table" if scored.violation[k] <= 0 else "table (rough)"))
        if len(starts) == count:
            break
    return starts


def turned(planner: Planner, x: np.ndarray, from_heading: float, to_heading: float) -> np.ndarray:
    """A solution turned about the base axis (the base joint only), a full turn back where that fits."""
    x = np.array(x, float)
    base = planner.problem.layout["q"].start
    angle = math.remainder(x[base] + to_heading - from_heading, 2 * math.pi)
    x[base] = angle
    return x


def run(planner: Planner, record: Record, starts: Iterator[Start]) -> Plan | None:
    """The plan of the first start that solves and passes the checks (or ``None``)."""
    return run_with(planner, record, starts, max_iter=MAX_ITER)


def run_with(planner: Planner, record: Record, starts: Iterator[Start], *, max_iter: int) -> Plan | None:
    """:func:`run` with IPOPT's iteration cap ``max_iter`` per solve."""
    request, target = record.request, record.target
    params = parameters(target, request.tan_low, request.tan_high, settings=planner.problem.settings)
    for start in starts:
        left = record.left()
        if left is not None and left <= 0:
            record.budget_spent = True
            return None
        record.starts += 1
        cap = max_iter if left is None else min(max_iter, left)
        solution = planner.problem.solve(start.x, params if start.tightening == 1.0 else parameters(
            target, request.tan_low, request.tan_high, settings=planner.problem.settings,
            tightening=start.tightening), exact_angle=request.exact, max_iter=cap, multipliers=start.multipliers)
        record.spend(solution)
        if not solution.success:
            record.failures.append(f"{start.source}: {solution.status}")
            if solution.iterations >= cap and cap < max_iter:
                record.budget_spent = True
            continue
        try:
            return planner.finish(record, solution, start)
        except PlanCheckFailed as exc:
            record.failures.append(f"{start.source}: check failed: {exc}")
            if "after release" not in str(exc) or start.tightening < 1.0:
                continue
        plan = _tightened(planner, record, solution, start)
        if plan is not None:
            return plan
    return None


def _tightened(planner: Planner, record: Record, solution: Solution, start: Start) -> Plan | None:
    """The same throw solved with a tighter finger cone and drift bound (the ball grazed a finger)."""
    request, target = record.request, record.target
    x = solution.x
    for share in RELEASE_TIGHTENING:
        params = parameters(target, request.tan_low, request.tan_high, settings=planner.problem.settings,
                            tightening=share)
        tight = planner.problem.solve(x, params, exact_angle=request.exact, max_iter=MAX_ITER)
        record.spend(tight)
        if not tight.success:
            continue
        try:
            return planner.finish(record, tight, Start(x, f"{start.source}, tightened", tightening=share))
        except PlanCheckFailed as exc:
            record.failures.append(f"{start.source}, tightened to {share}: check failed: {exc}")
            x = tight.x
    return None


# -- evidence of a refusal ------------------------------------------------------------------------
@dataclass(frozen=True)
class Reach:
    """The farthest throw found at a heading, height and angle request: its distance [m] (0 if
    none) and solution (a start for throws nearer than it)."""

    distance: float
    solution: np.ndarray | None


def reach(planner: Planner, heading: float, height: float, request: AngleRequest,
          probes: tuple[float, ...] = (1.0, 2.0, 3.0, 4.0, 6.0)) -> Reach:
    """The farthest throw [m from the base axis] at ``heading`` and ``height``: the reach problem
    (IPOPT maximising the target's distance) from the table's best throws at the farthest
    probe distance where the table has one."""
    angles = scored_angles(request)
    best_starts: list[Start] = []
    for distance in probes:
        scored = planner.table.score(distance, height, heading, angles)
        if len(scored) and scored.violation[0] <= 0:
            target = np.array([distance * math.cos(heading), distance * math.sin(heading), height])
            best_starts = [(s, distance) for s in table_starts(planner, target, request, REACH_STARTS)]  # type: ignore[misc]
        elif best_starts:
            break
    if not best_starts:
        target = np.array([probes[0] * math.cos(heading), probes[0] * math.sin(heading), height])
        best_starts = [(s, probes[0]) for s in table_starts(planner, target, request, REACH_STARTS)]  # type: ignore[misc]
    params = parameters(np.array([0.0, 0.0, height]), request.tan_low, request.tan_high, heading=heading,
                        objective="reach", settings=planner.problem.settings)
    best = Reach(0.0, None)
    layout = planner.problem.layout
    for start, distance in best_starts:  # type: ignore[misc]
        x0 = start.x.copy()
        x0[layout["reach"]] = distance
        solution = planner.problem.solve(x0, params, exact_angle=request.exact, free_reach=True, max_iter=300)
        feasible = solution.success or solution.violation < 1e-8
        found = float(solution.x[layout["reach"]][0])
        if feasible and found > best.distance:
            best = Reach(found, solution.x)
    return best


# -- the reference search -------------------------------------------------------------------------
def exhaustive(planner: Planner, target: np.ndarray, request: AngleRequest, *, starts: int = 64,
               seed: int = 0) -> Plan | None:
    """A slow multi-start reference: IPOPT from ``starts`` table throws (the best ones first, then
    rows drawn at random and perturbed), without a budget; the first plan that passes the checks.

    Not used by :func:`tossopt.plan`: the coverage benchmark measures the planner against it.
    """
    rng = np.random.default_rng(seed)
    best = table_starts(planner, target, request, count=max(starts // 4, 1))
    distance, heading = math.hypot(target[0], target[1]), math.atan2(target[1], target[0])
    scored = planner.table.score(distance, float(target[2]), heading, scored_angles(request))
    layout, problem = planner.problem.layout, planner.problem
    extra = []
    for k in rng.choice(len(scored), size=min(starts - len(best), len(scored)), replace=False):
        x = np.zeros(problem.size)
        q = scored.q[k] + rng.normal(0.0, 0.1, scored.q[k].size)
        x[layout["q"]] = np.clip(q, problem.lbx[layout["q"]], problem.ubx[layout["q"]])
        x[layout["dq"]] = scored.dq[k]
        for name in ("wind", "follow", "flight", "acc", "jerk"):
            x[layout[name]] = getattr(scored, name)[k]
        x[layout["peak"]] = min(float(scored.peak[k]) ** 2, 1.0)
        extra.append(Start(x, "random table row"))
    record = Record(request, np.asarray(target, float))
    return run_with(planner, record, iter(best + extra), max_iter=400)
