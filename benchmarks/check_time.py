"""Time of the plan checks (``tossopt.checks.verify_plan``) on a fixed set of planned throws.

Plans 20 throws of the iiwa 7 under datasheet limits (targets 1.4–2.6 m away, headings −60..60°,
heights −0.3..0.3 m, approach angles −35..−60°, a seeded draw; refusals are skipped and more are
drawn), waits for the checks' compiled code, then times ``verify_plan`` on every plan: each plan
``--repeats`` times in a row, the median kept. Prints the per-plan medians and their mean and
median, and, with ``--threads N``, the same plans checked from N threads at once (the wall time
per plan and whether every thread's checks equal the sequential ones).

    python benchmarks/check_time.py
    python benchmarks/check_time.py --repeats 50 --threads 8 --json out.json

To compare two commits on the same throws (their planners may differ), save the throws at one
and load them at the other, one run after the other on the same machine:

    python benchmarks/check_time.py --save throws.json
    python benchmarks/check_time.py --load throws.json     # here, and at the other commit

or let the script do it, alternating the two source folders for a few rounds and keeping each
plan's best round (the least disturbed by other work on the machine):

    git archive <commit> | tar -x -C /tmp/other
    python benchmarks/check_time.py --compare /tmp/other --rounds 5

The package is imported from this checkout (or from ``$CHECK_TIME_SOURCE``), never from an
installed copy.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

SOURCE = Path(__file__).resolve().parents[1]
sys.path.insert(0, os.environ.get("CHECK_TIME_SOURCE", str(SOURCE)))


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


def saved(plans_: list) -> list[dict]:
    """What rebuilds each plan's checked throw: its stroke, release, target and angle request."""
    return [{"q_pre": p.trajectory.q_pre.tolist(), "q_post": p.trajectory.q_post.tolist(),
             "release_fraction": p.trajectory.release_fraction, "throw_time": p.trajectory.throw_time,
             "target": p.target.tolist(), "angle": [p.requested_angle.low, p.requested_angle.high]} for p in plans_]


def loaded(rows: list[dict], robot) -> list:  # noqa: ANN001
    """The throws of :func:`saved`, rebuilt, as objects with a plan's fields the checks read."""
    from types import SimpleNamespace

    from tossopt.trajectory import ThrowTrajectory
    from tossopt.validation import AngleRequest

    return [SimpleNamespace(trajectory=ThrowTrajectory.build(np.array(r["q_pre"]), np.array(r["q_post"]),
                                                             r["release_fraction"], r["throw_time"], robot.limits),
                            target=np.array(r["target"]), requested_angle=AngleRequest(*r["angle"]))
            for r in rows]


def compare(args: argparse.Namespace) -> None:
    """Check the same throws with this checkout and with ``args.compare``, alternating."""
    other = Path(args.compare).resolve()
    cache = Path(os.environ.get("TOSSOPT_CACHE", Path.home() / ".cache" / "tossopt"))
    other_cache = cache / f"other-{hashlib.sha256(bytes(other)).hexdigest()[:8]}"  # its libraries apart
    sources = {"this": (SOURCE, cache), "other": (other, other_cache)}
    with tempfile.TemporaryDirectory() as tmp:
        throws = args.load or str(Path(tmp) / "throws.json")
        if not args.load:
            subprocess.run([sys.executable, __file__, "-n", str(args.n), "--seed", str(args.seed), "--repeats", "1",
                            "--save", throws], check=True, stdout=subprocess.DEVNULL)
        best: dict[str, list[float]] = {}
        for round_ in range(args.rounds):
            for label, (source, own_cache) in sources.items():
                out = str(Path(tmp) / f"{label}.json")
                env = {**os.environ, "CHECK_TIME_SOURCE": str(source), "TOSSOPT_CACHE": str(own_cache)}
                subprocess.run([sys.executable, __file__, "--load", throws, "--repeats", str(args.repeats),
                                "--json", out], check=True, env=env, stdout=subprocess.DEVNULL)
                per_plan = json.loads(Path(out).read_text())["per_plan_ms"]
                best[label] = [min(a, b) for a, b in zip(best.get(label, per_plan), per_plan)]
                print(f"round {round_ + 1}, {label} ({source}): mean {statistics.mean(per_plan):.3f} ms")
    this, that = statistics.mean(best["this"]), statistics.mean(best["other"])
    print(f"each plan's best round: this {this:.3f} ms, other {that:.3f} ms per plan; this / other = {this / that:.2f}")
    if args.json:
        Path(args.json).write_text(json.dumps({"this_ms": best["this"], "other_ms": best["other"],
                                               "ratio": this / that, "rounds": args.rounds}, indent=1))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("-n", type=int, default=20, help="plans (default 20)")
    parser.add_argument("--repeats", type=int, default=20, help="checks of each plan in a row (median kept)")
    parser.add_argument("--threads", type=int, default=0, help="also check the plans from this many threads")
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--json", default="", help="write the figures to this file")
    parser.add_argument("--save", default="", help="write the planned throws to this file")
    parser.add_argument("--load", default="", help="check the throws of this file instead of planning")
    parser.add_argument("--compare", default="", help="another source folder: check the same throws with both")
    parser.add_argument("--rounds", type=int, default=5, help="rounds of --compare")
    args = parser.parse_args()
    if args.compare:
        compare(args)
        return

    import tossopt

    try:
        from tossopt.checks import verify_plan, wait_compiled
    except ModuleNotFoundError:  # --compare with a source folder from before the checks became a package
        from tossopt.verify import verify_plan, wait_compiled

    robot = tossopt.load_robot("iiwa7")
    # The checks read no problem settings; without a planner nothing else compiles while they are timed.
    settings = None
    if not wait_compiled(robot, 900):
        print("warning: the checks' compiled code is not in use (no compiler?): timing the uncompiled functions")
    found = loaded(json.loads(Path(args.load).read_text()), robot) if args.load else plans(args.n, args.seed)
    if args.save:
        with open(args.save, "w") as out:
            json.dump(saved(found), out)

    def check(plan):  # noqa: ANN001, ANN202
        return verify_plan(robot, plan.trajectory, plan.target, plan.requested_angle, settings)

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
