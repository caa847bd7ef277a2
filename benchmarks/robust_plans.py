"""Plans robust to the release instant beside plain plans: landing under gripper delays, reach, plan time.

    python benchmarks/robust_plans.py --quick    # the reach grid's 6-target subset and the reach at 0°
    python benchmarks/robust_plans.py            # the reach grid (168 targets) and the reach at 0° and 90°

Every target of the reach grid (iiwa 7, datasheet limits, approach −45°) is planned twice:
plainly and robust to ``--jitter`` seconds of release error (``release_jitter=``; default 20 ms).
The throws are the robustness benchmark's (:func:`tossopt.eval.robustness.evaluate_robustness`,
the same code ``benchmarks/robustness.py`` runs, where they sit beside every other perturbation):
each plan thrown in MuJoCo (the compensated release, open loop) with the gripper's opening delay
off by −20, −10, 0, +10 and +20 ms, and under the robustness benchmark's random perturbation of
the target (delay ±20 ms, mass ×0.5–×2, a 1 cm grasp offset, friction 0.3–1.0, sensor noise),
open loop and corrected once (closed loop). The XY errors are summarised over the targets both
kinds planned (paired) and over all each planned. What only this benchmark measures: the reach,
the farthest distance ``plan()`` plans at z = 0, −45° (the reach benchmark's verified figure,
``benchmarks/planner_reach.py``), plain and robust; and the plan times, the two plans' wall times
on the targets both planned, one after the other in the same process (both planners prepared
first: their reach maps and atlases complete, so that no background preparation shares the
timed calls' CPU and IPOPT).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))
from planner_common import Progress, environment, header, markdown_table, percentile, run_jobs, write_results  # noqa: E402
from planner_reach import measure  # noqa: E402

from tossopt.eval.executors import run_pool  # noqa: E402
from tossopt.eval.grids import REACH_APPROACH, reach_grid  # noqa: E402
from tossopt.eval.robustness import evaluate_robustness, planned_by_all, summarize_robustness  # noqa: E402

DELAYS = {"delay -20 ms": "delay -20 ms", "delay -10 ms": "delay -10 ms", "delay +0 ms": "none",
          "delay +10 ms": "delay +10 ms", "delay +20 ms": "delay +20 ms"}
"""The table's columns of extra gripper opening delay, each the robustness scenario it is."""
COLUMNS = {**{column: (scenario, "compensated") for column, scenario in DELAYS.items()},
           "random": ("random", "compensated"), "closed loop": ("random", "closed loop")}
"""The table's columns: the (scenario, controller) of the robustness benchmark each shows."""
WANTED = {-0.02: 3.0, 0.02: 3.0, -0.01: 1.0, 0.01: 1.0, "random": 5.0, "closed loop": 2.0}
"""The RMS XY errors [cm] wanted of robust plans, open loop (closed loop: corrected once)."""
REACH_SHARE = 0.8
"""The share of the plain plans' reach (z = 0, −45°) robust plans should keep."""


GROUPS = ((tuple(DELAYS.values()), ("compensated",)), (("random",), ("compensated", "closed loop")))
"""The robustness runs: the delays open loop; the random perturbation open loop and closed loop (a
run of its own, so the delays are not corrected too)."""


def throw_jobs(targets: Any, scenarios: tuple[str, ...], controllers: tuple[str, ...], jitter: float,
               seed: int) -> list[tuple[Any, ...]]:
    """The robustness jobs of every target, planned plainly and robust to ``jitter`` [s]."""
    return [(i, tuple(map(float, t)), REACH_APPROACH, "iiwa7", "datasheet", scenarios, controllers, seed,
             (0.0, jitter)) for i, t in enumerate(targets)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="the reach grid's 6-target subset, one reach heading")
    parser.add_argument("--jitter", type=float, default=0.02, help="the robust plans' release jitter [s]")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random perturbations")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    env = environment()
    targets = reach_grid(small=args.quick)
    headings = (0.0,) if args.quick else (0.0, 90.0)
    reach_jobs = [("iiwa7", "datasheet", "free", 0.0, -45.0, h, robust) for robust in (False, True) for h in headings]
    print(f"robust plans: {len(targets)} targets, {len(reach_jobs)} reach rows, {args.workers} process(es)", flush=True)
    from tossopt.planning.planner import get_planner

    for robust in (False, True):  # the reach maps and atlases complete before anything is timed (kept in the
        get_planner("iiwa7", "datasheet", robust=robust).prepare()  # cache, where the workers load them)
    started = time.perf_counter()
    records = [record for scenarios, controllers in GROUPS
               for record in run_pool(evaluate_robustness, throw_jobs(targets, scenarios, controllers, args.jitter,
                                                                      args.seed), workers=args.workers,
                                      label=", ".join(scenarios))]
    reach = run_jobs(measure, reach_jobs, args.workers, Progress(len(reach_jobs), "reach"))
    wall = time.perf_counter() - started

    kinds = {"plain": 0.0, "robust": args.jitter}
    both = planned_by_all(records)
    rms = {"paired": summarize_robustness(records, targets=both), "all": summarize_robustness(records)}
    table = []
    summary: dict[str, Any] = {}
    for kind, jitter in kinds.items():
        # Every record of a plan carries the plan's sensitivity.
        sensitivity = {r.index: r.release_sensitivity for r in records if r.release_jitter == jitter and r.planned}
        of = {which: {(r.scenario, r.controller): r.rms_xy_cm for r in rows if r.release_jitter == jitter}
              for which, rows in rms.items()}
        summary[kind] = {"planned": len(sensitivity),
                         "paired_rms_cm": {c: of["paired"].get(key, math.nan) for c, key in COLUMNS.items()},
                         "all_rms_cm": {c: of["all"].get(key, math.nan) for c, key in COLUMNS.items()},
                         "sensitivity_median": percentile(list(sensitivity.values()), 50) if sensitivity
                         else math.nan}
        table.append([f"{kind}, the {len(both)} both planned"] + [f"{summary[kind]['paired_rms_cm'][c]:.2f}"
                                                                   for c in COLUMNS])
        table.append([f"{kind}, all {len(sensitivity)} it planned"] + [f"{summary[kind]['all_rms_cm'][c]:.2f}"
                                                                for c in COLUMNS])
    robust_paired = summary["robust"]["paired_rms_cm"]
    checks = {c: robust_paired[c if isinstance(c, str) else f"delay {c * 1e3:+.0f} ms"] for c in WANTED}
    met = {str(c): bool(checks[c] <= WANTED[c]) for c in WANTED}
    reach_of = {(bool(r["robust"]), r["heading"]): r["cold"] for r in reach}
    plain_reach = min(reach_of[(False, h)] for h in headings)
    robust_reach = min(reach_of[(True, h)] for h in headings)
    share = robust_reach / plain_reach if plain_reach > 0 else math.nan
    # The first job list's plans: each target planned plainly, then robust, in one process.
    plan_time = {(r.index, r.release_jitter): r.plan_time for r in records if r.scenario == "none"}
    times = {kind: percentile([plan_time[(i, jitter)] for i in both], 50) if both else math.nan
             for kind, jitter in kinds.items()}
    time_ratio = times["robust"] / times["plain"]

    command = "python benchmarks/robust_plans.py" + (" --quick" if args.quick else "") + (
        f" --jitter {args.jitter:g}" if args.jitter != 0.02 else "")
    md = header("Plans robust to the release instant beside plain plans", command, env)
    md += (f"\nReach grid{' (small)' if args.quick else ''}: {len(targets)} targets (iiwa 7, datasheet limits, "
           f"approach −45°); plain plans {summary['plain']['planned']}, robust plans "
           f"(release_jitter = {args.jitter * 1e3:g} ms) {summary['robust']['planned']}, both {len(both)}. "
           f"Wall time {wall:.0f} s on {args.workers} process(es).\n\n"
           "RMS XY error [cm] in MuJoCo, the compensated release open loop with the gripper's opening delay off "
           "by the given amount; 'random': the robustness benchmark's random perturbation of each target, open "
           "loop; 'closed loop': the same, corrected once (the robustness benchmark's rows of these scenarios, "
           "`benchmarks/robustness.py`):\n\n"
           + markdown_table(["plans", *COLUMNS], table) + "\n\n"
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
    plainly = {r.index for r in records if r.release_jitter == 0 and r.planned}
    refused = sorted({(r.index, r.distance) for r in records if r.release_jitter > 0 and not r.planned
                      and r.index in plainly})
    if refused:
        md += (f"\nTargets planned plainly but refused robust: {len(refused)}, at "
               f"{min(d for _, d in refused):.2f}–{max(d for _, d in refused):.2f} m.\n")
    print(md)
    data = {"benchmark": "robust_plans", "quick": args.quick, "jitter": args.jitter, "seed": args.seed,
            "workers": args.workers, "wall_time": wall, "environment": env, "command": command,
            "summary": {**summary, "wanted_cm": {str(k): v for k, v in WANTED.items()}, "met": met,
                        "reach": {"plain": plain_reach, "robust": robust_reach, "share": share,
                                  "met": share >= REACH_SHARE},
                        "plan_time_median": times, "plan_time_ratio": time_ratio},
            "throws": [asdict(r) for r in records], "reach_rows": reach}
    paths = write_results("robust_plans", args.quick, data, md)
    print("wrote", *(p.name for p in paths))


if __name__ == "__main__":
    main()
