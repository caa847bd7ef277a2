"""Robustness: landing error under perturbations, open loop and with a one-shot correction.

    python benchmarks/robustness.py            # the reach grid, 168 targets (about 10 minutes on 2 cores)
    python benchmarks/robustness.py --quick    # its 6-target CI subset, written as robustness_quick.*
    python benchmarks/robustness.py --executor ray [--ray-address ADDR]   # the same jobs on Ray

Every target of the reach grid (datasheet limits, approach −45°) is planned once and thrown in
simulation under each scenario of :data:`tossopt.eval.robustness.SCENARIOS`: ``none``; ``random``, one
random perturbation per target within these ranges (gripper opening delay ±20 ms, ball
mass ×0.5–×2 log-uniform, the ball grasped 1 cm off the expected point in a random direction of
the pads' plane, friction 0.3–1.0, joint sensor noise 0.1 mrad and 0.01 rad/s), seeded; and each
kind alone at an end of its range. Controllers: tossopt's compensated release and the seed's
launch-angle release (0°, 20 Hz gripper) open loop, and the closed loop (compensated, re-planned
once for the target minus the first throw's miss, thrown again in the same cell). Writes
``benchmarks/results/robustness[_quick].md``, ``.json`` and ``.png``.
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))
from planner_common import RESULTS, environment, header, write_results  # noqa: E402

from tossopt.eval.executors import run_pool  # noqa: E402
from tossopt.eval.grids import REACH_APPROACH, reach_grid  # noqa: E402
from tossopt.eval.robustness import (  # noqa: E402
    CONTROLLERS,
    SCENARIOS,
    evaluate_robustness,
    robustness_table,
    summarize_robustness,
)
from tossopt.sim.perturb import POSITION_NOISE, VELOCITY_NOISE  # noqa: E402

TARGET_CM = 5.0
"""The bound wanted on the closed loop's RMS XY error under random perturbations [cm]."""


def robustness_jobs(targets: Any, controllers: tuple[str, ...], seed: int) -> list[tuple[Any, ...]]:
    """The jobs of :func:`tossopt.eval.robustness.evaluate_robustness`: every target under every scenario."""
    return [(i, tuple(map(float, t)), REACH_APPROACH, "iiwa7", "datasheet", SCENARIOS, controllers, seed)
            for i, t in enumerate(targets)]


def run(jobs: list[tuple[Any, ...]], workers: int, executor: str = "local", address: str | None = None) -> list[Any]:
    """The jobs' records, by target and scenario, on ``workers`` workers of ``executor`` (tossopt's own executors)."""
    records = run_pool(evaluate_robustness, jobs, workers=workers, label="robustness", executor=executor,
                       address=address)
    return sorted(records, key=lambda r: (r.index, SCENARIOS.index(r.scenario)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="the 6-target small reach grid (CI)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random perturbations")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--executor", default="local", choices=("local", "ray"),
                        help="local processes (default) or Ray tasks (a local cluster of --workers CPUs)")
    parser.add_argument("--ray-address", default=None, help="with --executor ray: an existing cluster's address")
    parser.add_argument("--timing-fit", action="store_true",
                        help="also the closed loop that corrects a fitted release-time error first (slower)")
    args = parser.parse_args()
    controllers = CONTROLLERS if args.timing_fit else CONTROLLERS[:3]
    env = environment()
    targets = reach_grid(small=args.quick)
    jobs = robustness_jobs(targets, controllers, args.seed)
    where = f"{args.workers} {'process(es)' if args.executor == 'local' else 'Ray worker(s)'}"
    print(f"robustness: {len(jobs)} targets × {len(SCENARIOS)} scenarios, {where}", flush=True)
    started = time.perf_counter()
    records = run(jobs, args.workers, args.executor, args.ray_address)
    wall = time.perf_counter() - started
    rows = summarize_robustness(records)
    by = {(r.scenario, r.controller): r for r in rows}
    closed = by[("random", "closed loop")]
    planned = by[("none", "compensated")].planned
    command = "python benchmarks/robustness.py" + (" --quick" if args.quick else "") + (
        f" --seed {args.seed}" if args.seed else "") + (" --timing-fit" if args.timing_fit else "") + (
        f" --executor {args.executor}" if args.executor != "local" else "")
    md = header("Robustness in simulation", command, env)
    timing = ("; \"closed loop, timing fit\": the same, but the part of the miss a release-time error "
              "explains is put down to timing and the controller opens that much earlier") if args.timing_fit else ""
    md += (
        f"\nReach grid{' (small)' if args.quick else ''}: {len(targets)} targets, {planned} planned "
        f"(datasheet limits, approach −45°). Each planned target thrown under every scenario: "
        f"\"random\" draws one perturbation per target (seed {args.seed}) within these ranges — "
        f"extra gripper opening delay uniform ±20 ms (the compensated controller keeps its measured "
        f"belief), ball mass ×0.5–×2 log-uniform (the planner and arm controller keep 28 g), the ball "
        f"grasped 1 cm off the expected point in a random direction of the pads' plane, ball–pad "
        f"friction uniform 0.3–1.0, joint sensor noise σ = {POSITION_NOISE * 1e3:g} mrad and "
        f"{VELOCITY_NOISE:g} rad/s on what the arm and release controllers read; the other rows put one "
        f"kind alone at an end of its range. \"compensated\": tossopt's release; \"seed\": the seed's "
        f"launch-angle release (threshold 0°, 20 Hz gripper) on the same plans; \"closed loop\": "
        f"compensated, re-planned once for the target minus the first throw's horizontal miss and thrown "
        f"again in the same cell (fresh sensor noise){timing}. XY error to the original target over the landed "
        f"throws. Wall time {wall:.0f} s on {where}.\n\n"
        f"**Random perturbations: RMS XY {closed.rms_xy_cm:.2f} cm closed loop (wanted: ≤ {TARGET_CM:g} cm, "
        f"{'met' if closed.rms_xy_cm <= TARGET_CM else 'NOT met'}); open loop "
        f"{by[('random', 'compensated')].rms_xy_cm:.2f} cm compensated, "
        f"{by[('random', 'seed')].rms_xy_cm:.2f} cm with the seed's release.**\n\n"
        + robustness_table(rows) + "\n"
    )
    refused = sorted({r.index for r in records if r.controller == "closed loop" and r.refusal})
    errors = [r for r in records if r.error]
    if refused:
        md += f"\nShifted targets the planner refused (closed loop counted as not landed): {len(refused)} targets.\n"
    if errors:
        md += f"\nThrows that raised: {len(errors)} (first: {errors[0].error}).\n"
    png = RESULTS / f"robustness{'_quick' if args.quick else ''}.png"
    from tossopt.viz.figures import robustness_bars

    robustness_bars(rows, path=png, title=f"Reach grid{' (small)' if args.quick else ''}: RMS XY error under "
                    "perturbations")
    md += f"\n![RMS XY error per perturbation]({png.name})\n"
    print()
    print(md)
    data = {"benchmark": "robustness", "quick": args.quick, "seed": args.seed, "workers": args.workers,
            "executor": args.executor,
            "wall_time": wall, "environment": env, "command": command, "scenarios": list(SCENARIOS),
            "summary": {"random_closed_loop_rms_xy_cm": closed.rms_xy_cm,
                        "random_compensated_rms_xy_cm": by[("random", "compensated")].rms_xy_cm,
                        "random_seed_rms_xy_cm": by[("random", "seed")].rms_xy_cm,
                        "target_cm": TARGET_CM, "met": closed.rms_xy_cm <= TARGET_CM},
            "rows": [asdict(r) for r in rows], "throws": [asdict(r) for r in records]}
    paths = write_results("robustness", args.quick, data, md)
    print("wrote", *(p.name for p in (*paths, png)))


if __name__ == "__main__":
    main()
