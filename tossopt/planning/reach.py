"""How far the robot throws: the reach problem, and a map of it over height and approach angle.

The reach problem is the throw problem with the target's distance along a heading set free and
maximised (IPOPT; a local optimum, so every figure is the distance of a throw that exists).
The base joint only turns a throw, so the reach does not depend on the heading (but for the
base joint's range, which the solve at the request's heading respects). :class:`ReachMap`
keeps the reach at the corners of cells of :data:`HEIGHT_STEP` × :data:`ANGLE_STEP`, each
solved once, by the first refusal that needs it; a target farther than every corner of its cell by
:data:`BEYOND` is refused from the reach solved at its own height and angle, warm-started from
the nearest corner, without trying the table's throws (which would all fail, slowly).
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..validation import AngleRequest
from .problem import parameters
from .starts import scored_angles, start_vector, turned

if TYPE_CHECKING:
    from .starts import PlannerParts

HEIGHT_STEP = 0.25
"""Height spacing [m] of the map's corners."""
ANGLE_STEP = math.radians(5.0)
"""Approach-angle spacing [rad] of the map's corners (from −85° to −5°)."""
BEYOND = 1.1
"""A target is clearly out of reach when it is this much farther than every corner of its cell."""
PROBES = (0.75, 1.25, 1.75, 2.25, 2.75, 3.25, 4.0, 5.0, 6.5, 8.0)
"""Distances [m] at which the table is asked for throws before a reach solve from the farthest."""
MAX_ITER = 250
"""IPOPT's iteration cap of one reach solve (it converges slowly; a feasible point counts)."""
WARM_ITER = 60
"""... of a reach solve warm-started from a corner of the map."""


@dataclass(frozen=True)
class Reach:
    """The farthest throw found at a heading, height and angle request: its distance [m] (0 if
    none), its solution vector and multipliers (``None`` if none)."""

    distance: float
    solution: np.ndarray | None = None
    multipliers: dict[str, np.ndarray] | None = None


def solve(planner: PlannerParts, heading: float, height: float, request: AngleRequest, *,
          warm: Reach | None = None, warm_heading: float = 0.0) -> Reach:
    """The reach at ``heading`` [rad] and ``height`` [m]: from ``warm`` (a reach solved at
    ``warm_heading``, nearby) if given, else from the table's best throws at the farthest of
    :data:`PROBES` where it has some (and at the next one out)."""
    problem, layout = planner.problem, planner.problem.layout
    params = parameters(np.array([0.0, 0.0, height]), request.tan_low, request.tan_high, heading=heading,
                        objective="reach", settings=problem.settings)
    starts: list[tuple[np.ndarray, dict[str, np.ndarray] | None]] = []
    if warm is not None and warm.solution is not None:
        starts.append((turned(planner, warm.solution, warm_heading, heading), warm.multipliers))
    else:
        angles = scored_angles(request)
        feasible: list[np.ndarray] = []
        beyond: list[np.ndarray] = []
        for distance in PROBES:
            scored = planner.table.score(distance, height, heading, angles, count=4, robust=problem.robust)
            if not len(scored):
                break
            throws = [start_vector(planner, scored, k) for k in range(len(scored))]
            for x in throws:
                x[layout["reach"]] = distance
            if scored.violation[0] <= 0.0:
                feasible = throws
            else:
                beyond = throws
                break
        starts = [(x, None) for x in (feasible[:2] + beyond[:1] if feasible else beyond[:3])]
    best = Reach(0.0)
    for x0, multipliers in starts:
        solution = problem.solve(x0, params, exact_angle=request.exact, free_reach=True, multipliers=multipliers,
                                 max_iter=WARM_ITER if multipliers is not None else MAX_ITER)
        found = float(solution.x[layout["reach"]][0])
        if (solution.success or solution.violation < 1e-8) and found > best.distance:
            best = Reach(found, solution.x, solution.multipliers)
    if warm is not None and best.distance == 0.0:  # the warm start failed: solve from the table
        return solve(planner, heading, height, request)
    return best


class ReachMap:
    """The reach at the corners of height × approach-angle cells, each solved on first use."""

    def __init__(self, planner: PlannerParts) -> None:
        self._planner = planner
        self._corners: dict[tuple[int, int], Reach] = {}
        self._lock = threading.Lock()

    def corner(self, i_height: int, i_angle: int) -> Reach:
        """The reach at height ``i_height·HEIGHT_STEP`` and exact angle ``−85° + i_angle·ANGLE_STEP``."""
        key = (i_height, i_angle)
        found = self._corners.get(key)
        if found is None:
            angle = math.radians(-85.0) + i_angle * ANGLE_STEP
            found = solve(self._planner, 0.0, i_height * HEIGHT_STEP, AngleRequest(angle, angle))
            with self._lock:
                found = self._corners.setdefault(key, found)
        return found

    def corners(self, height: float, request: AngleRequest, *, solve: bool = True) -> list[Reach] | None:
        """The corners of the cells around ``height`` whose angles lie in the request (the two
        that bracket an exact angle); with ``solve=False``, ``None`` unless all are known."""
        below = math.floor(height / HEIGHT_STEP)
        heights = (below, below + 1)
        top = round(math.radians(80.0) / ANGLE_STEP)
        position = (np.clip(np.array(request.bounds), math.radians(-85.0), math.radians(-5.0)) - math.radians(-85.0))
        low, high = math.floor(position[0] / ANGLE_STEP + 1e-9), math.ceil(position[1] / ANGLE_STEP - 1e-9)
        angles = range(max(low, 0), min(max(high, low + 1), top) + 1)
        keys = [(h, a) for h in heights for a in angles]
        if not solve and any(key not in self._corners for key in keys):
            return None
        return [self.corner(h, a) for h, a in keys]

    def clearly_beyond(self, distance: float, height: float, request: AngleRequest) -> Reach | None:
        """The farthest corner of the request's cells if they are known (refusals near them
        solve them) and ``distance`` is clearly beyond all of them (see :data:`BEYOND`), else
        ``None``: a request that may plan never waits for the map."""
        corners = self.corners(height, request, solve=False)
        if corners is None:
            return None
        farthest = max(corners, key=lambda r: r.distance)
        return farthest if distance > BEYOND * farthest.distance and farthest.solution is not None else None


def nearest_corner(planner: PlannerParts, height: float, request: AngleRequest) -> Reach | None:
    """The reach map's farthest corner around ``height`` for the request (a warm start)."""
    typical = AngleRequest(request.typical, request.typical)  # a range's corners at one angle: few solves
    corners = [c for c in planner.reach_map.corners(height, typical) or [] if c.solution is not None]
    return max(corners, key=lambda c: c.distance) if corners else None
