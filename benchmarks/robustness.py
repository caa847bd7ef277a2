"""Robustness: landing error under perturbations, open loop and with a one-shot correction, plain and robust plans.

    python benchmarks/robustness.py            # the reach grid, 168 targets, in MuJoCo
    python benchmarks/robustness.py --quick    # its 6-target CI subset, written as robustness_quick.*
    python benchmarks/robustness.py --quick --engine both    # MuJoCo and Drake: robustness_engines_quick.*
    python benchmarks/robustness.py --executor ray [--ray-address ADDR]   # the same jobs on Ray

Every target of the reach grid (datasheet limits, approach −45°) is planned twice, plainly and
robust to ``--jitter`` of release error (``release_jitter=``; 20 ms; ``--jitter 0``: plain plans
only), and each plan is thrown in simulation under each scenario of
:data:`tossopt.eval.robustness.SCENARIOS`: ``none``; ``random``, one random perturbation per target
within these ranges (gripper opening delay ±20 ms, ball mass ×0.5–×2 log-uniform, the ball grasped
1 cm off the expected point in a random direction of the pads' plane, friction 0.3–1.0, joint
sensor noise 0.1 mrad and 0.01 rad/s), seeded; each kind alone at an end of its range; and the
gripper 10 ms early or late. Both kinds of plan meet the same perturbations. Controllers: tossopt's
compensated release and the seed's launch-angle release (0°, 20 Hz gripper) open loop, and the
closed loop (compensated, re-planned once for the target minus the first throw's miss on the first
throw's arm motion, thrown again in the same cell; :func:`tossopt.eval.correction.replan_on_motion`).
``--engine drake`` or ``both`` throws the same plans in Drake too, under the scenarios its cell
models (:data:`tossopt.eval.robustness.DRAKE_SCENARIOS`). Writes
``benchmarks/results/robustness[_drake|_engines][_quick].md``, ``.json`` and ``.png``.
"""

from __future__ import annotations

import argparse
import dataclasses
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
    ENGINE_NAMES,
    SCENARIOS,
    engine_scenarios,
    evaluate_robustness,
    planned_by_all,
    plans_label,
    robustness_table,
    summarize_robustness,
)
from tossopt.eval.run import ENGINES  # noqa: E402
from tossopt.sim.perturb import POSITION_NOISE, VELOCITY_NOISE  # noqa: E402

TARGET_CM = 5.0
"""The bound wanted on the closed loop's RMS XY error under random perturbations [cm]."""
STEMS = {"mujoco": "robustness", "drake": "robustness_drake", "both": "robustness_engines"}
"""The results file of each ``--engine``."""


def robustness_jobs(targets: Any, controllers: tuple[str, ...], seed: int, *, jitters: tuple[float, ...] = (0.0,),
                    engines: tuple[str, ...] = ("mujoco",)) -> list[tuple[Any, ...]]:
    """The jobs of :func:`tossopt.eval.robustness.evaluate_robustness`: every target under every scenario,
    planned for each of ``jitters`` [s] and thrown in each of ``engines``."""
    return [(i, tuple(map(float, t)), REACH_APPROACH, "iiwa7", "datasheet", SCENARIOS, controllers, seed, jitters,
             engines) for i, t in enumerate(targets)]


def run(jobs: list[tuple[Any, ...]], workers: int, executor: str = "local", address: str | None = None) -> list[Any]:
    """The jobs' records, by target and scenario, on ``workers`` workers of ``executor`` (tossopt's own executors)."""
    records = run_pool(evaluate_robustness, jobs, workers=workers, label="robustness", executor=executor,
                       address=address)
    return sorted(records, key=lambda r: (r.index, SCENARIOS.index(r.scenario)))


def headline(records: list[Any], engines: tuple[str, ...], jitter: float) -> tuple[str, dict[str, Any]]:
    """The bold lines of the results and their figures: per engine, the closed loop under random
    perturbations (where the engine models them) and robust plans beside plain plans of the same targets."""
    rows = {(r.engine, r.release_jitter, r.scenario, r.controller): r for r in summarize_robustness(records)}
    both = planned_by_all(records)
    paired = {(r.engine, r.release_jitter, r.scenario, r.controller): r
              for r in summarize_robustness(records, targets=both)}
    text, summary = "", {}
    for engine in engines:
        name, mine = ENGINE_NAMES[engine], {}
        if "random" in engine_scenarios(engine, SCENARIOS):
            closed = rows[(engine, 0.0, "random", "closed loop")].rms_xy_cm
            mine.update(random_closed_loop_rms_xy_cm=closed, target_cm=TARGET_CM, met=closed <= TARGET_CM,
                        random_compensated_rms_xy_cm=rows[(engine, 0.0, "random", "compensated")].rms_xy_cm,
                        random_seed_rms_xy_cm=rows[(engine, 0.0, "random", "seed")].rms_xy_cm)
            text += (f"**{name}, random perturbations: RMS XY {closed:.2f} cm closed loop (wanted: ≤ {TARGET_CM:g} cm, "
                     f"{'met' if closed <= TARGET_CM else 'NOT met'}); open loop "
                     f"{mine['random_compensated_rms_xy_cm']:.2f} cm compensated, "
                     f"{mine['random_seed_rms_xy_cm']:.2f} cm with the seed's release.**\n\n")
        if jitter > 0 and both:
            delays = {kind: {s: paired[(engine, j, s, "compensated")].rms_xy_cm
                             for s in ("delay -20 ms", "delay +20 ms")}
                      for kind, j in (("robust", jitter), ("plain", 0.0))}
            mine.update(paired_targets=len(both), paired_delay_20_ms_rms_xy_cm=delays)
            text += (f"**{name}, {plans_label(jitter)} plans on the {len(both)} targets both kinds planned, the "
                     f"gripper 20 ms early / late, compensated open loop: RMS XY "
                     f"{delays['robust']['delay -20 ms']:.2f} / {delays['robust']['delay +20 ms']:.2f} cm; plain "
                     f"plans of the same targets {delays['plain']['delay -20 ms']:.2f} / "
                     f"{delays['plain']['delay +20 ms']:.2f} cm.**\n\n")
        summary[engine] = mine
    return text, summary


def corrections_note(records: list[Any]) -> str:
    """How many closed-loop throws aimed off less than the whole first miss (their first throw's arm
    motion did not reach it), over all scenarios and under random perturbations with plain plans."""
    closed = [r for r in records if r.controller.startswith("closed loop") and r.planned and r.correction_shares]
    if not closed:
        return ""
    partial = [r for r in closed if r.correction_shares != [1.0, 1.0]]
    none = sum(r.correction_shares == [0.0, 0.0] for r in partial)
    random = [r for r in closed if r.scenario == "random" and r.release_jitter == 0]
    random_partial = sum(r.correction_shares != [1.0, 1.0] for r in random)
    return (f"\nClosed-loop throws aimed off less than the whole miss, the first throw's arm motion not reaching "
            f"it: {len(partial)} of {len(closed)} ({none} not at all, the first plan thrown again); under random "
            f"perturbations, plain plans: {random_partial} of {len(random)}.\n")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="the 6-target small reach grid (CI)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random perturbations")
    parser.add_argument("--jitter", type=float, default=0.02,
                        help="the robust plans' release jitter [s] (default 0.02; 0: plain plans only)")
    parser.add_argument("--engine", default="mujoco", choices=("mujoco", "drake", "both"),
                        help="the simulator(s) every plan is thrown in")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--executor", default="local", choices=("local", "ray"),
                        help="local processes (default) or Ray tasks (a local cluster of --workers CPUs)")
    parser.add_argument("--ray-address", default=None, help="with --executor ray: an existing cluster's address")
    parser.add_argument("--timing-fit", action="store_true",
                        help="also the closed loop that corrects a fitted release-time error first (slower)")
    args = parser.parse_args()
    controllers = CONTROLLERS if args.timing_fit else CONTROLLERS[:3]
    engines = ENGINES if args.engine == "both" else (args.engine,)
    jitters = (0.0, args.jitter) if args.jitter > 0 else (0.0,)
    env = environment()
    targets = reach_grid(small=args.quick)
    jobs = robustness_jobs(targets, controllers, args.seed, jitters=jitters, engines=engines)
    where = f"{args.workers} {'process(es)' if args.executor == 'local' else 'Ray worker(s)'}"
    print(f"robustness: {len(jobs)} targets × {len(SCENARIOS)} scenarios × {len(jitters)} kind(s) of plan in "
          f"{', '.join(engines)}, {where}", flush=True)
    started = time.perf_counter()
    records = run(jobs, args.workers, args.executor, args.ray_address)
    wall = time.perf_counter() - started
    rows = summarize_robustness(records)
    planned = {j: len({r.index for r in records if r.planned and r.release_jitter == j}) for j in jitters}
    flags = [("--quick", args.quick), (f"--seed {args.seed}", args.seed),
             (f"--jitter {args.jitter:g}", args.jitter != 0.02), (f"--engine {args.engine}", args.engine != "mujoco"),
             ("--timing-fit", args.timing_fit),
             (f"--executor {args.executor}", args.executor != "local")]
    command = " ".join(["python benchmarks/robustness.py"] + [flag for flag, given in flags if given])
    md = header("Robustness in simulation", command, env)
    timing = ("; \"closed loop, timing fit\": the same, but the part of the miss a release-time error "
              "explains is put down to timing and the controller opens that much earlier") if args.timing_fit else ""
    kinds = ", ".join(f"{plans_label(j)} {planned[j]}" for j in jitters)
    if args.jitter > 0:
        kinds += f" (robust: release_jitter = {args.jitter * 1e3:g} ms)"
    drake = (f" In Drake, the scenarios its cell models ({', '.join(engine_scenarios('drake', SCENARIOS))}): it has "
             f"no other ball mass, off-centre grasp or friction; the same plans, no setting fitted per engine."
             if "drake" in engines else "")
    md += (
        f"\nReach grid{' (small)' if args.quick else ''}: {len(targets)} targets (datasheet limits, approach −45°), "
        f"planned: {kinds}. "
        f"Each plan thrown in {' and '.join(ENGINE_NAMES[e] for e in engines)} under every scenario: "
        f"\"random\" draws one perturbation per target (seed {args.seed}) within these ranges — "
        f"extra gripper opening delay uniform ±20 ms (the compensated controller keeps its measured "
        f"belief), ball mass ×0.5–×2 log-uniform (the planner and arm controller keep 28 g), the ball "
        f"grasped 1 cm off the expected point in a random direction of the pads' plane, ball–pad "
        f"friction uniform 0.3–1.0, joint sensor noise σ = {POSITION_NOISE * 1e3:g} mrad and "
        f"{VELOCITY_NOISE:g} rad/s on what the arm and release controllers read; the other rows put one "
        f"kind alone at an end of its range, or the gripper 10 ms early or late; plain and robust plans of a "
        f"target meet the same perturbations.{drake} \"compensated\": tossopt's release; \"seed\": the seed's "
        f"launch-angle release (threshold 0°, 20 Hz gripper) on the same plans; \"closed loop\": "
        f"compensated, re-planned once for the target minus the first throw's horizontal miss, on the first "
        f"throw's arm motion (where that motion does not reach the whole correction, the largest share of the "
        f"miss's radial and lateral parts it reaches; none: the first plan again), and thrown again in the same "
        f"cell (fresh sensor noise){timing}. XY error to the original target over the landed "
        f"throws; each kind of plan over the targets it planned. Wall time {wall:.0f} s on {where}.\n\n")
    bold, summary = headline(records, engines, args.jitter if args.jitter > 0 else 0.0)
    md += bold + robustness_table(rows) + "\n"
    md += corrections_note(records)
    errors = [r for r in records if r.error]
    if errors:
        md += f"\nThrows that raised: {len(errors)} (first: {errors[0].error}).\n"
    stem = STEMS[args.engine] + ("_quick" if args.quick else "")
    RESULTS.mkdir(parents=True, exist_ok=True)
    png = RESULTS / f"{stem}.png"
    from tossopt.viz.figures import robustness_bars

    # One bar per controller and kind of plan, in the first engine.
    bars = [dataclasses.replace(r, controller=f"{r.controller}, {plans_label(r.release_jitter)}")
            for r in rows if r.engine == engines[0]]
    robustness_bars(bars, path=png, title=f"Reach grid{' (small)' if args.quick else ''}, "
                    f"{ENGINE_NAMES[engines[0]]}: RMS XY error under perturbations")
    md += f"\n![RMS XY error per perturbation, {ENGINE_NAMES[engines[0]]}]({png.name})\n"
    print()
    print(md)
    data = {"benchmark": "robustness", "quick": args.quick, "seed": args.seed, "jitter": args.jitter,
            "engines": list(engines), "workers": args.workers, "executor": args.executor,
            "wall_time": wall, "environment": env, "command": command, "scenarios": list(SCENARIOS),
            "planned": {plans_label(j): n for j, n in planned.items()}, "summary": summary,
            "rows": [asdict(r) for r in rows], "throws": [asdict(r) for r in records]}
    paths = write_results(STEMS[args.engine], args.quick, data, md)
    print("wrote", *(p.name for p in (*paths, png)))


if __name__ == "__main__":
    main()
