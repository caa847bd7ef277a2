"""Plans robust to the release instant beside plain plans: landing under gripper delays, reach, plan time.

    python benchmarks/robust_plans.py --quick    # the reach grid's 6-target subset and the reach at 0°
    python benchmarks/robust_plans.py            # the reach grid (168 targets) and the reach at 0° and 90°

Every target of the reach grid (iiwa 7, datasheet limits, approach −45°) is planned twice:
plainly (``tossopt.plan``) and robust to ``--jitter`` seconds of release error
(``release_jitter=``; default 20 ms). Each plan is thrown in MuJoCo (the compensated release,
open loop) with the gripper's opening delay off by −20, −10, 0, +10 and +20 ms, and under one
random perturbation per target (the robustness benchmark's: delay ±20 ms, mass ×0.5–×2, a 1 cm
grasp offset, friction 0.3–1.0, sensor noise), open loop and corrected once (closed loop). The
XY errors are summarised over the targets both kinds planned (paired) and over all each
planned. The reach is the farthest distance ``plan()`` plans at z = 0, −45° (the reach
benchmark's verified figure, ``benchmarks/planner_reach.py``), plain and robust; the plan times
are the two calls' wall times on the targets both planned, in one process, interleaved.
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
from planner_common import Progress, environment, header, markdown_table, percentile, run_jobs, write_results  # noqa: E402
from planner_reach import measure  # noqa: E402

from tossopt.eval.grids import REACH_APPROACH, reach_grid  # noqa: E402

DELAYS = (-0.02, -0.01, 0.0, 0.01, 0.02)
"""Extra gripper opening delays [s] each plan is thrown with, one at a time."""
WANTED = {-0.02: 3.0, 0.02: 3.0, -0.01: 1.0, 0.01: 1.0, "random": 5.0, "closed loop": 2.0}
"""The RMS XY errors [cm] wanted of robust plans, open loop (closed loop: corrected once)."""
REACH_SHARE = 0.8
"""The share of the plain plans' reach (z = 0, −45°) robust plans should keep."""


def throw_target(job: tuple[int, tuple[float, float, float], float, float, int]) -> dict[str, Any]:
    """Plan one target plainly and robustly; throw each plan under every delay and one random
    perturbation, open loop and corrected once."""
    from tossopt.errors import TossoptError
    from tossopt.eval.correction import correct_once
    from tossopt.planning.planner import get_planner
    from tossopt.sim import simulate
    from tossopt.sim.perturb import Perturbation

    index, target_t, approach, jitter, seed = job
    target = np.array(target_t)
    out: dict[str, Any] = {"index": index, "target": list(target_t), "distance": math.hypot(*target_t[:2])}
    random = Perturbation.random(np.random.default_rng([seed, index]))
    for kind, window in (("plain", 0.0), ("robust", jitter)):
        planner = get_planner(robust=window > 0)
        row: dict[str, Any] = {}
        t0 = time.perf_counter()
        try:
            plan = planner.plan(target, approach, release_jitter=window)
        except TossoptError as exc:
            row.update(planned=False, plan_time=time.perf_counter() - t0, refusal=str(exc).split("\n")[0])
            out[kind] = row
            continue
        row.update(planned=True, plan_time=time.perf_counter() - t0, sensitivity=plan.checks.release_sensitivity,
                   jitter_shift=plan.checks.jitter_shift, release_speed=plan.release.speed)
        for delay in DELAYS:
            result = simulate(plan, perturbation=Perturbation(opening_delay=delay))
            row[f"delay {delay * 1e3:+.0f} ms"] = float(result.xy_error) if result.landed else math.nan
        result = simulate(plan, perturbation=random)
        row["random"] = float(result.xy_error) if result.landed else math.nan
        corrected = correct_once(plan, random, planner=planner)
        row["closed loop"] = float(corrected.xy_error) if corrected.second is not None else math.nan
        out[kind] = row
    return out


def rms_cm(values: list[float]) -> float:
    values = [v for v in values if math.isfinite(v)]
    return 100 * math.sqrt(sum(v * v for v in values) / len(values)) if values else math.nan


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="the reach grid's 6-target subset, one reach heading")
    parser.add_argument("--jitter", type=float, default=0.02, help="the robust plans' release jitter [s]")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random perturbations")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    env = environment()
    targets = reach_grid(small=args.quick)
    jobs = [(i, tuple(map(float, t)), REACH_APPROACH, args.jitter, args.seed) for i, t in enumerate(targets)]
    headings = (0.0,) if args.quick else (0.0, 90.0)
    reach_jobs = [("iiwa7", "datasheet", "free", 0.0, -45.0, h, robust) for robust in (False, True) for h in headings]
    print(f"robust plans: {len(jobs)} targets, {len(reach_jobs)} reach rows, {args.workers} process(es)", flush=True)
    started = time.perf_counter()
    rows = sorted(run_jobs(throw_target, jobs, args.workers, Progress(len(jobs), "targets")), key=lambda r: r["index"])
    reach = run_jobs(measure, reach_jobs, args.workers, Progress(len(reach_jobs), "reach"))
    wall = time.perf_counter() - started

    both = [r for r in rows if r["plain"]["planned"] and r["robust"]["planned"]]
    columns = [f"delay {d * 1e3:+.0f} ms" for d in DELAYS] + ["random", "closed loop"]
    table = []
    summary: dict[str, Any] = {}
    for kind in ("plain", "robust"):
        planned = [r[kind] for r in rows if r[kind]["planned"]]
        paired = [r[kind] for r in both]
        summary[kind] = {"planned": len(planned),
                         "paired_rms_cm": {c: rms_cm([p[c] for p in paired]) for c in columns},
                         "all_rms_cm": {c: rms_cm([p[c] for p in planned]) for c in columns},
                         "sensitivity_median": percentile([p["sensitivity"] for p in planned], 50) if planned
                         else math.nan}
        table.append([f"{kind}, the {len(both)} both planned"] + [f"{summary[kind]['paired_rms_cm'][c]:.2f}"
                                                                   for c in columns])
        table.append([f"{kind}, all {len(planned)} it planned"] + [f"{summary[kind]['all_rms_cm'][c]:.2f}"
                                                                  for c in columns])
    robust_paired = summary["robust"]["paired_rms_cm"]
    checks = {c: robust_paired.get(f"delay {c * 1e3:+.0f} ms", robust_paired.get(c)) if not isinstance(c, str)
              else robust_paired[c] for c in WANTED}
    met = {str(c): bool(checks[c] <= WANTED[c]) for c in WANTED}
    reach_of = {(bool(r["robust"]), r["heading"]): r["cold"] for r in reach}
    plain_reach = min(reach_of[(False, h)] for h in headings)
    robust_reach = min(reach_of[(True, h)] for h in headings)
    share = robust_reach / plain_reach if plain_reach > 0 else math.nan
    times = {kind: percentile([r[kind]["plan_time"] for r in both], 50) if both else math.nan
             for kind in ("plain", "robust")}
    time_ratio = times["robust"] / times["plain"]

    command = "python benchmarks/robust_plans.py" + (" --quick" if args.quick else "") + (
        f" --jitter {args.jitter:g}" if args.jitter != 0.02 else "")
    md = header("Plans robust to the release instant beside plain plans", command, env)
    md += (f"\nReach grid{' (small)' if args.quick else ''}: {len(targets)} targets (iiwa 7, datasheet limits, "
           f"approach −45°); plain plans {summary['plain']['planned']}, robust plans "
           f"(release_jitter = {args.jitter * 1e3:g} ms) {summary['robust']['planned']}, both {len(both)}. "
           f"Wall time {wall:.0f} s on {args.workers} process(es).\n\n"
           "RMS XY error [cm] in MuJoCo, the compensated release open loop with the gripper's opening delay off "
           "by the given amount; 'random': one random perturbation per target (the robustness benchmark's "
           "ranges), open loop; 'closed loop': the same, corrected once:\n\n"
           + markdown_table(["plans"] + columns, table) + "\n\n"
           f"Landing sensitivity to the release instant (median, mm per ms): plain "
           f"{summary['plain']['sensitivity_median']:.2f}, robust {summary['robust']['sensitivity_median']:.3f}.\n\n"
           f"**Robust plans, the targets both planned: ±20 ms {checks[-0.02]:.2f} / {checks[0.02]:.2f} cm (wanted "
           f"≤ 3: {'met' if met['-0.02'] and met['0.02'] else 'NOT met'}), ±10 ms {checks[-0.01]:.2f} / "
           f"{checks[0.01]:.2f} cm (≤ 1: {'met' if met['-0.01'] and met['0.01'] else 'NOT met'}), random "
           f"{checks['random']:.2f} cm (≤ 5: {'met' if met['random'] else 'NOT met'}), closed loop "
           f"{checks['closed loop']:.2f} cm (≤ 2: {'met' if met['closed loop'] else 'NOT met'}).**\n\n"
           f"**Reach at z = 0, −45° (verified with plan(), the lesser over headings "
           f"{', '.join(f'{h:g}°' for h in headings)}): plain {plain_reach:.2f} m, robust {robust_reach:.2f} m, "
           f"{share:.0%} (wanted ≥ {REACH_SHARE:.0%}: {'met' if share >= REACH_SHARE else 'NOT met'}).**\n\n"
           f"**Plan time, median over the targets both planned: plain {times['plain'] * 1e3:.0f} ms, robust "
           f"{times['robust'] * 1e3:.0f} ms, {time_ratio:.2f}× (wanted ≤ 2×: "
           f"{'met' if time_ratio <= 2 else 'NOT met'}).**\n")
    refused = [(r["index"], r["distance"], r["robust"]["refusal"]) for r in rows
               if r["plain"]["planned"] and not r["robust"]["planned"]]
    if refused:
        md += (f"\nTargets planned plainly but refused robust: {len(refused)}, at "
               f"{min(d for _, d, _ in refused):.2f}–{max(d for _, d, _ in refused):.2f} m.\n")
    print(md)
    data = {"benchmark": "robust_plans", "quick": args.quick, "jitter": args.jitter, "seed": args.seed,
            "workers": args.workers, "wall_time": wall, "environment": env, "command": command,
            "summary": {**summary, "wanted_cm": {str(k): v for k, v in WANTED.items()}, "met": met,
                        "reach": {"plain": plain_reach, "robust": robust_reach, "share": share,
                                  "met": share >= REACH_SHARE},
                        "plan_time_median": times, "plan_time_ratio": time_ratio},
            "targets": rows, "reach_rows": reach}
    paths = write_results("robust_plans", args.quick, data, md)
    print("wrote", *(p.name for p in paths))


if __name__ == "__main__":
    main()
