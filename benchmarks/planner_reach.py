"""Reach: the reach problem's optimum beside the farthest throw ``plan()`` actually plans.

One row per (robot, limits, stroke), height (−0.5, 0, 0.5 m) and approach angle (exact −30°,
−45°, −60°, or ``None``: any descending angle), at heading 0°; the iiwa 7's figure under
datasheet limits (free stroke, z = 0, −45°) also at headings 45°, 90°, 135° and 180°.

* **Reach problem**: ``Planner.max_reach(heading, height, angle)``, the reach problem's local
  optimum (the throw problem with the target's distance set free and maximised). It leaves out
  checks a plan must pass (the whole trajectory's limits and torques, collisions, the release's
  finger clearance), so it is an estimate, not a figure to quote.
* **Verified, cold**: the farthest distance along the heading at which
  ``Planner.plan(target, angle)`` (default budget and diagnosis: what ``tossopt.plan`` does)
  returns a plan, on a 1 cm grid: a plan there and a refusal 1 cm farther. Found from the reach
  problem's optimum: if ``plan()`` plans there, stepping out 1, 2, 4, … cm to a refusal (the reach
  problem is a local optimum: a farther throw may exist), else stepping in 1, 2, 4, … cm to a
  plan; then halving the gap (``tossopt.cli.verified_reach``, what ``tossopt reach`` does).
  Where the reach problem found nothing, the search starts at the first of the ladder 0.5, 1, 2,
  4, …, 32 m that plans. Refusals need not be monotone in the distance: the figure is a distance
  that was planned, with a refusal 1 cm beyond it.
* **Verified, from the reach solution**: the same search where each distance ``plan()`` refuses
  cold is planned again with ``initial_guess=`` the reach problem's solution (its ``reach``
  variable set to 0: a throw to the reach problem's optimum, this far along the heading), so a
  throw the cold search misses near the reach problem's optimum is found. The table says which
  start gave the plan at the verified distance.

    python benchmarks/planner_reach.py --quick     # the iiwa 7 datasheet figure and its seed stroke, < 1 min
    python benchmarks/planner_reach.py             # every row, 2 processes (about 15-30 min)
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from planner_common import Progress, environment, header, markdown_table, run_jobs, write_results  # noqa: E402

REQUIRED = 3.1
"""The figure's target [m]: iiwa 7, datasheet limits, free stroke, z = 0, −45°, verified cold."""
GRID = 0.01
"""The distance grid [m] the verified reach is searched on."""
LADDER = (0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0)
"""Distances [m] tried when the reach problem found nothing."""
CONFIGS = tuple((robot, limits, stroke) for robot in ("iiwa7", "iiwa14") for limits in ("datasheet", "seed")
                for stroke in ("free", "seed"))
HEIGHTS = (-0.5, 0.0, 0.5)
ANGLES = (-30.0, -45.0, -60.0, None)
FIGURE = ("iiwa7", "datasheet", "free", 0.0, -45.0)
FIGURE_HEADINGS = (0.0, 45.0, 90.0, 135.0, 180.0)


class Probe:
    """``plan()`` along one heading and height, each distance asked once: cold, and (where the
    cold call refuses and a reach solution is given) from the reach solution."""

    def __init__(self, planner: Any, heading: float, height: float, angle: float | None,
                 guess: np.ndarray | None) -> None:
        self.planner, self.angle, self.guess = planner, angle, guess
        self.direction = np.array([math.cos(heading), math.sin(heading), 0.0])
        self.height = height
        self.cold: dict[float, dict[str, Any]] = {}
        self.warm: dict[float, dict[str, Any]] = {}
        self.seconds = 0.0

    def _call(self, distance: float, guess: np.ndarray | None) -> dict[str, Any]:
        from tossopt.errors import InfeasibleThrow

        target = distance * self.direction + np.array([0.0, 0.0, self.height])
        t0 = time.perf_counter()
        try:
            plan = self.planner.plan(target, None if self.angle is None else math.radians(self.angle),
                                     initial_guess=guess)
        except InfeasibleThrow as exc:
            out = {"planned": False, "reason": exc.reason, "budget_spent": bool(exc.budget_spent),
                   "max_distance": exc.max_distance}
        else:
            out = {"planned": True, "start": plan.solver.start, "release_speed": float(np.linalg.norm(
                plan.release.velocity)), "max_speed_ratio": plan.checks.max_speed_ratio,
                   "max_torque_ratio": plan.checks.max_torque_ratio}
        out["seconds"] = time.perf_counter() - t0
        self.seconds += out["seconds"]
        return out

    def cold_plans(self, distance: float) -> bool:
        if distance not in self.cold:
            self.cold[distance] = self._call(distance, None)
        return self.cold[distance]["planned"]

    def warm_plans(self, distance: float) -> bool:
        """Cold, or else from the reach solution."""
        if self.cold_plans(distance):
            return True
        if self.guess is None:
            return False
        if distance not in self.warm:
            self.warm[distance] = self._call(distance, self.guess)
        return self.warm[distance]["planned"]


def farthest(optimum: float, plans: Any) -> tuple[float, int]:
    """The farthest distance [m] on the grid that ``plans(distance)`` plans with a refusal one grid
    step beyond it (NaN if none was found), and the number of distances asked: the command line's
    own search (``tossopt.cli.verified_reach``) from the reach problem's optimum, or, where it found
    nothing, from the first of :data:`LADDER` that plans."""
    from tossopt.cli import verified_reach
    from tossopt.validation import MIN_TARGET_DISTANCE

    asked: set[float] = set()

    def ask(distance: float) -> bool:
        asked.add(distance)
        return bool(plans(distance))

    if not optimum >= MIN_TARGET_DISTANCE:
        optimum = next((distance for distance in LADDER if ask(distance)), math.nan)
        if not math.isfinite(optimum):
            return math.nan, len(asked)
    return verified_reach(optimum, ask, resolution=GRID), len(asked)


def measure(job: tuple[Any, ...]) -> dict[str, Any]:
    """One row: ``(robot, limits, stroke, height, angle, heading_deg[, robust])``."""
    from tossopt.planning.planner import get_planner

    robot, limits, stroke, height, angle, heading_deg = job[:6]
    robust = bool(job[6]) if len(job) > 6 else False
    planner = get_planner(robot, limits, stroke, robust=robust)
    planner.table  # noqa: B018 - built here, not inside a timed call
    heading = math.radians(heading_deg)
    t0 = time.perf_counter()
    optimum, solution = planner.max_reach(heading, height, None if angle is None else math.radians(angle))
    reach_time = time.perf_counter() - t0
    guess = None
    if optimum > 0:
        guess = np.array(solution, float)
        guess[planner.problem.layout["reach"]] = 0.0
    probe = Probe(planner, heading, height, angle, guess)
    cold, cold_asked = farthest(optimum, probe.cold_plans)
    warm, warm_asked = farthest(optimum, probe.warm_plans) if guess is not None else (cold, 0)
    out: dict[str, Any] = {"robot": robot, "limits": limits, "stroke": stroke, "robust": robust,
                           "height": height, "angle": angle,
                           "heading": heading_deg, "reach_problem": optimum, "reach_time": reach_time,
                           "cold": cold, "warm": warm, "cold_asked": cold_asked, "warm_asked": warm_asked,
                           "plan_seconds": probe.seconds,
                           "calls": len(probe.cold) + len(probe.warm)}
    if math.isfinite(cold):
        out["cold_plan"] = probe.cold[cold]
        beyond = probe.cold.get(round(cold + GRID, 9))
        out["cold_beyond"] = beyond
    if math.isfinite(warm):
        out["warm_plan"] = probe.cold[warm] if probe.cold[warm]["planned"] else probe.warm[warm]
        out["warm_by"] = "cold" if probe.cold[warm]["planned"] else "from the reach solution"
    out["probes"] = {"cold": {str(k): v for k, v in sorted(probe.cold.items())},
                     "from the reach solution": {str(k): v for k, v in sorted(probe.warm.items())}}
    return out


def metres(value: float) -> str:
    return f"{value:.2f}" if math.isfinite(value) else "none"


def angle_name(angle: float | None) -> str:
    return "any" if angle is None else f"{angle:.0f}"


def row_of(r: dict[str, Any]) -> list[Any]:
    beyond = r.get("cold_beyond") or {}
    said = beyond.get("reason", "")
    if beyond.get("budget_spent"):
        said += " (budget spent)"
    return [f"{r['robot']}/{r['limits']}/{r['stroke']}", f"{r['height']:+.1f}", angle_name(r["angle"]),
            f"{r['heading']:.0f}", f"{r['reach_problem']:.3f}", metres(r["cold"]),
            (r.get("cold_plan") or {}).get("start", ""), metres(r["warm"]), r.get("warm_by", ""),
            said.replace("|", "\\|"), r["calls"], f"{r['reach_time']:.1f}", f"{r['plan_seconds']:.1f}"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="the iiwa 7 datasheet figure and its seed stroke")
    parser.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    args = parser.parse_args()
    if args.quick:
        jobs = [("iiwa7", "datasheet", "free", 0.0, -45.0, 0.0), ("iiwa7", "datasheet", "free", 0.0, -45.0, 90.0),
                ("iiwa7", "datasheet", "seed", 0.0, -45.0, 0.0)]
    else:
        jobs = [(*config, height, angle, 0.0) for config in CONFIGS for height in HEIGHTS for angle in ANGLES]
        jobs += [(*FIGURE[:3], FIGURE[3], FIGURE[4], heading) for heading in FIGURE_HEADINGS[1:]]
    env = environment()
    print(f"planner reach: {len(jobs)} rows, {args.workers} process(es)", flush=True)
    start = time.perf_counter()
    results = run_jobs(measure, jobs, args.workers, Progress(len(jobs), "reach", every=30.0))
    wall = time.perf_counter() - start
    order = {job: k for k, job in enumerate(jobs)}
    results.sort(key=lambda r: order[(r["robot"], r["limits"], r["stroke"], r["height"], r["angle"], r["heading"])])

    figure = [r for r in results if (r["robot"], r["limits"], r["stroke"], r["height"], r["angle"]) == FIGURE]
    figure_cold = min((r["cold"] if math.isfinite(r["cold"]) else 0.0) for r in figure)
    figure_warm = min((r["warm"] if math.isfinite(r["warm"]) else 0.0) for r in figure)
    met = figure_cold >= REQUIRED
    beyond_optimum = [r for r in results if math.isfinite(r["cold"]) and r["cold"] > r["reach_problem"] + GRID]
    none_found = [r for r in results if r["reach_problem"] <= 0 and math.isfinite(r["cold"])]
    headers = ["robot/limits/stroke", "z [m]", "approach [°]", "heading [°]", "reach problem [m]",
               "verified, cold [m]", "start of that plan", "verified, from the reach solution [m]",
               "planned there by", "plan() 1 cm beyond the cold figure said", "plan() calls",
               "reach problem [s]", "plan() calls [s]"]
    command = "python benchmarks/planner_reach.py" + (" --quick" if args.quick else "")
    md = header("Reach: the reach problem beside the farthest throw plan() plans", command, env)
    md += ("\nHorizontal distance [m] from the base axis. 'Reach problem' is `Planner.max_reach(heading, height, "
           "angle)` (a local optimum; 0 where it found no throw). 'Verified, cold' is the farthest distance on a "
           f"{GRID * 100:g} cm grid at which `Planner.plan(target, angle)` (default budget, with its diagnosis: what "
           "`tossopt.plan` does) plans, with a refusal 1 cm beyond; it is searched from the reach problem's optimum "
           "(out while it plans, in while it refuses, then bisected) or, where that is 0, from the first that plans of "
           f"{', '.join(f'{d:g}' for d in LADDER)} m. 'Verified, from the reach solution': the same search where "
           "each distance refused cold is planned again with `initial_guess=` the reach problem's solution. "
           "Approach 'any' is `approach_angle=None`. 'none': nothing planned. Times are wall clock on a shared "
           f"machine. Wall time {wall / 60:.1f} min on {args.workers} process(es).\n\n")
    headings = ", ".join(f"{r['heading']:.0f}°" for r in figure)
    md += (f"**iiwa 7, datasheet limits, free stroke, z = 0, −45°: verified cold {figure_cold:.2f} m (the least "
           f"over headings {headings}; from the reach solution "
           f"{figure_warm:.2f} m; reach problem {max(r['reach_problem'] for r in figure):.3f} m); target ≥ "
           f"{REQUIRED:g} m: {'met' if met else 'NOT met'}.**\n\n")
    md += markdown_table(headers, [row_of(r) for r in results]) + "\n"
    if beyond_optimum:
        md += (f"\nRows where plan() plans beyond the reach problem's optimum ({len(beyond_optimum)}: the reach "
               "problem is a local optimum): " + "; ".join(
                   f"{r['robot']}/{r['limits']}/{r['stroke']} z {r['height']:+.1f} {angle_name(r['angle'])}°: "
                   f"{r['reach_problem']:.2f} → {r['cold']:.2f} m" for r in beyond_optimum) + ".\n")
    if none_found:
        md += (f"\nRows where the reach problem found no throw but plan() plans ({len(none_found)}): " + "; ".join(
            f"{r['robot']}/{r['limits']}/{r['stroke']} z {r['height']:+.1f} {angle_name(r['angle'])}°: "
            f"{r['cold']:.2f} m" for r in none_found) + ".\n")
    print()
    print(md)
    data = {"benchmark": "planner_reach", "quick": args.quick, "workers": args.workers, "wall_time": wall,
            "environment": env, "grid_m": GRID,
            "figure": {"required_m": REQUIRED, "verified_cold_m": figure_cold, "verified_warm_m": figure_warm,
                       "met": met},
            "results": results}
    paths = write_results("planner_reach", args.quick, data, md)
    print("wrote", *(p.name for p in paths))


if __name__ == "__main__":
    main()
