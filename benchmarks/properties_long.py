"""The long property run: many random requests, each a checked plan or a typed error, never another.

Random requests (seeded, each from its own index): targets 0.3–8 m out, any heading, heights
−3..3 m, sometimes malformed (a NaN, two coordinates); approach requests exact (−89°..−1°),
ranges, ``None``, sometimes out of range; robot iiwa7 or iiwa14, limits datasheet or seed,
stroke free or seed. Each goes through ``tossopt.plan`` (default budget).

* Every returned plan is re-checked independently: the landing from numeric Pinocchio's release
  state and the closed-form descending crossing (within 1 mm; the approach angle within 0.1° of
  an exact request, inside a range's bounds, descending for ``None``); joint positions, speeds,
  accelerations and jerks at 1 ms samples; ``pinocchio.rnea`` torques at every sample; the motion
  safety check re-run; and the same request planned again must give the same plan. A plan failing
  any of these is a *wrong plan*.
* Every refusal must be a ``TossoptError``; anything else is an *untyped exception*.
* A refusal whose ``InfeasibleThrow.budget_spent`` is set is a *budget-spent* refusal (target: at
  most 1 % of the requests); those (up to ``--unbounded-sample``) are planned again with
  ``budget=None``, to show what the bound costs.
* The time of every call is recorded (each worker first builds its planners and waits for their
  compiled code: construction is not a call).

    python benchmarks/properties_long.py --quick      # 300 requests, about 3 min
    python benchmarks/properties_long.py              # 10,000 requests, 2 processes (about 1.5 h)
"""

from __future__ import annotations

import argparse
import math
import sys
import time
import traceback
from multiprocessing import get_context
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from planner_common import Progress, environment, header, markdown_table, write_results  # noqa: E402

LANDING_TOL = 1e-3  # m
ANGLE_TOL = math.radians(0.1)
BUDGET_REQUIRED = 0.01
"""Largest share of the requests a budget-spent refusal may answer."""
ROBOTS, LIMITS, STROKES = ("iiwa7", "iiwa14"), ("datasheet", "seed"), ("free", "seed")


def request(k: int, seed: int) -> dict:
    """The ``k``-th request of the run seeded ``seed`` (the same whatever the number of requests)."""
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
    stroke = "seed" if rng.random() < 0.2 else "free"
    return {"k": k, "target": target, "angle": angle, "limits": limits, "robot": robot, "stroke": stroke}


def _angle(req: dict) -> object:
    return tuple(req["angle"]) if isinstance(req["angle"], list) else req["angle"]


def _plan(req: dict, **options: object) -> object:
    import tossopt

    return tossopt.plan(req["target"], _angle(req), robot=req["robot"], limits=req["limits"],
                        stroke=req["stroke"], **options)


def problems_of(plan: object, req: dict) -> list[str]:
    """What an independent re-check finds wrong with a returned plan (empty if nothing)."""
    from tossopt.ballistics import descending_crossing
    from tossopt.checks import check_motion

    angle = _angle(req)
    target = np.asarray(req["target"], float)
    p, v = plan.robot.object_state(plan.release.q, plan.release.dq)
    crossing = descending_crossing(p, v, target[2])
    problems = []
    if crossing is None:
        problems.append("the ball never comes down through the target's height")
    else:
        miss = float(np.linalg.norm(crossing.position - target))
        if not miss <= LANDING_TOL:
            problems.append(f"lands {miss * 1e3:.3g} mm from the target")
        arrives = crossing.approach_angle
        if isinstance(angle, float):
            low = high = angle
        elif isinstance(angle, tuple):
            low, high = angle
        else:
            low, high = -math.pi / 2, 0.0
        if not low - ANGLE_TOL <= arrives <= high + ANGLE_TOL:
            problems.append(f"arrives at {math.degrees(arrives):.3f}°")
    times = plan.trajectory.times(1e-3)
    q, dq, ddq, dddq = plan.trajectory.sample(times)
    lim = plan.robot.limits
    if np.any(q < lim.position_lower - 1e-9) or np.any(q > lim.position_upper + 1e-9):
        problems.append("joint range")
    for name, values, bound in (("joint speed", dq, lim.velocity), ("joint acceleration", ddq, lim.acceleration),
                                ("joint jerk", dddq, lim.jerk)):
        if np.any(np.abs(values) > bound * (1 + 1e-6)):
            problems.append(name)
    if np.any(np.abs(plan.robot.torques(q, dq, ddq)) > lim.effort * (1 + 1e-9)):
        problems.append("torque")
    if not check_motion(plan.robot, plan.trajectory, p, v).safe:
        problems.append("unsafe motion")
    import tossopt

    try:
        again = _plan(req)
    except tossopt.TossoptError as err:
        problems.append(f"not repeatable: the same request refused the second time ({type(err).__name__})")
    else:
        if not np.allclose(again.solution, plan.solution, atol=1e-9, rtol=0):
            problems.append("not repeatable: a different plan the second time")
    return problems


def check(req: dict) -> dict:
    import tossopt

    out = {"k": req["k"], "outcome": "", "seconds": 0.0, "problem": "", "budget_spent": False}
    t0 = time.perf_counter()
    try:
        plan = _plan(req)
    except tossopt.TossoptError as err:
        out["seconds"] = time.perf_counter() - t0
        out["outcome"] = type(err).__name__
        out["budget_spent"] = bool(getattr(err, "budget_spent", False))
        return out
    except Exception:  # noqa: BLE001 - counting exactly these is the point of this benchmark
        out["seconds"] = time.perf_counter() - t0
        out["outcome"] = "untyped exception"
        out["problem"] = traceback.format_exc(limit=3)
        return out
    out["seconds"] = time.perf_counter() - t0
    out["outcome"] = "plan"
    try:
        problems = problems_of(plan, req)
    except Exception:  # noqa: BLE001 - a re-check or a re-plan that raises is a finding too
        problems = ["re-check raised: " + traceback.format_exc(limit=3)]
    out["problem"] = "; ".join(problems)
    if problems:
        out["outcome"] = "wrong plan"
    return out


def warm_up() -> None:
    """Each worker builds its planners (and their tables) and waits for their compiled code before
    any call is timed, so that calls are timed as every later process runs them (from the cache)."""
    import contextlib

    import tossopt
    from tossopt.planning.planner import get_planner

    for robot in ROBOTS:
        for limits in LIMITS:
            for stroke in STROKES:
                planner = get_planner(robot, limits, stroke)
                planner.table  # noqa: B018 - built here, not inside a timed call
                with contextlib.suppress(tossopt.TossoptError):
                    planner.plan((1.5, 0.3, 0.0), -0.7)
                if not planner.wait_compiled(900):
                    print(f"warning: {robot}, {limits}, {stroke} runs without compiled code (no C compiler?)",
                          flush=True)


def map_reach() -> float:
    """Complete every planner's reach map before the workers start (once per machine: kept in the
    cache, which the workers load; a map completing during the run would change what a refusal
    says between a request and its repeat). Returns the time [s]."""
    from tossopt.planning.planner import get_planner

    started = time.perf_counter()
    for robot in ROBOTS:
        for limits in LIMITS:
            for stroke in STROKES:
                get_planner(robot, limits, stroke).prepare()
    return time.perf_counter() - started


def unbounded(req: dict) -> dict:
    """The same request with no search budget: was a throw there?"""
    import tossopt

    t0 = time.perf_counter()
    try:
        _plan(req, budget=None)
        found = True
    except tossopt.TossoptError:
        found = False
    return {"k": req["k"], "found": found, "seconds": time.perf_counter() - t0}


def describe(req: dict) -> str:
    target = req["target"]
    shown = "(" + ", ".join(f"{v:.4f}" for v in target) + ")"
    angle = _angle(req)
    if isinstance(angle, tuple):
        angle_text = f"({math.degrees(angle[0]):.2f}°, {math.degrees(angle[1]):.2f}°)"
    else:
        angle_text = "None" if angle is None else f"{math.degrees(angle):.2f}°"
    return f"{req['robot']}/{req['limits']}/{req['stroke']} target {shown} angle {angle_text}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="300 requests")
    parser.add_argument("-n", type=int, default=None, help="requests (default 10,000, quick 300)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=5)
    parser.add_argument("--unbounded-sample", type=int, default=100,
                        help="budget-spent refusals planned again without a budget (the first ones by index)")
    args = parser.parse_args()
    n = args.n or (300 if args.quick else 10000)
    env = environment()
    reqs = [request(k, args.seed) for k in range(n)]
    results = []
    print(f"property run: {n} requests, {args.workers} process(es); each worker builds its planners first",
          flush=True)
    mapped = map_reach()
    with get_context("spawn").Pool(args.workers, initializer=warm_up) as pool:
        started = time.perf_counter()
        progress = Progress(n, "properties")
        for res in pool.imap_unordered(check, reqs, chunksize=4):
            results.append(res)
            progress.step()
        wall = time.perf_counter() - started
        results.sort(key=lambda r: r["k"])
        spent = [reqs[r["k"]] for r in results if r["budget_spent"]][:args.unbounded_sample]
        rechecked = list(pool.imap(unbounded, spent, chunksize=1))
    outcomes: dict[str, int] = {}
    for r in results:
        name = r["outcome"] + (" (budget spent)" if r["budget_spent"] else "")
        outcomes[name] = outcomes.get(name, 0) + 1
    seconds = np.array([r["seconds"] for r in results])
    wrong = [r for r in results if r["outcome"] == "wrong plan"]
    untyped = [r for r in results if r["outcome"] == "untyped exception"]
    budget = sum(r["budget_spent"] for r in results)
    plans = sum(r["outcome"] in ("plan", "wrong plan") for r in results)
    slowest = sorted(results, key=lambda r: -r["seconds"])[:5]
    command = "python benchmarks/properties_long.py" + (" --quick" if args.quick else "") + (
        f" -n {n}" if args.n else "") + (f" --seed {args.seed}" if args.seed != 5 else "")
    md = header("Long property run", command, env)
    md += (f"\n{n} random requests (seed {args.seed}; see the script's docstring), {args.workers} processes, "
           f"{wall:.0f} s (the reach maps completed before, {mapped:.0f} s). Wanted: no wrong plans, no untyped "
           "exceptions, budget-spent refusals at most "
           f"{BUDGET_REQUIRED:.0%} of the requests. Times are wall clock on a shared machine.\n\n")
    summary = [
        ["requests", n, ""],
        ["plans found", plans, ""],
        ["wrong plans (the independent re-check failed)", len(wrong), "0"],
        ["untyped exceptions", len(untyped), "0"],
        ["budget-spent refusals", f"{budget} ({100 * budget / n:.2f} % of the requests)",
         f"≤ {BUDGET_REQUIRED:.0%}: {'met' if budget <= BUDGET_REQUIRED * n else 'NOT met'}"],
        ["budget-spent refusals planned again with `budget=None`", len(rechecked), ""],
        ["... of which a throw was found", sum(r["found"] for r in rechecked), ""],
        ["... their median time with `budget=None` [s]",
         float(np.median([r["seconds"] for r in rechecked])) if rechecked else math.nan, ""],
        ["median call [s]", float(np.median(seconds)), ""],
        ["calls over 1 s", f"{int(np.sum(seconds > 1.0))} ({np.mean(seconds > 1.0):.1%})", ""],
        ["slowest call [s]", float(seconds.max()), ""],
    ]
    md += markdown_table(["quantity", "value", "wanted"], summary) + "\n\n"
    md += "Outcomes:\n\n" + markdown_table(["outcome", "requests"], sorted(outcomes.items())) + "\n\n"
    kinds = sorted(outcomes)
    rows = []
    for robot in ROBOTS:
        for limits in LIMITS:
            for stroke in STROKES:
                mine = [r for r in results if (reqs[r["k"]]["robot"], reqs[r["k"]]["limits"],
                                               reqs[r["k"]]["stroke"]) == (robot, limits, stroke)]
                names = [r["outcome"] + (" (budget spent)" if r["budget_spent"] else "") for r in mine]
                rows.append([f"{robot}/{limits}/{stroke}", *(names.count(kind) for kind in kinds),
                             sum(r["seconds"] > 1.0 for r in mine),
                             max((r["seconds"] for r in mine), default=math.nan)])
    md += "Outcomes per robot, limits and stroke:\n\n" + markdown_table(
        ["robot/limits/stroke", *kinds, "calls over 1 s", "slowest [s]"], rows) + "\n\n"
    md += "Slowest calls:\n\n" + markdown_table(
        ["#", "request", "outcome", "seconds"],
        [[r["k"], describe(reqs[r["k"]]), r["outcome"] + (" (budget spent)" if r["budget_spent"] else ""),
          r["seconds"]] for r in slowest]) + "\n"
    if rechecked:
        found = [r for r in rechecked if r["found"]]
        md += (f"\nBudget-spent refusals that plan with `budget=None` ({len(found)} of {len(rechecked)} "
               "re-planned):\n\n" + (markdown_table(["#", "request", "seconds with budget=None"],
                                                     [[r["k"], describe(reqs[r["k"]]), r["seconds"]] for r in found])
                                     if found else "None.") + "\n")
    if wrong or untyped:
        md += "\nWrong plans and untyped exceptions:\n\n"
        for r in wrong + untyped:
            md += f"- #{r['k']} {describe(reqs[r['k']])}: {r['outcome']}\n\n```\n{r['problem'].rstrip()}\n```\n"
    print()
    print(md)
    data = {"benchmark": "properties_long", "quick": args.quick, "n": n, "seed": args.seed,
            "workers": args.workers, "wall_time": wall, "reach_map_time": mapped, "environment": env,
            "summary": {"plans": plans, "wrong_plans": len(wrong), "untyped": len(untyped),
                        "budget_spent": budget, "budget_share": budget / n, "slowest_s": float(seconds.max())},
            "results": results, "unbounded": rechecked}
    paths = write_results("properties_long", args.quick, data, md)
    print("wrote", *(p.name for p in paths))


if __name__ == "__main__":
    main()
