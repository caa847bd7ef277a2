"""Starts of the throw problem: where they come from and how a table throw becomes one.

The lowest layer of the search (:mod:`.search` and :mod:`.reach` build on it): the
:class:`Start` record, the approach angles a request is scored at, the table's best throws as
start vectors, and a solution turned about the base axis. :class:`PlannerParts` names what
these need of a planner, so that nothing here depends on :mod:`.planner` itself.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from ..validation import AngleRequest
from .problem import Solution

if TYPE_CHECKING:
    from ..kinematics import FrameKinematics
    from ..robot import Robot
    from .problem import ThrowProblem
    from .table import ReleaseTable, Scored

STARTS = 8
"""Table throws polished per request, best first: ``benchmarks/planner_constants.py`` found the
first plan within 1 start for 53 of 64 planned requests, within 4 for 63, within 8 for 63 and
within 16 for 64."""
DISTINCT = 0.1
"""Least difference [rad] of some joint (the base's aside) between two free-stroke table starts of one request:
the reach map's throws at neighbouring corners join the table as near-copies (0.02–0.05 rad apart;
quasi-random rows lie about a radian apart), and each copy took a start that another row needed
(the reach grid's (3, 0, −0.5) m at −45°, iiwa 7: three of the first eight starts)."""
SCORED_ANGLES = 7
"""Approach angles a range (or ``None``) is scored at, evenly spread over it."""


class PlannerParts(Protocol):
    """What the search needs of a planner (:class:`tossopt.planning.planner.Planner` has it all)."""

    robot: Robot
    stroke: str
    kinematics: FrameKinematics
    problem: ThrowProblem
    reach_map: Any  # a .reach.ReachMap (built on these starts, so not named here)

    @property
    def atlas(self) -> Any: ...  # an .atlas.Atlas

    @property
    def table(self) -> ReleaseTable: ...

    def finish(self, record: Any, solution: Any, start: Start) -> Any: ...

    def stricter(self) -> list[Any]: ...

    def variant(self, robust: bool) -> Any: ...

    @property
    def loaded_problem(self) -> ThrowProblem: ...

    def reach_at(self, heading: float, height: float, request: AngleRequest) -> Any: ...


@dataclass(frozen=True)
class Start:
    """A start vector of the problem, its multipliers (a warm start) and where it came from."""

    x: np.ndarray
    source: str
    multipliers: dict[str, np.ndarray] | None = None
    tightening: float = 1.0
    acceleration_share: float = 1.0
    """The share of the acceleration limits its stroke may use (see :data:`.search.TORQUE_SHARES`)."""
    as_is: bool = False
    """A throw already solved under every constraint of this request: checked as it stands."""
    loaded: bool = False
    """Solved with the stroke's torques bounded too (the planner's ``loaded_problem``)."""
    row: int | None = None
    """The release table's row it comes from (``None``: not from the table)."""


def scored_angles(request: AngleRequest) -> np.ndarray:
    """The approach angles [rad] the table scores a request at."""
    if request.exact:
        return np.array([request.low])
    high = min(request.high, math.radians(-5.0))
    low = max(request.low, math.radians(-85.0))
    if high <= low:
        return np.array([0.5 * (request.low + request.high)])
    return np.linspace(low, high, SCORED_ANGLES)


def table_starts(planner: PlannerParts, target: np.ndarray, request: AngleRequest, count: int = STARTS, *,
                 rows: np.ndarray | None = None, table: ReleaseTable | None = None) -> list[Start]:
    """The best ``count`` throws for the request of ``table`` (default the planner's), from
    distinct configurations (:data:`DISTINCT` apart; of ``rows`` only, if given)."""
    distance, heading = math.hypot(target[0], target[1]), math.atan2(target[1], target[0])
    table = table or planner.table
    scored = table.score(distance, float(target[2]), heading, scored_angles(request), count=6 * count,
                         robust=planner.problem.robust, rows=rows)
    starts: list[Start] = []
    taken = np.zeros((0, table.q.shape[1] - 1))
    for k in range(len(scored)):
        row = int(scored.index[k])
        q = table.q[row, 1:]  # (the base joint only turns the throw)
        if np.any(np.max(np.abs(taken - q), axis=1) < (DISTINCT if table.direction is None else 1e-12)):
            continue  # (a fixed line's rows are its points: neighbours are distinct throws)
        taken = np.vstack([taken, q])
        starts.append(Start(start_vector(planner, scored, k), "table" if scored.violation[k] <= 0 else "table (rough)",
                            row=row))
        if len(starts) == count:
            break
    return starts


def candidate_starts(planner: PlannerParts, target: np.ndarray, request: AngleRequest,
                     count: int = STARTS) -> list[Start]:
    """The best throws for the request among the atlas's rows around it (:mod:`.atlas`) that
    meet every bound the table scores ([] where it keeps none, or is not complete)."""
    atlas = planner.atlas
    rows = atlas.rows(math.hypot(target[0], target[1]), float(target[2]), request)
    if rows is None:
        return []
    return [s for s in table_starts(planner, target, request, count, rows=rows, table=atlas.table)
            if s.source == "table"]


def starts_for(planner: PlannerParts, target: np.ndarray, request: AngleRequest, count: int = STARTS, *,
               extra: int = 0, wanted: Callable[[], bool] | None = None) -> Iterator[Start]:
    """:func:`candidate_starts`, then the whole table's best ``count`` throws not among them (the
    whole table is scored only if none of the candidates is taken); then its next ``extra`` if
    ``wanted()`` says so when they are asked for."""
    first = candidate_starts(planner, target, request, count)
    yield from first
    seen = {start.row for start in first}
    rest = [start for start in table_starts(planner, target, request, count + extra) if start.row not in seen]
    yield from rest[:count]
    if extra and wanted is not None and wanted():
        yield from rest[count:]


def start_vector(planner: PlannerParts, scored: Scored, k: int) -> np.ndarray:
    """The problem's variable vector of the ``k``-th throw of a :class:`.table.Scored`."""
    layout = planner.problem.layout
    x = np.zeros(planner.problem.size)
    for name in ("q", "dq", "wind", "follow", "flight"):
        x[layout[name]] = getattr(scored, name)[k]
    if "push" in layout and scored.push is not None:
        x[layout["push"]] = scored.push[k]
    return x


def turned(planner: PlannerParts, x: np.ndarray, from_heading: float, to_heading: float) -> np.ndarray:
    """A solution turned about the base axis (the base joint only), to within half a turn of zero."""
    x = np.array(x, float)
    base = planner.problem.layout["q"].start
    x[base] = math.remainder(x[base] + to_heading - from_heading, 2 * math.pi)
    return x




def retargeted(planner: PlannerParts, q: np.ndarray, target: np.ndarray, request: AngleRequest) -> Start | None:
    """The table's closed-form throw to ``target`` from the table row that release configuration
    ``q`` is (a plan that the table gave as it stood, turned by the base joint), if it is within
    the table's bounds there: a warm start that keeps the previous motion's configuration."""
    table = planner.table
    gap = np.max(np.abs(table.q[:, 1:] - np.asarray(q, float)[1:]), axis=1)
    row = int(np.argmin(gap))
    if gap[row] > 1e-9:
        return None
    found = table_starts(planner, target, request, 1, rows=np.array([row]), table=table)
    ok = found and found[0].source == "table" and found[0].row == row
    return replace(found[0], source="warm start") if ok else None


def as_solved(planner: PlannerParts, x: np.ndarray, status: str = "Solved_Earlier") -> Solution:
    """A throw meeting every constraint of its request (solved earlier, a feasible start) as a solution."""
    zeros = np.zeros(planner.problem.size)
    return Solution(x=np.array(x), lam_x=zeros, lam_g=np.zeros(planner.problem.lbg.size), success=True,
                    status=status, iterations=0, violation=0.0)
