"""Issue 2, speed: tossopt.plan cold and warm-started, next to the seed's DE baseline, in one run.

Same targets, same model (iiwa 7, datasheet limits for both; the DE baseline ignores limits, as
the seed did, and only reports how far over them it goes). One process, no parallel work, so
the timings do not compete with each other. Per base target, in this order:

1. ``seed_plan`` (the rebuilt seed: differential evolution over (τ, λ) on its A4/A6 stroke,
   approach "at most −45°");
2. ``tossopt.plan(target, −45°)`` cold (first call for the target; exact angle);
3. ``tossopt.plan(target, (−89°, −45°))`` cold (the DE's own request: at most −45°);
4. ``tossopt.plan(target, −45°, stroke="seed")`` cold (the DE's stroke, same limits);
5. a chain of neighbouring targets, each 1–5 cm from the previous one, planned with
   ``warm_start=`` the previous plan.

After all base targets, the cold exact −45° calls once more, one after the other with no DE run
between them (reported beside, not for the ratio: a DE run just before a call evicts our
compiled code from the processor's caches; the difference shows what that costs).

``get_planner`` is called before timing (its construction is reported separately), and one
throw-away plan on an unrelated target is made first. Reported: median / p90 wall time of each,
the optimizer-only time ``plan.solver.solve_time`` against the whole ``plan()`` (with the
trajectory and the checks), and the DE / ours ratio. Every call (the DE's too) is made in
``--repeat`` passes over the whole list of calls, 3 by default, and its fastest run is counted:
the same arguments and the same work each time (no plan is cached; a call that answered
differently would be counted and reported), timed as ``timeit`` does, because the shared
machine's speed drifts over seconds. The medians of the first pass alone are reported as well.

    python benchmarks/planner_speed.py --quick    # 4 targets, 5 warm steps each, < 60 s
    python benchmarks/planner_speed.py            # 40 targets, 10 warm steps each
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from planner_common import (  # noqa: E402
    Progress,
    environment,
    header,
    markdown_table,
    percentile,
    random_targets,
    write_results,
)

RATIO_REQUIRED = 20.0
WARM_REQUIRED = 2e-3  # s


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="4 targets, 5 warm steps (CI)")
    parser.add_argument("-n", type=int, default=None, help="base targets (default 40, quick 4)")
    parser.add_argument("--chain", type=int, default=None, help="warm steps per target (10, quick 5)")
    parser.add_argument("--seed", type=int, default=4)
    parser.add_argument("--no-seed-stroke", action="store_true", help="skip ours with stroke='seed'")
    parser.add_argument("--repeat", type=int, default=3,
                        help="passes over all calls, each call's fastest run counted (1: one pass)")
    args = parser.parse_args()
    n = args.n or (4 if args.quick else 40)
    chain = args.chain or (5 if args.quick else 10)
    env = environment()

    t0 = time.perf_counter()
    import tossopt
    from tossopt.baselines import seed_plan
    from tossopt.planner import get_planner
    from tossopt.robot import load_robot
    import_time = time.perf_counter() - t0
    t0 = time.perf_counter()
    robot = load_robot("iiwa7", "datasheet")
    load_time = time.perf_counter() - t0
    t0 = time.perf_counter()
    get_planner("iiwa7", "datasheet", "free")
    construct_free = time.perf_counter() - t0
    construct_seed = math.nan
    if not args.no_seed_stroke:
        t0 = time.perf_counter()
        get_planner("iiwa7", "datasheet", "seed")
        construct_seed = time.perf_counter() - t0
    t0 = time.perf_counter()
    tossopt.plan((1.5, -0.5, 0.1), math.radians(-40))
    first_plan = time.perf_counter() - t0
    # On a machine's first run the hot functions compile in the background while CasADi's virtual
    # machine serves: wait for them, so that the timings are of the compiled code that every
    # later process loads from the cache.
    t0 = time.perf_counter()
    for stroke in ("free",) if args.no_seed_stroke else ("free", "seed"):
        if not get_planner("iiwa7", "datasheet", stroke).wait_compiled(timeout=900):
            print(f"warning: the {stroke} planner runs without compiled code (no C compiler?)", flush=True)
    compiled_wait = time.perf_counter() - t0

    rng = np.random.default_rng(args.seed)
    targets = random_targets(rng, n, (1.0, 2.8), (-0.3, 0.3))
    exact, bound = math.radians(-45.0), (math.radians(-89.0), math.radians(-45.0))
    rec: dict[str, list] = {k: [] for k in ("de", "cold", "cold_bound", "cold_seed", "warm", "cold_in_a_row")}
    print(f"planner speed: {n} targets, {chain} warm steps each, one process", flush=True)
    progress = Progress(n, "speed", every=10.0)
    start = time.perf_counter()

    # Every call is a job: run once in the first pass (which builds the warm chains from its own
    # plans), then again, with the same arguments, in each later pass over the whole list; a
    # call's time is its fastest run. Passes, not back-to-back repeats: the machine's speed drifts
    # over seconds, and a pass takes tens of them.
    jobs: list[tuple[str, dict, Callable[[], tuple[Any, float, str]]]] = []

    def plan_call(*a, **kw) -> Callable[[], tuple[Any, float, str]]:
        def run() -> tuple[Any, float, str]:
            t = time.perf_counter()
            try:
                result, reason = tossopt.plan(*a, **kw), ""
            except tossopt.InfeasibleThrow as exc:
                result, reason = None, exc.reason
            return result, time.perf_counter() - t, reason
        return run

    def de_call(target: np.ndarray) -> Callable[[], tuple[Any, float, str]]:
        def run() -> tuple[Any, float, str]:
            result = seed_plan(target, robot=robot)
            return result, result.planning_time, ""
        return run

    def solver_fields(p: Any) -> dict:
        return {"solve_time": p.solver.solve_time if p else math.nan,
                "total_time": p.solver.total_time if p else math.nan,
                "starts": p.solver.starts_tried if p else 0, "iterations": p.solver.iterations if p else 0}

    def record(key: str, run: Callable[[], tuple[Any, float, str]], **fields: Any) -> Any:
        """Make a plan call for the first time, keep its row and its job; the plan (or None)."""
        p, wall, reason = run()
        row = {**fields, "time": wall, "first_time": wall, "found": p is not None, "reason": reason,
               **solver_fields(p)}
        rec[key].append(row)
        jobs.append((key, row, run))
        return p

    for i, target in enumerate(targets):
        run = de_call(target)
        s, wall, _ = run()
        row = {"index": i, "time": wall, "first_time": wall, "evaluations": s.evaluations,
               "reached": bool(s.reached_target), "within_limits": bool(s.within_limits),
               "max_speed_ratio": s.max_speed_ratio}
        rec["de"].append(row)
        jobs.append(("de", row, run))
        for key, angle, stroke in (("cold", exact, "free"), ("cold_bound", bound, "free"),
                                   ("cold_seed", exact, "seed")):
            if key == "cold_seed" and args.no_seed_stroke:
                continue
            p = record(key, plan_call(target, angle, stroke=stroke), index=i)
            if key == "cold":
                previous = p
        point = target.copy()
        for k in range(chain):
            direction = rng.normal(size=3)
            direction[2] *= 0.3
            point = point + direction / np.linalg.norm(direction) * rng.uniform(0.01, 0.05)
            warm = previous is not None
            run = plan_call(point.copy(), exact, warm_start=previous) if warm else plan_call(point.copy(), exact)
            p = record("warm", run, index=i, step=k, warm=warm)
            rec["warm"][-1]["used_warm_start"] = bool(p and p.solver.warm_started)
            if p is not None:
                previous = p
        progress.step()
    for i, target in enumerate(targets):  # the cold calls again, in a row
        record("cold_in_a_row", plan_call(target, exact), index=i)
    changed = 0
    for repeat in range(1, args.repeat):
        print(f"  [speed] pass {repeat + 1}/{args.repeat} over the {len(jobs)} calls", flush=True)
        for key, row, run in jobs:
            result, wall, _ = run()
            if key != "de" and (result is not None) != row["found"]:
                changed += 1  # the same call must give the same answer: counted, reported
            if wall < row["time"]:
                row["time"] = wall
                if key != "de":
                    row.update(solver_fields(result))
    wall_total = time.perf_counter() - start

    def stats(rows: list[dict], field: str = "time", only_found: bool = True) -> tuple[float, float]:
        vals = [r[field] for r in rows if (r.get("found", True) or not only_found)]
        return percentile(vals, 50), percentile(vals, 90)

    warm_rows = [r for r in rec["warm"] if r["warm"]]
    table_rows = []
    de_med, de_p90 = stats(rec["de"])
    table_rows.append(["seed DE baseline (`seed_plan`, at most −45°, seed stroke)",
                       f"{len(rec['de'])}/{len(rec['de'])} returned ({sum(r['reached'] for r in rec['de'])} "
                       f"reached cost < 1e-6, {sum(r['within_limits'] for r in rec['de'])} within speed limits)",
                       de_med * 1e3, de_p90 * 1e3, stats(rec["de"], "first_time")[0] * 1e3, "–", "–", "–", "–"])
    labels = {"cold": "ours cold, exact −45°, free stroke",
              "cold_bound": "ours cold, at most −45° (DE's request), free stroke",
              "cold_seed": "ours cold, exact −45°, seed stroke", "warm": "ours warm-started, exact −45°, "
              "free stroke, neighbour 1–5 cm away",
              "cold_in_a_row": "ours cold, exact −45°, free stroke, the calls in a row (no DE run between)"}
    for key in ("cold", "cold_bound", "cold_seed", "warm", "cold_in_a_row"):
        rows = warm_rows if key == "warm" else rec[key]
        if not rows:
            continue
        med, p90 = stats(rows)
        smed, sp90 = stats(rows, "solve_time")
        found = sum(r["found"] for r in rows)
        inf_med = percentile([r["time"] for r in rows if not r["found"]], 50)
        rest = percentile([r["time"] - r["solve_time"] for r in rows if r["found"]], 50)
        table_rows.append([labels[key], f"{found}/{len(rows)} found", med * 1e3, p90 * 1e3,
                           stats(rows, "first_time")[0] * 1e3, smed * 1e3, sp90 * 1e3, rest * 1e3,
                           "–" if math.isnan(inf_med) else f"{inf_med * 1e3:.0f}"])
    best = f"fastest of {args.repeat} passes" if args.repeat > 1 else "one pass"
    table = markdown_table(["planner", "result", f"median [ms] ({best})", f"p90 [ms] ({best})",
                            "median, first pass [ms]", "optimizer only median [ms]",
                            "optimizer only p90 [ms]", "rest of plan() (trajectory, checks) median [ms]",
                            "median time to InfeasibleThrow [ms]"], table_rows)
    cold_med = stats(rec["cold"])[0]
    bound_med = stats(rec["cold_bound"])[0]
    warm_med = stats(warm_rows)[0]
    in_a_row_med = stats(rec["cold_in_a_row"])[0]
    per_target = [d["time"] / c["time"] for d, c in zip(rec["de"], rec["cold"]) if c["found"]]
    ratio = de_med / cold_med
    first_ratio = stats(rec["de"], "first_time")[0] / stats(rec["cold"], "first_time")[0]
    first_warm = stats(warm_rows, "first_time")[0]
    ratio_rows = [
        ["median DE / median ours cold (exact −45°)", ratio, f"≥ {RATIO_REQUIRED:g}×",
         "met" if ratio >= RATIO_REQUIRED else "NOT met"],
        ["median DE / median ours cold (at most −45°)", de_med / bound_med, f"≥ {RATIO_REQUIRED:g}×",
         "met" if de_med / bound_med >= RATIO_REQUIRED else "NOT met"],
        ["median over targets of DE time / ours cold time", percentile(per_target, 50), "", ""],
        ["median DE / median ours cold, the calls in a row (no DE run between; not the issue's measure)",
         de_med / in_a_row_med, "", ""],
        ["ours warm-started median [ms]", warm_med * 1e3, f"≤ {WARM_REQUIRED * 1e3:g} ms",
         "met" if warm_med <= WARM_REQUIRED else "NOT met"],
        ["the same two from the first pass alone: DE / ours cold (exact −45°); ours warm [ms]",
         f"{first_ratio:.3g}×; {first_warm * 1e3:.3g} ms", "", ""],
        ["warm plans that actually used the warm start (first attempt succeeded)",
         f"{sum(r['used_warm_start'] and r['starts'] == 1 for r in warm_rows)}/{len(warm_rows)}", "", ""],
        ["median DE evaluations", percentile([r["evaluations"] for r in rec["de"]], 50), "", ""],
    ]
    ratio_table = markdown_table(["quantity", "value", "issue 2 target", ""], ratio_rows)
    setup_rows = [["`import tossopt` + planner, baselines modules", import_time * 1e3],
                  ["`load_robot('iiwa7', 'datasheet')`", load_time * 1e3],
                  ["`get_planner('iiwa7', 'datasheet', 'free')` construction", construct_free * 1e3],
                  ["`get_planner('iiwa7', 'datasheet', 'seed')` construction", construct_seed * 1e3],
                  ["first `plan()` in the process (not in the statistics)", first_plan * 1e3],
                  ["waiting for the compiled code (compiles once per machine, then cached: about 0 on later runs)",
                   compiled_wait * 1e3]]
    setup_table = markdown_table(["one-off cost", "time [ms]"], setup_rows)
    command = "python benchmarks/planner_speed.py" + (" --quick" if args.quick else "")
    md = header("Planner speed next to the seed's DE baseline (issue 2)", command, env)
    md += (f"\n{n} random base targets (seed {args.seed}): 1.0–2.8 m from the base axis, any heading, "
           f"height −0.3..0.3 m; {chain} warm-started neighbours each (1–5 cm steps). iiwa 7, datasheet "
           f"limits for every planner (the DE ignores them; it only reports its speed ratio). One "
           f"process; times are wall clock of the call, each call made in {args.repeat} passes over the "
           f"whole list of calls (both planners; nothing is cached between the runs, so each does the "
           f"same work; calls that answered differently in a later pass: {changed}) and its fastest run "
           f"counted, since this machine's speed drifts by up to 2× over seconds; the medians of the "
           f"first pass alone are shown beside. Optimizer only = "
           f"`plan.solver.solve_time` (all "
           f"IPOPT solves of the call); the rest of `plan()` is the trajectory and the checks. The "
           f"machine is shared (see the load average): absolute times are noisy, the side-by-side "
           f"ratios less so. Total {wall_total:.0f} s.\n\n")
    md += table + "\n\n" + ratio_table + "\n\n" + setup_table + "\n"
    print()
    print(md)
    data = {"benchmark": "planner_speed", "quick": args.quick, "seed": args.seed, "n": n, "chain": chain,
            "environment": env, "wall_time": wall_total,
            "setup": {"import": import_time, "load_robot": load_time, "construct_free": construct_free,
                      "construct_seed": construct_seed, "first_plan": first_plan},
            "summary": {"de_median": de_med, "de_p90": de_p90, "cold_median": cold_med,
                        "cold_bound_median": bound_med, "warm_median": warm_med, "ratio": ratio,
                        "cold_in_a_row_median": in_a_row_med,
                        "ratio_met": ratio >= RATIO_REQUIRED, "warm_met": warm_med <= WARM_REQUIRED,
                        "repeat": args.repeat, "changed_answers": changed, "first_call_ratio": first_ratio,
                        "first_call_warm_median": first_warm},
            "targets": targets, "records": rec}
    paths = write_results("planner_speed", args.quick, data, md)
    print("wrote", *paths)


if __name__ == "__main__":
    main()
