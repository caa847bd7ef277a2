"""Reach map and coverage of the arms of example-robot-data (or any shipped arm), datasheet limits.

The machinery is the iiwa's own, with the arm as an argument:

1. **Reach map** (``planner_reach.measure``, what ``tossopt reach`` does): per height and heading,
   the reach problem's optimum beside the farthest distance ``plan()`` plans on a 1 cm grid
   (a plan there, a refusal 1 cm farther), cold and from the reach solution; approach −45°,
   free stroke.
2. **Coverage** (``planner_domain.coverage_job``): seeded requests over the domain (distance
   0.4–3.3 m, any heading, height −1..1 m; a third exact angles, a third ranges, a third any
   angle) through ``Planner.plan`` and through the exhaustive multi-start reference
   ``tossopt.planning.reference.exhaustive(starts=64)``; the share of the reference's hits ``plan()`` hits too
   (target ≥ 99 %), and every returned plan re-checked with numeric Pinocchio (landing ≤ 1 mm,
   angle ≤ 0.1°).

    python benchmarks/arm_reach_coverage.py --robot panda --quick   # a few minutes
    python benchmarks/arm_reach_coverage.py --robot panda ur5 xarm7  # the full run (an hour or more on 2 cores)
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
import planner_domain  # noqa: E402
import planner_reach  # noqa: E402
from planner_common import Progress, environment, header, markdown_table, run_jobs, write_results  # noqa: E402

HEIGHTS = (-0.5, 0.0, 0.5)
ANGLE_DEG = -45.0


def reach_map(robot: str, headings: list[float], workers: int) -> list[dict[str, Any]]:
    jobs = [(robot, "datasheet", "free", height, ANGLE_DEG, heading) for height in HEIGHTS for heading in headings]
    rows = run_jobs(planner_reach.measure, jobs, workers, Progress(len(jobs), f"{robot} reach"))
    return [{k: v for k, v in row.items() if k != "probes"} for row in rows]


def coverage(robot: str, n: int, seed: int, workers: int) -> dict[str, Any]:
    requests = planner_domain.sample_requests(np.random.default_rng([seed, 1]), n, ((robot, "datasheet", "free"),))
    rows = planner_domain.run_pool(planner_domain.coverage_job, list(enumerate(requests)), workers,
                                   f"{robot} coverage")
    hits = [r for r in rows if r["reference"]["planned"]]
    both = [r for r in hits if r["plan"]["planned"]]
    wrong = [r for r in rows if r["plan"]["wrong"] or r["reference"]["wrong"]]
    crashes = [r for r in rows if r["plan"]["crash"] or r["reference"]["crash"]]
    times = [r["plan"]["time"] for r in rows]
    return {"requests": n, "plan_planned": sum(r["plan"]["planned"] for r in rows), "reference_hits": len(hits),
            "both": len(both), "share": len(both) / len(hits) if hits else math.nan,
            "plan_only": sum(r["plan"]["planned"] and not r["reference"]["planned"] for r in rows),
            "missed": [r["request"] for r in hits if not r["plan"]["planned"]],
            "wrong": [(r["request"], r["plan"]["wrong"] or r["reference"]["wrong"]) for r in wrong],
            "crashes": [r["plan"]["crash"] or r["reference"]["crash"] for r in crashes],
            "budget_spent": sum(r["plan"]["budget_spent"] for r in rows),
            "plan_median_s": float(np.median(times)), "rows": rows}


def metres(value: float) -> str:
    return f"{value:.2f}" if math.isfinite(value) else "—"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", nargs="+", default=["panda", "ur5", "xarm7"], help="shipped arms to measure")
    parser.add_argument("--quick", action="store_true", help="headings 0 and 180 deg, 24 coverage requests per arm")
    parser.add_argument("--requests", type=int, default=None, help="coverage requests per arm (default 24, 96)")
    parser.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    parser.add_argument("--seed", type=int, default=15)
    args = parser.parse_args()
    env = environment()
    headings = [0.0, 180.0] if args.quick else [0.0, 45.0, 90.0, 135.0, 180.0, 225.0, 270.0, 315.0]
    n = args.requests or (24 if args.quick else 96)
    command = "python benchmarks/arm_reach_coverage.py " + " ".join(sys.argv[1:])
    results: dict[str, Any] = {"environment": env, "command": command, "arms": {}}
    lines = [header("Reach and coverage of the arms of example-robot-data (datasheet limits)", command, env)]
    for robot in args.robot:
        t0 = time.perf_counter()
        mapped = planner_domain.map_reach(((robot, "datasheet", "free"),))  # the workers load it
        rows = reach_map(robot, headings, args.workers)
        cover = coverage(robot, n, args.seed, args.workers)
        results["arms"][robot] = {"reach": rows, "coverage": cover, "wall_time": time.perf_counter() - t0,
                                  "reach_map_time": mapped}
        table = []
        for height in HEIGHTS:
            cells = {r["heading"]: r for r in rows if r["height"] == height}
            table.append([f"{height:+.1f}", *(f"{metres(cells[h]['cold'])} ({metres(cells[h]['reach_problem'])})"
                                              for h in headings)])
        lines += [f"\n## {robot}\n", f"Verified reach [m] cold (reach problem's optimum), approach {ANGLE_DEG:g}°, "
                  "free stroke:\n", markdown_table(["z [m]", *(f"{h:g}°" for h in headings)], table),
                  f"\nCoverage: {cover['both']}/{cover['reference_hits']} of the exhaustive search's hits "
                  f"({100 * cover['share']:.1f} %); plan() alone planned {cover['plan_only']} more; "
                  f"{len(cover['wrong'])} wrong plans, {len(cover['crashes'])} crashes, "
                  f"{cover['budget_spent']} budget-spent refusals, of {n} requests; plan() median "
                  f"{1e3 * cover['plan_median_s']:.0f} ms.\n"]
        for request in cover["missed"]:
            lines.append(f"- missed: {request}")
        # Written after each arm, so that a run stopped early keeps the arms it measured (and says so).
        left = args.robot[len(results["arms"]):]
        note = [f"\n(The run was still to measure {', '.join(left)}: this file holds the arms before.)"] if left else []
        json_path, md_path = write_results("arm_reach_coverage", args.quick, {**results, "left": left},
                                           "\n".join(lines + note))
    print("\n".join(lines))
    print(f"wrote {json_path} and {md_path}")


if __name__ == "__main__":
    main()
