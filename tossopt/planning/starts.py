"""Starts of the throw problem: where they come from and how a table throw becomes one.

The lowest layer of the search (:mod:`.search` and :mod:`.reach` build on it): the
:class:`Start` record, the approach angles a request is scored at, the table's best throws as
start vectors, and a solution turned about the base axis. :class:`PlannerParts` names what
these need of a planner, so that nothing here depends on :mod:`.planner` itself.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from ..validation import AngleRequest

if TYPE_CHECKING:
    from ..kinematics import FrameKinematics
    from ..robot import Robot
    from .problem import ThrowProblem
    from .table import ReleaseTable, Scored

STARTS = 8
"""Table throws polished per request, best first: ``benchmarks/planner_constants.py`` found the
first plan within 1 start for 53 of 64 planned requests, within 4 for 63, within 8 for 63 and
within 16 for 64."""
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


def scored_angles(request: AngleRequest) -> np.ndarray:
    """The approach angles [rad] the table scores a request at."""
    if request.exact:
        return np.array([request.low])
    high = min(request.high, math.radians(-5.0))
    low = max(request.low, math.radians(-85.0))
    if high <= low:
        return np.array([0.5 * (request.low + request.high)])
    return np.linspace(low, high, SCORED_ANGLES)


def table_starts(planner: PlannerParts, target: np.ndarray, request: AngleRequest, count: int = STARTS) -> list[Start]:
    """The table's best ``count`` throws for the request, from distinct configurations."""
    distance, heading = math.hypot(target[0], target[1]), math.atan2(target[1], target[0])
    scored = planner.table.score(distance, float(target[2]), heading, scored_angles(request), count=4 * count,
                                 robust=planner.problem.robust)
    starts, seen = [], set()
    for k in range(len(scored)):
        row = int(scored.index[k])
        if row in seen:
            continue
        seen.add(row)
        starts.append(Start(start_vector(planner, scored, k), "table" if scored.violation[k] <= 0 else "table (rough)"))
        if len(starts) == count:
            break
    return starts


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


