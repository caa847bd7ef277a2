"""Issue 2, reach: how far the iiwa throws under datasheet limits, free stroke next to the seed's.

For every approach angle (−30°, −45°, −60°), height (−0.5, 0, 0.5 m) and heading (0°, 45°, 90°,
135°, 180°), ``Planner.max_reach`` solves the reach problem. That figure is not trusted: it is
verified by calling ``tossopt.plan`` at (reach − 1 cm) along the heading, which runs the full
checks (1 ms limit samples, RNEA torques, landing and angle). If the plan fails there, the
target backs off in 2 cm steps until a plan succeeds; the verified distance is what is reported
(min / median / max over the headings). The same is done for ``stroke="seed"`` (the seed's A4/A6
stroke, A1 for heading) under the same datasheet limits, and one row for the iiwa 14.

When the first verification fails, two diagnostics are recorded: the full checks run directly
on the reach problem's own solution (``Planner._finish``), and ``Planner.plan`` started from that
solution (``initial_guess``), to tell "the reach problem overestimates" from "plan()'s starts
miss".

    python benchmarks/planner_reach.py --quick     # −45°, z = 0, headings 0° and 90°, < 60 s
    python benchmarks/planner_reach.py             # the full grid, 2 processes
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from multiprocessing import Pool
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from planner_common import Progress, environment, header, markdown_table, write_results  # noqa: E402

REQUIRED = 3.0  # m: iiwa 7, z = 0, −45°, free stroke
FIRST_BACKOFF = 0.01
STEP = 0.02
MAX_STEPS = 30  # 60 cm of back-off at most


def measure(job: tuple[str, str, float, float, float]) -> dict:
    import tossopt
    from tossopt import problem as pr
    from tossopt.errors import PlanCheckFailed
    from tossopt.planner import get_planner
    from tossopt.validation import MIN_TARGET_DISTANCE, parse_approach_angle

    robot, stroke, angle_deg, height, heading_deg = job
    angle = None if angle_deg is None else math.radians(angle_deg)
    heading = math.radians(heading_deg)
    P = get_planner(robot, "datasheet", stroke)
    t0 = time.perf_counter()
    reach, x = P.max_reach(heading, height, angle)
    reach_time = time.perf_counter() - t0
    out = {"robot": robot, "stroke": stroke, "angle_deg": angle_deg, "height": height,
           "heading_deg": heading_deg, "reach_problem": reach, "reach_time": reach_time,
           "verified": None, "backoff_steps": 0, "first_failure": None,
           "reach_solution_check": None, "plan_from_reach_solution": None}
    if reach <= 0:
        out["verified"] = 0.0
        out["note"] = "reach problem found no throw"
        return out
    direction = np.array([math.cos(heading), math.sin(heading), 0.0])
    request = parse_approach_angle(angle)
    # Diagnostic: the full checks on the reach problem's own solution, at its own target.
    try:
        P._finish(reach * direction + np.array([0, 0, height]), request, x, {})
        out["reach_solution_check"] = "passed"
    except PlanCheckFailed as exc:
        out["reach_solution_check"] = f"failed: {exc}"
    d = reach - FIRST_BACKOFF
    t1 = time.perf_counter()
    for step in range(MAX_STEPS + 1):
        if d < MIN_TARGET_DISTANCE:
            break
        target = d * direction + np.array([0.0, 0.0, height])
        try:
            plan = tossopt.plan(target, angle, robot=robot, limits="datasheet", stroke=stroke)
        except tossopt.InfeasibleThrow as exc:
            if step == 0:
                out["first_failure"] = exc.reason
                guess = x.copy()
                guess[pr.IDX_REACH] = 0.0  # a plan fixes the reach variable at 0
                try:
                    P.plan(target, angle, initial_guess=guess)
                    out["plan_from_reach_solution"] = "succeeded"
                except tossopt.InfeasibleThrow as exc2:
                    out["plan_from_reach_solution"] = f"failed: {exc2.reason}"
            d -= STEP
            continue
        out["verified"] = float(d)
        out["backoff_steps"] = step
        out["plan_checks"] = {"max_speed_ratio": plan.checks.max_speed_ratio,
                              "max_torque_ratio": plan.checks.max_torque_ratio,
                              "max_acceleration_ratio": plan.checks.max_acceleration_ratio,
                              "release_speed": plan.release.speed,
                              "release_height": float(plan.release.position[2])}
        break
    else:
        out["note"] = f"no plan within {MAX_STEPS * STEP * 100:.0f} cm below the reach figure"
    if out["verified"] is None and "note" not in out:
        out["note"] = "backed off below the closest allowed target"
    out["verify_time"] = time.perf_counter() - t1
    return out


def _angle(a: float | None) -> str:
    return "any" if a is None else f"{a:.0f}"


def _stats(values: list[float | None]) -> tuple[float, float, float]:
    vals = [v if v is not None else 0.0 for v in values]
    if not vals:
        return (math.nan,) * 3
    return min(vals), statistics.median(vals), max(vals)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="−45°, z = 0, headings 0° and 90° (CI)")
    parser.add_argument("--workers", type=int, default=None, help="processes (default 2, quick 1)")
    parser.add_argument("--no-iiwa14", action="store_true", help="skip the iiwa 14 row")
    args = parser.parse_args()
    workers = args.workers or (1 if args.quick else 2)
    if args.quick:
        angles, heights, headings = [-45.0, None], [0.0], [0.0, 90.0]
    else:
        angles = [-30.0, -45.0, -60.0, None]
        heights, headings = [-0.5, 0.0, 0.5], [0.0, 45.0, 90.0, 135.0, 180.0]
    jobs = [("iiwa7", s, a, h, hd) for s in ("free", "seed") for a in angles for h in heights
            for hd in headings]
    if not args.quick and not args.no_iiwa14:
        jobs += [("iiwa14", "free", -45.0, 0.0, hd) for hd in headings]
    env = environment()
    print(f"planner reach: {len(jobs)} (robot, stroke, angle, height, heading) cases, "
          f"{workers} process(es)", flush=True)
    start = time.perf_counter()
    progress = Progress(len(jobs), "reach", every=15.0)
    results = []
    if workers > 1:
        with Pool(workers) as pool:
            for r in pool.imap_unordered(measure, jobs):
                results.append(r)
                progress.step(f"({r['stroke']} {_angle(r['angle_deg'])}° z={r['height']:+.1f} "
                              f"{r['heading_deg']:.0f}°: {r['verified']})")
    else:
        for job in jobs:
            r = measure(job)
            results.append(r)
            progress.step()
    wall = time.perf_counter() - start
    key = lambda r: (r["robot"], r["stroke"], 999 if r["angle_deg"] is None else -r["angle_deg"],  # noqa: E731
                     r["height"], r["heading_deg"])
    results.sort(key=key)

    def group(robot: str, stroke: str, a: float, h: float) -> list[dict]:
        return [r for r in results if r["robot"] == robot and r["stroke"] == stroke
                and r["angle_deg"] == a and r["height"] == h]

    rows = []
    for a in angles:
        for h in heights:
            row: list = [_angle(a), f"{h:+.1f}"]
            for stroke in ("free", "seed"):
                g = group("iiwa7", stroke, a, h)
                lo, med, hi = _stats([r["verified"] for r in g])
                raw = statistics.median(r["reach_problem"] for r in g)
                row += [f"{lo:.2f} / {med:.2f} / {hi:.2f}", f"{raw:.2f}"]
            rows.append(row)
    table = markdown_table(
        ["approach [°]", "height [m]", "free: verified min / median / max [m]", "free: reach problem median [m]",
         "seed stroke: verified min / median / max [m]", "seed stroke: reach problem median [m]"], rows)
    heading_rows = []
    for r in results:
        heading_rows.append([r["robot"], r["stroke"], _angle(r['angle_deg']), f"{r['height']:+.1f}",
                             f"{r['heading_deg']:.0f}", f"{r['reach_problem']:.3f}",
                             "–" if r["verified"] is None else f"{r['verified']:.2f}", r["backoff_steps"],
                             r.get("reach_solution_check") or "–",
                             r.get("first_failure") or "", r.get("plan_from_reach_solution") or ""])
    detail = markdown_table(["robot", "stroke", "approach [°]", "z [m]", "heading [°]", "reach problem [m]",
                             "verified [m]", "2 cm back-offs", "full checks on reach solution",
                             "plan() failure at reach − 1 cm", "plan() from reach solution"],
                            heading_rows)
    req = group("iiwa7", "free", -45.0, 0.0)
    req_min = _stats([r["verified"] for r in req])[0] if req else math.nan
    req_med = _stats([r["verified"] for r in req])[1] if req else math.nan
    met = req_min >= REQUIRED
    iiwa14 = [r for r in results if r["robot"] == "iiwa14"]
    command = "python benchmarks/planner_reach.py" + (" --quick" if args.quick else "")
    md = header("Planner reach under datasheet limits (issue 2)", command, env)
    md += (f"\nHorizontal distance [m] from the base axis. 'Reach problem' is `Planner.max_reach`; "
           f"'verified' is the farthest distance at which `tossopt.plan` (full checks) succeeded, "
           f"starting at reach − 1 cm and backing off in 2 cm steps. Statistics over headings "
           f"{', '.join(f'{h:.0f}°' for h in headings)}; a heading where nothing was verified counts "
           f"as 0. Approach 'any' is `approach_angle=None` (any descending angle, the planner chooses). "
           f"iiwa 7, datasheet limits. Wall time {wall:.0f} s with {workers} process(es).\n\n")
    md += table + "\n\n"
    md += (f"Requirement (iiwa 7, z = 0, −45°, free stroke, ≥ {REQUIRED:.1f} m): min over headings "
           f"{req_min:.2f} m, median {req_med:.2f} m — {'met' if met else 'NOT met'}.\n")
    if iiwa14:
        lo, med, hi = _stats([r["verified"] for r in iiwa14])
        md += (f"\niiwa 14, datasheet limits, free stroke, −45°, z = 0: verified {lo:.2f} / {med:.2f} / "
               f"{hi:.2f} m (min / median / max over headings); reach problem median "
               f"{statistics.median(r['reach_problem'] for r in iiwa14):.2f} m.\n")
    md += "\nPer heading:\n\n" + detail + "\n"
    print()
    print(md)
    data = {"benchmark": "planner_reach", "quick": args.quick, "workers": workers, "wall_time": wall,
            "environment": env, "requirement": {"min_m": REQUIRED, "measured_min": req_min,
                                                "measured_median": req_med, "met": met},
            "results": results}
    paths = write_results("planner_reach", args.quick, data, md)
    print("wrote", *paths)


if __name__ == "__main__":
    main()
