"""A refusal's evidence on a fixed stroke line, from the line's family (:mod:`.line`).

The farthest throws at the target's height (each point's throw length at a given arrival angle is
fixed: ``tan α = −tan γ − 2h/d``) at the requested angles and at any angle, and the approach
angles of the throws to the target (the run of feasible points nearest the request, its steepest
and shallowest ends): each a point of the family verified as a solution of the problem, the
angles' ends by the checks too. :func:`.diagnosis.diagnose` reads them as it reads the search's.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..validation import AngleRequest, parse_approach_angle
from .line import TRIES, LineFamily, bounds, crossings, family, met, runs_of, solution_vector, verified
from .reach import Reach
from .starts import scored_angles

if TYPE_CHECKING:
    from .starts import PlannerParts

ANY_ANGLE = parse_approach_angle(None)


@dataclass(frozen=True)
class Evidence:
    """What a refusal reports (see :func:`.diagnosis.diagnose`): the farthest throw at the
    target's heading and height at the requested angles, at any angle (if asked for: the first
    is nearer than the target), and the approach angles [rad] of throws to the target itself."""

    reach: Reach
    reach_any_angle: Reach | None
    angles: tuple[float, float] | None


def evidence(planner: PlannerParts, target: np.ndarray, request: AngleRequest,
             passes: Callable[[np.ndarray], bool]) -> Evidence:
    """A refusal's :class:`Evidence` from the family; the approach angles are those of throws
    that ``passes`` (a throw's vector to ``target``: whether it passes the checks)."""
    line = family(planner)
    assert line is not None
    heading, distance, height = math.atan2(target[1], target[0]), math.hypot(target[0], target[1]), float(target[2])
    reach = farthest(planner, line, heading, height, request)
    any_angle = None
    if distance > reach.distance and not (request.low <= ANY_ANGLE.low and request.high >= ANY_ANGLE.high):
        any_angle = farthest(planner, line, heading, height, ANY_ANGLE)
    return Evidence(reach, any_angle, angles_at(planner, line, target, request, passes))


def farthest(planner: PlannerParts, line: LineFamily, heading: float, height: float,
             request: AngleRequest) -> Reach:
    """The farthest throw of the family at ``heading`` [rad] and ``height`` [m] at one of the
    request's scored angles (:func:`.starts.scored_angles`), verified; ``Reach(0)`` if none."""
    tan_a = np.tan(scored_angles(request))[None, :]
    h, tan_g, drop = line.horizontal[:, None], line.slope[:, None], line.position[:, 2:3] - height
    # At a given arrival angle the throw's length is fixed: tan α = −tan γ − 2 drop / d.
    denominator = tan_a + tan_g
    d = np.where(np.abs(denominator) > 1e-9, -2.0 * drop / np.where(denominator == 0, 1.0, denominator), -1.0)
    values, u = bounds(planner.problem, line, d, height, tan_a, tan_a)
    ok = met(values, ("approach_low", "approach_high"))  # (met by the length's construction)
    e = line.velocity[:, :2] / h
    landing = line.position[:, None, :2] + d[..., None] * e[:, None, :]
    distance = np.where(ok, np.hypot(landing[..., 0], landing[..., 1]), -np.inf)
    for flat in np.argsort(-distance, axis=None)[:TRIES]:
        k, a = np.unravel_index(flat, distance.shape)
        if not np.isfinite(distance[k, a]):
            break
        target = np.array([distance[k, a] * math.cos(heading), distance[k, a] * math.sin(heading), height])
        x = solution_vector(planner, line, int(k), float(d[k, a]), float(u[k, a]), target)
        if verified(planner, x, target, request):
            assert x is not None
            x[planner.problem.layout["reach"]] = distance[k, a]  # (a reach solution's layout)
            return Reach(float(distance[k, a]), x)
    return Reach(0.0)


def angles_at(planner: PlannerParts, line: LineFamily, target: np.ndarray, request: AngleRequest,
              passes: Callable[[np.ndarray], bool]) -> tuple[float, float] | None:
    """The approach angles [rad] of the family's throws to ``target`` that ``passes``: of the run
    of neighbouring points meeting every bound whose angles lie nearest the request, its
    steepest and shallowest verified throws (the points between meet the angles between);
    ``None`` if no throw passes."""
    d, disc = crossings(line, math.hypot(target[0], target[1]))
    wide = ANY_ANGLE
    values, u = bounds(planner.problem, line, d, float(target[2]), wide.tan_low, wide.tan_high)
    ok = met(values) & (disc >= 0.0)[:, None]
    arrival = np.arctan(-line.slope[:, None] - 2.0 * (line.position[:, 2:3] - target[2]) / np.where(ok, d, 1.0))
    runs = runs_of(ok)

    def gap(run: tuple[int, np.ndarray]) -> float:
        a = arrival[run[1], run[0]]
        return max(request.low - a.max(), a.min() - request.high, 0.0)

    for b, points in sorted(runs, key=gap)[:TRIES]:
        found = []
        for order in (np.argsort(arrival[points, b]), np.argsort(-arrival[points, b])):
            for k in points[order[:TRIES]]:
                x = solution_vector(planner, line, int(k), float(d[k, b]), float(u[k, b]), target)
                if not verified(planner, x, target, wide):
                    continue
                assert x is not None
                if not passes(x):
                    continue
                found.append(float(arrival[k, b]))
                break
        if found:
            return (min(found), max(found))
    return None


