"""Issue 5's long run: many random requests, each a checked plan or a typed error, never another.

Random targets (0.3–8 m out, any heading, heights −3..3 m, sometimes malformed), random approach
requests (exact, ranges, None, sometimes out of range), random robot and limits names. Every
returned plan is re-checked independently (numeric Pinocchio and closed-form ballistics for the
landing and angle; 1 ms samples for joint limits; ``pinocchio.rnea`` torques at every sample; the
motion safety check re-run); every refusal must be a
``TossoptError``; the same request is planned twice and must give the same plan; the time of every
call is recorded (each worker first builds its planners: construction is not a call). Refusals
because the search budget was spent are counted apart, and a sample of them is planned again
without a budget, to show what the bound costs. Writes ``benchmarks/results/properties_long.{md,json}``.
Usage: ``python benchmarks/properties_long.py [-n 10000] [--workers 2] [--seed 5]``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import traceback
from multiprocessing import get_context
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from planner_common import commit_and_time  # noqa: E402


def request(k: int, seed: int) -> dict:
    rng = np.random.default_rng([seed, k])
    kind = rng.random()
    distance, heading = rng.uniform(0.3, 8.0), rng.uniform(-math.pi, math.pi)
    target: object = [distance * math.cos(heading), distance * math.sin(heading), rng.uniform(-3, 3)]
    if kind < 0.03:
        target = [float("nan"), 1.0, 0.0]
    elif kind < 0.05:
        target = [1.0, 2.0]
    angle_kind = rng.random()
    if angle_kind < 0.5:
        angle: object = float(rng.uniform(math.radians(-89), math.radians(-1)))
    elif angle_kind < 0.75:
        low = float(rng.uniform(math.radians(-89), math.radians(-20)))
        angle = [low, float(rng.uniform(low, 0.0))]
    elif angle_kind < 0.95:
        angle = None
    else:
        angle = float(rng.uniform(-3, 3))
    limits = "seed" if rng.random() < 0.2 else "datasheet"
    robot = "iiwa14" if rng.random() < 0.1 else "iiwa7"
    return {"k": k, "target": target, "angle": angle, "limits": limits, "robot": robot}


def check(req: dict) -> dict:
    import tossopt
    from tossopt.ballistics import descending_crossing
    from tossopt.checks import check_motion

    angle = tuple(req["angle"]) if isinstance(req["angle"], list) else req["angle"]
    out = {"k": req["k"], "outcome": "", "seconds": 0.0, "problem": ""}
    t0 = time.perf_counter()
    try:
        plan = tossopt.plan(req["target"], angle, robot=req["robot"], limits=req["limits"])
    except tossopt.TossoptError as err:
        out["seconds"] = time.perf_counter() - t0
        out["outcome"] = type(err).__name__
        if getattr(err, "budget_spent", False):
            out["outcome"] += " (search budget spent)"
        return out
    except Exception:  # noqa: BLE001 - counting exactly these is the point of this benchmark
        out["outcome"] = "untyped exception"
        out["problem"] = traceback.format_exc(limit=3)
        out["seconds"] = time.perf_counter() - t0
        return out
    out["seconds"] = time.perf_counter() - t0
    out["outcome"] = "plan"
    target = np.asarray(req["target"], float)
    p, v = plan.robot.object_state(plan.release.q, plan.release.dq)
    crossing = descending_crossing(p, v, target[2])
    problems = []
    if crossing is None or np.linalg.norm(crossing.position - target) > 1e-3:
        problems.append("landing")
    elif isinstance(angle, float) and abs(crossing.approach_angle - angle) > math.radians(0.1):
        problems.append("angle")
    times = plan.trajectory.times(1e-3)
    q, dq, ddq, _ = plan.trajectory.sample(times)
    lim = plan.robot.limits
    if np.any(np.abs(dq) > lim.velocity * (1 + 1e-6)) or np.any(q < lim.position_lower - 1e-9) or np.any(
            q > lim.position_upper + 1e-9) or np.any(np.abs(ddq) > lim.acceleration * (1 + 1e-6)):
        problems.append("joint limits")
    if np.any(np.abs(plan.robot.torques(q, dq, ddq)) > lim.effort * (1 + 1e-9)):
        problems.append("torque")
    if not check_motion(plan.robot, plan.trajectory, p, v).safe:
        problems.append("unsafe motion")
    again = tossopt.plan(req["target"], angle, robot=req["robot"], limits=req["limits"])
    if not np.allclose(again.solution, plan.solution, atol=1e-9, rtol=0):
        problems.append("not repeatable")
    out["problem"] = ", ".join(problems)
    if problems:
        out["outcome"] = "wrong plan"
    return out


def warm_up() -> None:
    """Each worker builds its planners (and their solvers) before it is timed: the one-off cost
    of construction is reported by ``planner_speed.py``, not counted as a call here. On a
    machine's first run the compiled code is built in the background meanwhile: it waits for
    it, as ``planner_speed.py`` does, so that the calls are timed as every later process runs
    them (from the cache)."""
    import contextlib

    import tossopt
    from tossopt.planning.planner import get_planner

    for robot in ("iiwa7", "iiwa14"):
        for limits in ("datasheet", "seed"):
            for target, angle in (((1.5, 0.3, 0.0), -0.7), ((6.0, 0.0, 0.0), -0.7), ((1.0, 0.0, 2.5), -1.2)):
                with contextlib.suppress(tossopt.TossoptError):
                    tossopt.plan(target, angle, robot=robot, limits=limits)
            if not get_planner(robot, limits).wait_compiled(900):
                print(f"warning: {robot}, {limits} runs without compiled code (no C compiler?)", flush=True)


def unbounded(req: dict) -> dict:
    """The same request with no search budget: was a throw there?"""
    import tossopt

    angle = tuple(req["angle"]) if isinstance(req["angle"], list) else req["angle"]
    t0 = time.perf_counter()
    try:
        tossopt.plan(req["target"], angle, robot=req["robot"], limits=req["limits"], budget=None)
        found = True
    except tossopt.TossoptError:
        found = False
    return {"k": req["k"], "found": found, "seconds": time.perf_counter() - t0}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("-n", type=int, default=10000)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=5)
    parser.add_argument("--unbounded-sample", type=int, default=100,
                        help="budget-spent refusals re-planned without a budget (the first ones by index)")
    args = parser.parse_args()
    reqs = [request(k, args.seed) for k in range(args.n)]
    results = []
    started = time.perf_counter()
    with get_context("spawn").Pool(args.workers, initializer=warm_up) as pool:
        for i, res in enumerate(pool.imap_unordered(check, reqs, chunksize=4), 1):
            results.append(res)
            print(f"\r  {i}/{args.n}", end="", file=sys.stderr, flush=True)
        print(file=sys.stderr)
        wall = time.perf_counter() - started
        results.sort(key=lambda r: r["k"])
        spent = [reqs[r["k"]] for r in results if "budget spent" in r["outcome"]][:args.unbounded_sample]
        rechecked = list(pool.imap(unbounded, spent, chunksize=2))
    outcomes: dict[str, int] = {}
    for r in results:
        outcomes[r["outcome"]] = outcomes.get(r["outcome"], 0) + 1
    seconds = np.array([r["seconds"] for r in results])
    slow = int(np.sum(seconds > 1.0))
    commit, stamp = commit_and_time()
    lines = [
        "# Long property run (issue 5)",
        "",
        f"`python benchmarks/properties_long.py -n {args.n}` — commit `{commit}`, {stamp}, "
        f"{args.workers} processes, {wall:.0f} s. Issue 5 asks for 0 wrong plans and 0 untyped exceptions "
        "over 10,000 requests, and no call over a second.",
        "",
        "| quantity | value |",
        "|---|---|",
        f"| requests | {args.n} |",
    ]
    lines += [f"| {name} | {count} |" for name, count in sorted(outcomes.items())]
    lines += [
        f"| wrong plans | {outcomes.get('wrong plan', 0)} |",
        f"| untyped exceptions | {outcomes.get('untyped exception', 0)} |",
        f"| median call [s] | {np.median(seconds):.3f} |",
        f"| calls over 1 s | {slow} ({slow / args.n:.1%}) |",
        f"| slowest call [s] | {seconds.max():.2f} |",
        f"| budget-spent refusals re-planned with `budget=None` | {len(rechecked)} (the first by index) |",
        f"| ... of which a throw was found | {sum(r['found'] for r in rechecked)} |",
        f"| ... their median time with `budget=None` [s] | "
        f"{np.median([r['seconds'] for r in rechecked]) if rechecked else float('nan'):.2f} |",
    ]
    profiles = sorted({(q["robot"], q["limits"]) for q in reqs})
    kinds = sorted(outcomes)
    lines += ["", "Outcomes per robot and limits profile:", "",
              "| robot, limits | " + " | ".join(kinds) + " | calls over 1 s |",
              "|---|" + "---|" * (len(kinds) + 1)]
    for robot, limits in profiles:
        mine = [r for r in results if (reqs[r["k"]]["robot"], reqs[r["k"]]["limits"]) == (robot, limits)]
        counts = [sum(r["outcome"] == kind for r in mine) for kind in kinds]
        lines.append(f"| {robot}, {limits} | " + " | ".join(str(c) for c in counts)
                     + f" | {sum(r['seconds'] > 1.0 for r in mine)} |")
    slowest = sorted(results, key=lambda r: -r["seconds"])[:5]
    lines += ["", "Slowest calls (request index, outcome, seconds): "
              + "; ".join(f"{r['k']}, {r['outcome']}, {r['seconds']:.2f}" for r in slowest) + "."]
    text = "\n".join(lines) + "\n"
    print(text)
    (HERE / "results" / "properties_long.md").write_text(text)
    (HERE / "results" / "properties_long.json").write_text(json.dumps(
        {"commit": commit, "time": stamp, "n": args.n, "seed": args.seed, "results": results,
         "unbounded": rechecked}, indent=1))


if __name__ == "__main__":
    main()
