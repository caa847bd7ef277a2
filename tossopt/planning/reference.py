"""The slow multi-start reference the planner's coverage is measured against (not used by
:func:`tossopt.plan`): IPOPT from many throws of a table four times larger than the planner's,
drawn apart from it, without a budget."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..validation import AngleRequest
from . import search
from .loads import torque_function
from .starts import Start, scored_angles, start_vector
from .table import ReleaseTable

if TYPE_CHECKING:
    from ..plans import Plan
    from .starts import PlannerParts

REFERENCE_TABLE_SIZE = 2**15
"""Configurations of the reference search's own table (drawn apart from the planner's)."""


def exhaustive(planner: PlannerParts, target: np.ndarray, request: AngleRequest, *, starts: int = 64,
               seed: int = 0) -> Plan | None:
    """A slow multi-start reference: IPOPT from ``starts`` throws of a table four times larger
    than the planner's and drawn apart from it (its best throws first, then ones drawn at
    random among its 512 best, perturbed), without a budget; the first plan that passes the
    checks. Not used by :func:`tossopt.plan`: the coverage benchmark measures the planner
    against it."""
    rng = np.random.default_rng(seed)
    target = np.asarray(target, float)
    problem, layout = planner.problem, planner.problem.layout
    table = _REFERENCE_TABLES.get(id(planner))
    if table is None:
        table = ReleaseTable(planner.kinematics, problem.limits, problem.settings, problem.stroke,
                             size=REFERENCE_TABLE_SIZE, seed=seed + 1, torques=torque_function(planner.robot.model))
        _REFERENCE_TABLES[id(planner)] = table
    distance, heading = math.hypot(target[0], target[1]), math.atan2(target[1], target[0])
    scored = table.score(distance, float(target[2]), heading, scored_angles(request), robust=problem.robust)
    first = min(starts // 4, len(scored))
    picks = list(range(first)) + sorted(rng.choice(np.arange(first, len(scored)), size=max(
        min(starts - first, len(scored) - first), 0), replace=False).tolist())
    trials = []
    for k in picks:
        x = start_vector(planner, scored, int(k))
        if k >= first:
            q = x[layout["q"]] + rng.normal(0.0, 0.1, problem.n)
            x[layout["q"]] = np.clip(q, problem.lbx[layout["q"]], problem.ubx[layout["q"]])
        trials.append(Start(x, "reference table"))
    return search.run(planner, search.Record(request, target), iter(trials), max_iter=400, budgeted=False)


_REFERENCE_TABLES: dict[int, ReleaseTable] = {}
