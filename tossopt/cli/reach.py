"""``tossopt reach``: how far the robot can throw, per heading and height, verified by planning it.

The reach problem (:meth:`~tossopt.planning.planner.Planner.max_reach`) leaves out checks a plan
must pass and is a local solve, so its optimum is an estimate; :func:`verified_reach` asks the planner itself
for the farthest throw it plans, to :data:`REACH_RESOLUTION`.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InfeasibleThrow
from ..validation import MAX_TARGET_DISTANCE, MIN_TARGET_DISTANCE
from .arguments import output_path
from .text import number

REACH_RESOLUTION = 0.01
"""How finely [m] ``tossopt reach`` searches for the farthest throw ``tossopt plan`` finds."""


def verified_reach(optimum: float, plans: Callable[[float], bool], *,
                   resolution: float = REACH_RESOLUTION) -> float:
    """The farthest distance [m], on a ``resolution`` grid, at which a throw is planned, searched from ``optimum``.

    The reach problem's optimum is a local solve that leaves out checks a plan must pass (the
    whole trajectory's limits, collisions, a clean release), so a throw that far may be refused,
    and a throw a little farther may be planned. This asks the planner itself: at the optimum,
    then stepping out 1, 2, 4, … grid steps while it plans (or in, until it plans), then halving
    the gap to the nearest refusal above. (Refusals need not be monotone in the distance: the
    answer is a distance that was planned, with a refusal one grid step above it.)

    Args:
        optimum: the reach problem's distance [m], where the search starts.
        plans: ``plans(distance)``: whether a throw that far [m] is planned.
        resolution: the grid [m].

    Returns:
        The distance [m], or NaN if nothing was planned down to the closest target allowed.
    """
    def on_grid(distance: float) -> float:
        return round(math.floor(distance / resolution + 1e-9) * resolution, 9)

    if not optimum >= MIN_TARGET_DISTANCE:
        return math.nan
    start = on_grid(optimum)
    good, refused, step = math.nan, math.nan, resolution
    if plans(start):
        good = start
        while not math.isfinite(refused):
            candidate = round(good + step, 9)
            if candidate > MAX_TARGET_DISTANCE:
                return good
            if plans(candidate):
                good, step = candidate, 2 * step
            else:
                refused = candidate
    else:
        refused = start
        while not math.isfinite(good):
            candidate = round(refused - step, 9)
            if candidate < MIN_TARGET_DISTANCE:
                return math.nan
            if plans(candidate):
                good = candidate
            else:
                refused, step = candidate, 2 * step
    while refused - good > 1.5 * resolution:
        middle = round(good + round((refused - good) / (2 * resolution)) * resolution, 9)
        if plans(middle):
            good = middle
        else:
            refused = middle
    return good


def reach_optimum(planner: Any, heading: float, height: float, angle: float) -> float:
    """The reach problem's distance [m] at a heading [rad] and height [m] (0 if nothing was found)."""
    distance, _ = planner.max_reach(heading, height, angle)
    return float(distance)


def plans_at(planner: Any, heading: float, height: float, angle: float) -> Callable[[float], bool]:
    """Whether the planner plans a throw at a distance [m] there (what ``tossopt plan`` would answer)."""
    direction = np.array([math.cos(heading), math.sin(heading), 0.0])

    def plans(distance: float) -> bool:
        try:  # the refusal's diagnosis is not needed here, only whether a throw is found
            planner.plan(distance * direction + np.array([0.0, 0.0, height]), angle, diagnose=False)
        except InfeasibleThrow:
            return False
        return True

    return plans


@dataclass(frozen=True)
class ReachCell:
    """One heading and height of the reach map: the reach problem's optimum and the verified distance [m]."""

    index: int
    optimum: float
    verified: float


def reach_cell(job: tuple[int, str, str, str, float, float, float, bool]) -> list[ReachCell]:
    """One cell of the map, a job of :func:`~tossopt.eval.executors.run_pool`.

    Args:
        job: ``(index, robot, limits, stroke, heading [rad], height [m], approach angle [rad], verify)``;
            without ``verify``, only the reach problem's optimum (the verified distance is NaN).
    """
    from ..planning.planner import get_planner

    index, robot, limits, stroke, heading, height, angle, verify = job
    planner = get_planner(robot, limits, stroke)
    optimum = reach_optimum(planner, heading, height, angle)
    verified = verified_reach(optimum, plans_at(planner, heading, height, angle)) if verify else math.nan
    return [ReachCell(index, optimum, verified)]


def cmd_reach(args: argparse.Namespace) -> int:
    """``tossopt reach``: the farthest throw per heading and height, verified, beside the reach problem's optimum.

    The cells run in this process (``--workers 1``, the default), in a pool of processes, or on Ray.
    """
    from ..eval.command import executor_choice
    from ..eval.executors import run_pool

    png = output_path(args, "png", ".png")
    executor, address, workers = executor_choice(args)
    angle = math.radians(args.approach_deg)
    headings = np.radians(np.arange(0.0, 360.0 - 1e-9, args.heading_step))
    heights = [float(h) + 0.0 for h in args.heights]  # + 0.0: a -0 height is 0
    jobs = [(i * len(headings) + j, args.robot, args.limits, args.stroke, float(heading), height, angle,
             not args.quick) for i, height in enumerate(heights) for j, heading in enumerate(headings)]
    cells = run_pool(reach_cell, jobs, workers=workers, label="reach map", unit="cell", executor=executor,
                     address=address)
    optimum = np.array([c.optimum for c in cells]).reshape(len(heights), len(headings))
    verified = np.array([c.verified for c in cells]).reshape(len(heights), len(headings))
    setting = f"{args.robot}, {args.limits} limits, {args.stroke} stroke, approach {args.approach_deg:g} deg"
    header = "height [m] \\ heading [deg] " + " ".join(f"{math.degrees(h):6.0f}" for h in headings)

    def table(values: np.ndarray) -> list[str]:
        return [f"{number(height, 2):>26} " + " ".join("     —" if not d > 0 else f"{d:6.2f}" for d in row)
                for height, row in zip(heights, values)]

    lines: list[str] = []
    if not args.quick:
        lines += [f"farthest throw [m] that 'tossopt plan' plans, verified by planning it to "
                  f"{REACH_RESOLUTION * 100:g} cm ({setting}; — : none planned):", header, *table(verified), ""]
    lines += [f"reach problem's optimum [m] ({setting}): a local optimum, not checked along the whole "
              f"trajectory, so 'tossopt plan' may refuse a throw that far, or plan one a little farther:",
              header, *table(optimum)]
    print("\n".join(lines))
    if png is not None:
        from ..viz.figures import reach_map

        if args.quick:
            reach_map(headings, np.array(heights), optimum, path=png, label="reach problem's optimum [m], not verified",
                      title=f"farthest throw, the reach problem's optimum: {setting}")
        else:
            reach_map(headings, np.array(heights), verified, path=png, optimum=optimum,
                      label="farthest throw planned [m]", title=f"farthest throw, verified by planning it: {setting}")
        print(f"wrote {png}")
    return 0
