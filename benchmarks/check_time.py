"""Time of the plan checks (``tossopt.verify.verify_plan``) on a fixed set of planned throws.

Plans 20 throws of the iiwa 7 under datasheet limits (targets 1.4–2.6 m away, headings −60..60°,
heights −0.3..0.3 m, approach angles −35..−60°, a seeded draw; refusals are skipped and more are
drawn), waits for the checks' compiled code, then times ``verify_plan`` on every plan: each plan
``--repeats`` times in a row, the median kept. Prints the per-plan medians and their mean and
median, and, with ``--threads N``, the same plans checked from N threads at once (the wall time
per plan and whether every thread's checks equal the sequential ones).

    python benchmarks/check_time.py
    python benchmarks/check_time.py --repeats 50 --threads 8 --json out.json

Run it at two commits on the same machine, one after the other, to compare them.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np


def plans(count: int, seed: int) -> list:
    """``count`` throws of the seeded draw that the planner returns (refusals skipped)."""
    import tossopt

    rng = np.random.default_rng(seed)
    found = []
    while len(found) < count:
        distance, heading = rng.uniform(1.4, 2.6), math.radians(rng.uniform(-60.0, 60.0))
        target = (distance * math.cos(heading), distance * math.sin(heading), rng.uniform(-0.3, 0.3))
        try:
            found.append(tossopt.plan(target, math.radians(rng.uniform(-60.0, -35.0))))
        except tossopt.InfeasibleThrow:
            continue
    return found


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("-n", type=int, default=20, help="plans (default 20)")
    parser.add_argument("--repeats", type=int, default=20, help="checks of each plan in a row (median kept)")
    parser.add_argument("--threads", type=int, default=0, help="also check the plans from this many threads")
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--json", default="", help="write the figures to this file")
    args = parser.parse_args()

    from tossopt import verify

    try:
        from tossopt.planning.planner import get_planner
    except ImportError:  # the planner's module before it moved to tossopt.planning
        from tossopt.planner import get_planner  # type: ignore[no-redef]

    planner = get_planner()
    robot, settings = planner.robot, planner.problem.settings
    if not verify.wait_compiled(robot, 900):
        print("warning: the checks' compiled code is not in use (no compiler?): timing the uncompiled functions")
    found = plans(args.n, args.seed)

    def check(plan):  # noqa: ANN001, ANN202
        return verify.verify_plan(robot, plan.trajectory, plan.target, plan.requested_angle, settings)

    medians = []
    for plan in found:
        check(plan)
        times = []
        for _ in range(args.repeats):
            start = time.perf_counter()
            check(plan)
            times.append(time.perf_counter() - start)
        medians.append(statistics.median(times))
    durations = [plan.trajectory.duration for plan in found]
    print(f"{len(found)} plans, strokes {min(durations):.2f}–{max(durations):.2f} s, "
          f"{args.repeats} checks each (median kept)")
    print("per plan [ms]: " + " ".join(f"{m * 1e3:.2f}" for m in medians))
    print(f"mean {statistics.mean(medians) * 1e3:.3f} ms, median {statistics.median(medians) * 1e3:.3f} ms")
    result = {"plans": len(found), "repeats": args.repeats, "per_plan_ms": [m * 1e3 for m in medians],
              "mean_ms": statistics.mean(medians) * 1e3, "median_ms": statistics.median(medians) * 1e3}
    if args.threads:
        sequential = [check(plan).to_dict() for plan in found]
        jobs = found * args.repeats
        with ThreadPoolExecutor(args.threads) as pool:
            start = time.perf_counter()
            results = list(pool.map(check, jobs))
            wall = time.perf_counter() - start
        same = all(r.to_dict() == sequential[k % len(found)] for k, r in enumerate(results))
        print(f"{args.threads} threads: {wall / len(jobs) * 1e3:.3f} ms of wall time per check; "
              f"every check equal to the sequential one: {same}")
        result |= {"threads": args.threads, "threaded_wall_ms_per_check": wall / len(jobs) * 1e3,
                   "threaded_equal": same}
    if args.json:
        with open(args.json, "w") as out:
            json.dump(result, out, indent=1)


if __name__ == "__main__":
    main()
