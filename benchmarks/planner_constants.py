"""The measurements behind the search's constants: how many table starts a request needs, and
what a smaller or larger release table would plan.

For a seeded sample of requests (iiwa 7, datasheet limits, free stroke; distance 0.3–3.3 m, any
heading, height ±1 m; a third exact angles −80°..−15°, a third ranges, a third ``None``), each
table size is built and every request is tried from up to 16 table starts in order (IPOPT
capped at ``search.MAX_ITER``): the table reports at which start the first plan came, so
``STARTS`` can be read off (the share of plans found within the first k starts), and how many
requests each size plans.

    python benchmarks/planner_constants.py [--requests N] [--sizes 4096 8192 16384]

Writes benchmarks/results/planner_constants.{json,md}.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from planner_common import environment, header  # noqa: E402

from tossopt.errors import PlanCheckFailed  # noqa: E402
from tossopt.planning import search  # noqa: E402
from tossopt.planning.planner import Planner  # noqa: E402
from tossopt.planning.problem import parameters  # noqa: E402
from tossopt.robot import load_robot  # noqa: E402
from tossopt.validation import parse_approach_angle  # noqa: E402

RESULTS = ROOT / "benchmarks" / "results"
MOST_STARTS = 16


def requests(count: int, seed: int = 5) -> list[tuple[np.ndarray, object]]:
    rng = np.random.default_rng(seed)
    out = []
    for i in range(count):
        distance, heading, height = rng.uniform(0.3, 3.3), rng.uniform(-math.pi, math.pi), rng.uniform(-1.0, 1.0)
        if i % 3 == 0:
            angle: object = math.radians(rng.uniform(-80.0, -15.0))
        elif i % 3 == 1:
            width = rng.uniform(10.0, 40.0)
            low = rng.uniform(-85.0, -5.0 - width)
            angle = (math.radians(low), math.radians(low + width))
        else:
            angle = None
        out.append((np.array([distance * math.cos(heading), distance * math.sin(heading), height]), angle))
    return out


def first_plan(planner: Planner, target: np.ndarray, angle: object, iterations: dict[str, list[int]]) -> int | None:
    """The 1-based index of the first of the table's starts that plans, or None; each solve's
    IPOPT iterations go into ``iterations["solved"]`` or ``iterations["failed"]``."""
    request = parse_approach_angle(angle)
    params = parameters(target, request.tan_low, request.tan_high, settings=planner.problem.settings)
    for k, start in enumerate(search.table_starts(planner, target, request, count=MOST_STARTS), 1):
        solution = planner.problem.solve(start.x, params, exact_angle=request.exact, max_iter=search.MAX_ITER)
        iterations["solved" if solution.success else "failed"].append(solution.iterations)
        if not solution.success:
            continue
        try:
            planner.finish(search.Record(request, target), solution, start)
            return k
        except PlanCheckFailed:
            continue
    return None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--requests", type=int, default=150)
    parser.add_argument("--sizes", type=int, nargs="+", default=[4096, 8192, 16384])
    args = parser.parse_args()
    sample = requests(args.requests)
    robot = load_robot("iiwa7", "datasheet")
    rows, started = [], time.time()
    for size in args.sizes:
        planner = Planner(robot, table_size=size)
        planner.wait_compiled(900)
        t0 = time.perf_counter()
        len(planner.table)
        built = time.perf_counter() - t0
        firsts = []
        iterations: dict[str, list[int]] = {"solved": [], "failed": []}
        cpu = time.process_time()
        for i, (target, angle) in enumerate(sample):
            firsts.append(first_plan(planner, target, angle, iterations))
            if (i + 1) % max(len(sample) // 10, 1) == 0:
                print(f"table {size}: {i + 1}/{len(sample)} requests", flush=True)
        found = [k for k in firsts if k is not None]
        within = {k: sum(f <= k for f in found) for k in (1, 2, 4, 8, 16)}
        cpu = time.process_time() - cpu
        solves = len(iterations["solved"]) + len(iterations["failed"])
        rows.append({"size": size, "rows": len(planner.table), "build_s": built, "planned": len(found),
                     "within": within, "firsts": firsts, "iterations": iterations,
                     "cpu_per_iteration_ms": 1e3 * cpu / max(sum(iterations["solved"]) + sum(iterations["failed"]), 1),
                     "solves": solves})
    sizes = " ".join(map(str, args.sizes))
    env = environment()
    md = [header("The search's constants, measured",
                 f"python benchmarks/planner_constants.py --requests {args.requests} --sizes {sizes}", env).rstrip(),
          "", "iiwa 7, datasheet limits, free "
          f"stroke; {len(sample)} requests (distance 0.3–3.3 m, any heading, height ±1 m; exact angles, ranges, "
          f"None); up to {MOST_STARTS} table starts each, IPOPT capped at {search.MAX_ITER} iterations. "
          f"Total {(time.time() - started) / 60:.1f} min.", "",
          "| table size | rows kept | build [s] | planned | within 1 start | 2 | 4 | 8 | 16 |",
          "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        w = r["within"]
        md.append(f"| {r['size']} | {r['rows']} | {r['build_s']:.2f} | {r['planned']} | {w[1]} | {w[2]} | {w[4]} | "
                  f"{w[8]} | {w[16]} |")
    md += ["", "IPOPT iterations of the table starts' solves (capped at the search's cap), and the process's CPU "
           "time per iteration over the whole sample (scoring, checks and solves included):", "",
           "| table size | solves that converged | their iterations: median / p90 / p99 / max | solves that failed | "
           "their median iterations | CPU per iteration [ms] |", "|---|---|---|---|---|---|"]
    for r in rows:
        ok, bad = np.array(r["iterations"]["solved"]), np.array(r["iterations"]["failed"])
        spread = " / ".join(f"{v:.0f}" for v in np.percentile(ok, [50, 90, 99])) + f" / {ok.max()}" if ok.size else "–"
        md.append(f"| {r['size']} | {ok.size} | {spread} | {bad.size} | "
                  f"{np.median(bad) if bad.size else float('nan'):.0f} | {r['cpu_per_iteration_ms']:.2f} |")
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "planner_constants.json").write_text(json.dumps({"environment": env, "rows": rows}, indent=1))
    (RESULTS / "planner_constants.md").write_text("\n".join(md) + "\n")
    print("\n".join(md))


if __name__ == "__main__":
    main()
