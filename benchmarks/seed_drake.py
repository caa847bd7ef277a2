"""The seed's table in the seed's own simulator: the paper's Fig. 5 beside the rebuilt seed and tossopt in both engines.

    python benchmarks/seed_drake.py            # 175 targets (about an hour on 2 busy cores)
    python benchmarks/seed_drake.py --quick    # 6 targets, written as seed_drake_quick.*
    python benchmarks/seed_drake.py --variants-only   # the pick-up's seat and the station's models alone,
                                                      # and the seat at every threshold (about 20 minutes on
                                                      # 2 cores), written as seed_drake_variants.*

Three parts, written to benchmarks/results/seed_drake.md/.json:

1. ``tossopt eval --grid seed --limits seed --method both --engine both``: the paper's published
   figures (``tossopt/baselines/seed_paper.json``), the rebuilt seed in MuJoCo and in its own
   Drake cell (``tossopt.drake.seed_cell``), tossopt in MuJoCo and in tossopt's Drake cell.
2. The differences between the seed's Drake cell and tossopt's, each changed alone in the seed's
   cell at the +3° threshold (the paper's best), over the same targets: the decision reaching the
   fingers only on the gripper's 20 Hz clock, tossopt's gripper (the WSG 50's datasheet opening),
   SAP contact at tossopt's stiffness, the velocity estimated by differencing, the arm tracking
   the stroke's own velocity, the WSG's own finger boxes, friction 0.5 and 2, and what the rebuild
   leaves out: the ball's seat in the grasp after a pick-up (5 and 10 mm nearer the palm or
   farther out along the fingers, 10 mm either way across their thickness) and the station's own
   iiwa 7 and WSG 50 models (``drake_models``' SDFs as Drake shipped them in 2020; Drake
   downloads the package on first use); the 0.1 ms step (ten times slower) and the seed's planner
   under other seeds of its differential evolution on the targets within 3 m; and the rebuilt
   planner's strokes beside those of the paper's saved plans. ``--variants-only`` runs only what
   the rebuild leaves out, beside the seed's cell, and the two seats nearer the palm at every
   threshold beside the paper's, into seed_drake_variants.md/.json (``--quick``: 6 targets).
3. tossopt's throws after the ball leaves the fingers (``seed_drake_exit.py``): which touch the
   robot again in Drake, where and when, and how the fingers opened, beside MuJoCo.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
import sys
import tempfile
import time
from dataclasses import asdict
from multiprocessing import Pool
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from planner_common import environment, header, markdown_table, write_results  # noqa: E402
from seed_drake_exit import (  # noqa: E402
    DETAIL_HEADERS,
    SUMMARY_HEADERS,
    detail_rows,
    exit_job,
    plan_sentence,
    summary_rows,
)

from tossopt.eval.command import main as eval_main  # noqa: E402
from tossopt.eval.grids import grid_targets  # noqa: E402

VARIANTS: dict[str, dict[str, Any]] = {
    "the seed's cell (Drake's WSG controller, decision straight through, TAMSI, 1 ms)": {},
    "decision reaches the fingers on the 20 Hz clock": {"command_on_tick": True},
    "tossopt's gripper (datasheet opening 0.42 m/s, 5 m/s²)": {"gripper": "profile"},
    "tossopt's gripper, on the 20 Hz clock": {"gripper": "profile", "command_on_tick": True},
    "SAP contact, 1e5 N/m, 1 ms relaxation": {"contact_solver": "sap"},
    "velocity by differencing the measured positions": {"velocity_estimate": "difference"},
    "arm tracks the stroke's own velocity and acceleration": {"analytic_reference": True},
    "the WSG's own finger boxes (Drake's schunk_wsg_50_no_tip.sdf)": {"finger_geometry": "wsg_sdf"},
    "ball–finger friction 0.5": {"friction": 0.5},
    "ball–finger friction 2": {"friction": 2.0},
}
NEAR_ONLY = {"0.1 ms step (targets within 3 m)": ({"time_step": 1e-4}, None)}
NEAR_ONLY |= {f"the planner's differential evolution with seed {seed} (targets within 3 m)": ({}, seed)
              for seed in (0, 1, 2, 3)}
SEAT = {"y": "along the fingers (−: towards the palm)", "z": "across the fingers' thickness"}
LEFT_OUT: dict[str, dict[str, Any]] = {
    f"ball seated {1e3 * offset:+g} mm {SEAT[axis]}": {"ball_offset": tuple(offset * (a == axis) for a in "xyz")}
    for axis, offsets in (("y", (-0.01, -0.005, 0.005, 0.01)), ("z", (-0.01, 0.01))) for offset in offsets}
LEFT_OUT["the station's iiwa 7 and WSG 50 (drake_models' SDFs as of 2020)"] = {"models": "station"}
"""What the rebuild leaves out (the seat a pick-up leaves the ball in, the station's models), each alone."""
VARIANTS |= LEFT_OUT
SEAT_SWEEP = {name: LEFT_OUT[name] for name in list(LEFT_OUT)[:2]}
"""The seats nearer the palm, thrown at every threshold beside the seed's cell (``--variants-only``)."""
THRESHOLDS = (-3.0, 0.0, 3.0, 6.0)
THRESHOLD = 3.0
PAPER_PLANS = {
    "source": "the seed's saved results of its 700 runs (175 targets, 4 thresholds), from its public code",
    "A4/A6 speed [rad/s]": (1.8, 8.1, 18.0),
    "release speed [m/s]": (1.35, 6.3, 15.9),
    "release height [m]": (0.40, math.nan, 0.80),
    "planned approach angle [°]": (-84.0, math.nan, -45.0),
    "cost evaluations": (1212, math.nan, 1950),
}
"""The paper's plans as its saved results give them: (least, median, largest); NaN where not saved."""


def throw_variant(job: tuple[int, tuple[float, ...], str, dict[str, Any], int | None, float]) -> dict[str, Any]:
    """One target's seed throw in one variant of the seed's Drake cell at a threshold [°] (``de_seed``: the
    planner's differential evolution under another random seed; None for the seed's own, 43)."""
    from unittest import mock

    import tossopt.baselines.seed as seed_planner
    from tossopt.baselines.seed_sim import plan_seed_throw
    from tossopt.drake.seed_cell import SeedCellOptions
    from tossopt.drake.seed_throw import grasp_pose, simulate_seed_drake

    index, target, name, changes, de_seed, threshold = job
    with mock.patch.object(seed_planner, "DE_SEED", seed_planner.DE_SEED if de_seed is None else de_seed):
        throw = plan_seed_throw(np.array(target))
    result = simulate_seed_drake(throw, threshold, SeedCellOptions(**changes))
    plan = throw.seed
    fingers = grasp_pose(throw.robot, plan.release_q)[0][:, 1]  # the gripper's y axis in the world
    speeds = np.abs(plan.release_dq[[3, 5]])
    return {"index": index, "target": list(target), "variant": name, "threshold_deg": threshold,
            "fingers_elevation_deg": math.degrees(math.asin(float(fingers[2]))), "tau": plan.tau, "lam": plan.lam,
            "joint_speed": float(np.max(speeds)), "release_speed": float(np.linalg.norm(plan.release_velocity)),
            "release_height": float(plan.release_position[2]),
            "planned_approach_deg": math.degrees(plan.approach_angle),
            "evaluations": plan.evaluations, **asdict(result)}


def plan_rows(throws: list[dict[str, Any]]) -> list[list[Any]]:
    """The rebuilt planner's strokes (the seed's cell's own variant) beside the paper's saved plans."""
    mine = [t for t in throws if t["variant"] == next(iter(VARIANTS))]
    keys = {"A4/A6 speed [rad/s]": "joint_speed", "release speed [m/s]": "release_speed",
            "release height [m]": "release_height", "planned approach angle [°]": "planned_approach_deg",
            "cost evaluations": "evaluations"}
    rows = []
    for label, key in keys.items():
        values = np.array([t[key] for t in mine], dtype=float)
        paper = PAPER_PLANS[label]
        rows.append([label, " / ".join("—" if math.isnan(v) else f"{v:g}" for v in paper),
                     f"{values.min():.3g} / {np.median(values):.3g} / {values.max():.3g}"])
    for label, key in (("stroke time τ [s]", "tau"), ("release fraction λ", "lam")):
        values = np.array([t[key] for t in mine])
        rows.append([label, "not saved", f"{values.min():.3g} / {np.median(values):.3g} / {values.max():.3g}"])
    return rows


def rms(values: list[float]) -> float:
    return float(np.sqrt(np.mean(np.square(values)))) if values else math.nan


def summarise(throws: list[dict[str, Any]], names: list[str], near: list[int]
              ) -> tuple[list[list[Any]], list[dict[str, Any]]]:
    """Part 2's table rows and summaries, one per variant in ``names`` (``near``: the targets within 3 m)."""
    rows, summary = [], []
    for name in names:
        mine = [t for t in throws if t["variant"] == name and t["landed"]]
        close = [t for t in mine if t["index"] in near]
        entry = {"variant": name, "landed": len(mine), "rms_xy_m": rms([t["xy_error"] for t in mine]),
                 "near_rms_xy_m": rms([t["xy_error"] for t in close]),
                 "rms_angle_deg": math.degrees(rms([t["angle_error"] for t in mine])),
                 "short_fraction": float(np.mean([t["range_error"] < 0 for t in mine])) if mine else math.nan,
                 "mean_decision_delay_ms": 1e3 * float(np.mean([t["decision_delay"] for t in mine])) if mine
                 else math.nan,
                 "mean_slip_mm": 1e3 * float(np.mean([t["slip"] for t in mine])) if mine else math.nan,
                 "mean_release_speed_error_m_s": float(np.mean([t["release_speed_error"] for t in mine
                                                                if math.isfinite(t["release_speed_error"])]))
                 if mine else math.nan,
                 "near_mean_tau_s": float(np.mean([t["tau"] for t in close])) if close else math.nan,
                 "near_mean_lam": float(np.mean([t["lam"] for t in close])) if close else math.nan}
        summary.append(entry)
        rows.append([name, entry["landed"], f"{100 * entry['rms_xy_m']:.1f}", f"{100 * entry['near_rms_xy_m']:.1f}",
                     f"{entry['rms_angle_deg']:.2f}", f"{100 * entry['short_fraction']:.0f}%",
                     f"{entry['mean_decision_delay_ms']:.1f}", f"{entry['mean_slip_mm']:.2f}",
                     f"{entry['mean_release_speed_error_m_s']:+.3f}", f"{entry['near_mean_tau_s']:.3f}",
                     f"{entry['near_mean_lam']:.3f}"])
    return rows, summary


def drake_versions() -> dict[str, str]:
    """The installed Drake's version and the ``drake_models`` commit it pins (where the station's SDFs come from)."""
    import importlib.metadata

    import pydrake

    pin = Path(pydrake.__file__).parent / "share" / "drake" / "multibody" / "parsing" / "drake_models.json"
    return {"drake": importlib.metadata.version("drake"), "drake_models": json.loads(pin.read_text())["commit"]}


def variants_only(workers: int, quick: bool) -> None:
    """What the rebuild leaves out (:data:`LEFT_OUT`) beside the seed's cell at +3°, and the seats nearer the
    palm (:data:`SEAT_SWEEP`) at every threshold beside the paper's, over the seed's 175 targets."""
    from tossopt.baselines.seed_paper import paper_rows

    env = environment() | drake_versions()
    targets, _ = grid_targets("seed", quick)
    near = [i for i, t in enumerate(targets) if math.hypot(t[0], t[1]) <= 3.0 + 1e-9]
    base = next(iter(VARIANTS))
    names = [base, *LEFT_OUT]
    runs = [(name, THRESHOLD) for name in names]
    runs += [(name, threshold) for name in (base, *SEAT_SWEEP) for threshold in THRESHOLDS if threshold != THRESHOLD]
    jobs = [(i, tuple(map(float, t)), name, LEFT_OUT.get(name, {}), None, threshold) for name, threshold in runs
            for i, t in enumerate(targets)]
    started = time.perf_counter()
    with Pool(workers) as pool:
        throws = pool.map(throw_variant, jobs, chunksize=4)
    wall = time.perf_counter() - started
    at = [t for t in throws if t["threshold_deg"] == THRESHOLD]
    rows, summary = summarise(at, names, near)
    mine = {t["index"]: t["range_error"] for t in at if t["variant"] == base}
    for row, entry in zip(rows, summary):
        own = [t for t in at if t["variant"] == entry["variant"]]
        entry["near_rms_change_m"] = rms([t["range_error"] - mine[t["index"]] for t in own if t["index"] in near])
        entry["near_mean_range_error_m"] = float(np.mean([t["range_error"] for t in own if t["index"] in near]))
        entry["mean_slip_y_mm"] = 1e3 * float(np.mean([t["slip_offset"][1] for t in own]))
        row[4:4] = [f"{100 * entry['near_rms_change_m']:.1f}", f"{100 * entry['near_mean_range_error_m']:+.1f}"]
        row.insert(10, f"{entry['mean_slip_y_mm']:+.2f}")
    paper = {r.threshold_deg: r for r in paper_rows()}
    sweep = []
    for name in (base, *SEAT_SWEEP):
        for threshold in THRESHOLDS:
            own = [t for t in throws if t["variant"] == name and t["threshold_deg"] == threshold and t["landed"]]
            close = [t for t in own if t["index"] in near]
            sweep.append([name, f"{threshold:+g}°", len(own), f"{100 * paper[threshold].rms_xy:.1f}",
                          f"{100 * rms([t['xy_error'] for t in own]):.1f}", f"{100 * paper[threshold].near_rms_xy:.1f}",
                          f"{100 * rms([t['xy_error'] for t in close]):.1f}",
                          f"{paper[threshold].near_rms_angle_deg:.2f}",
                          f"{math.degrees(rms([t['angle_error'] for t in close])):.2f}",
                          f"{100 * np.mean([t['range_error'] < 0 for t in own]):.0f}%"])
    elevation = np.array([t["fingers_elevation_deg"] for t in at if t["variant"] == base])
    command = ("python benchmarks/seed_drake.py --variants-only" + (" --quick" if quick else "")
               + ("" if workers == 2 else f" --workers {workers}"))
    lines = [header("The seed's Drake cell: what the rebuild leaves out", command, env).rstrip("\n"), "",
             f"Drake {env['drake']}, its `drake_models` at `{env['drake_models'][:10]}`. The seed's own Drake cell at "
             f"the +{THRESHOLD:g}° threshold on its {len(targets)} targets ({len(near)} within 3 m), one difference "
             "at a time: the ball seated off the grasp frame's origin (0.11 m along the gripper's y), where a "
             "pick-up could have left it (the planner and the release still assume the origin, as the seed's "
             "did), and the station's own iiwa 7 and WSG 50 models in place of the planner's URDF "
             "(`tossopt.drake.seed_models`). Columns as in `seed_drake.md`'s part 2; \"change\": the RMS over the "
             "targets within 3 m of each landing's signed range error minus the seed's cell's; \"range\": their "
             "mean signed range error (+: overthrow); \"slip y\": the slip's mean component along the fingers "
             f"(−: towards the palm). Wall time {wall:.0f} s on {workers} worker(s) for both tables.", "",
             markdown_table(["variant", "landed", "RMS XY [cm]", "≤ 3 m: RMS XY [cm]", "≤ 3 m: change [cm]",
                             "≤ 3 m: range [cm]", "RMS angle [°]", "short", "decision delay [ms]", "slip [mm]",
                             "slip y [mm]", "speed error [m/s]", "≤ 3 m: τ [s]", "≤ 3 m: λ"], rows), "",
             f"At release the fingers (the gripper's +y) point {np.min(elevation):.0f}° to {np.max(elevation):.0f}° "
             f"above the horizontal (median {np.median(elevation):.0f}°): a ball seated nearer the palm sits "
             f"{'lower' if np.median(elevation) > 0 else 'higher'}.",
             "", "The seats nearer the palm at every threshold, beside the seed's cell and the paper's Fig. 5 "
             "(\"short\": over all targets).", "",
             markdown_table(["variant", "threshold", "landed", "paper: RMS XY [cm]", "RMS XY [cm]",
                             "paper ≤ 3 m [cm]", "≤ 3 m: RMS XY [cm]", "paper ≤ 3 m: angle [°]",
                             "≤ 3 m: RMS angle [°]", "short"], sweep)]
    data = {"command": command, "environment": env, "workers": workers, "variants_wall_time_s": wall,
            "threshold_deg": THRESHOLD, "variants": summary, "threshold_sweep": sweep, "variant_throws": throws}
    json_path, md_path = write_results("seed_drake_variants", quick, data, "\n".join(lines))
    print("\n".join(lines))
    print(f"wrote {json_path} and {md_path}", file=sys.stderr)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--variants-only", action="store_true",
                        help="only what the rebuild leaves out, beside the seed's cell, within 3 m")
    args = parser.parse_args()
    if args.variants_only:
        variants_only(args.workers, args.quick)
        return
    env = environment()
    started = time.perf_counter()
    with tempfile.TemporaryDirectory() as folder:
        eval_json = Path(folder) / "eval.json"
        eval_args = argparse.Namespace(grid="seed", robot="iiwa7", limits="seed", method="both", engine="both",
                                       json=str(eval_json), markdown=None, png=None, small=args.quick,
                                       workers=args.workers)
        buffer = io.StringIO()
        with contextlib.redirect_stdout(buffer), contextlib.redirect_stderr(io.StringIO()):
            eval_main(eval_args)
        part1 = json.loads(eval_json.read_text())
    table_time = time.perf_counter() - started
    table = buffer.getvalue().split("\n", 2)[2]  # the eval's Markdown without its title

    targets, _ = grid_targets("seed", args.quick)
    near = [i for i, t in enumerate(targets) if math.hypot(t[0], t[1]) <= 3.0 + 1e-9]
    jobs = [(i, tuple(map(float, t)), name, changes, None, THRESHOLD) for name, changes in VARIANTS.items()
            for i, t in enumerate(targets)]
    jobs += [(i, tuple(map(float, targets[i])), name, changes, seed, THRESHOLD)
             for name, (changes, seed) in NEAR_ONLY.items() for i in near]
    variant_started = time.perf_counter()
    with Pool(args.workers) as pool:
        throws = pool.map(throw_variant, jobs, chunksize=4)
    variant_time = time.perf_counter() - variant_started
    rows, summary = summarise(throws, [*VARIANTS, *NEAR_ONLY], near)

    tossopt_drake = [r for r in part1["engine_throws"] if r["engine"] == "drake" and r["method"] == "tossopt"]
    from tossopt.eval.metrics import RECONTACT

    part1_exits = [{"index": r["index"], "distance": r["distance"], "landed": bool(r["landed"]),
                    "xy_error": r["xy_error"] if r["xy_error"] is not None else math.nan,
                    "recontact": bool(r["landed"]) and (r["contact_after_separation"] or 0.0) > RECONTACT}
                   for r in tossopt_drake if r["planned"]]
    exit_started = time.perf_counter()
    with Pool(args.workers) as pool:
        exits = sum(pool.map(exit_job, [(i, tuple(map(float, t)), ("mujoco", "drake:fingers"))
                                        for i, t in enumerate(targets)], chunksize=2), [])
        again = sorted({r["index"] for r in exits if r["recontact"] and r["run"] == "drake:fingers"}
                       | {r["index"] for r in part1_exits if r["recontact"]})
        exits += sum(pool.map(exit_job, [(i, tuple(map(float, targets[i])), ("drake:surface",)) for i in again],
                              chunksize=1), [])
    exit_time = time.perf_counter() - exit_started
    exit_summary, exit_rows = summary_rows(exits, part1_exits)

    command = "python benchmarks/seed_drake.py" + (" --quick" if args.quick else "")
    title = "The seed's table in Drake: the paper, the rebuilt seed and tossopt in both engines"
    lines = [header(title, command, env).rstrip("\n"), "",
             f"Part 1 is `tossopt eval --grid seed --limits seed --method both --engine both --workers {args.workers}`"
             f"{' --small' if args.quick else ''}: {table_time:.0f} s wall time on {args.workers} worker(s).", "",
             table.strip(), "",
             "## What each difference does in the seed's Drake cell", "",
             f"The seed's own Drake cell at the +{THRESHOLD:g}° threshold, changed one piece at a time towards "
             f"tossopt's Drake cell or the paper's ({len(targets)} targets; the 0.1 ms step and the planner's other "
             f"seeds only on the {len(near)} within 3 m). "
             "\"decision delay\": mean decision time minus the plan's release instant; \"slip\": mean "
             "displacement of the ball in the grasp frame from the start to the decision; \"speed error\": mean "
             "ball speed 30 ms after the decision minus the planned release speed; τ, λ: the planned stroke time "
             "and release fraction, mean over the targets within 3 m. "
             f"Wall time {variant_time:.0f} s on {args.workers} worker(s).", "",
             markdown_table(["variant", "landed", "RMS XY [cm]", "≤ 3 m: RMS XY [cm]", "RMS angle [°]", "short",
                             "decision delay [ms]", "slip [mm]", "speed error [m/s]", "≤ 3 m: τ [s]",
                             "≤ 3 m: λ"], rows), "",
             "The rebuilt planner's strokes (the seed's planner, its seed 43, today's SciPy) beside the paper's, "
             f"least / median / largest over the targets; the paper's from {PAPER_PLANS['source']}.", "",
             markdown_table(["quantity", "paper", "rebuilt"], plan_rows(throws)), "",
             "## tossopt's throws after the ball leaves the fingers", "",
             "tossopt's plans under the seed's limits thrown in MuJoCo and in tossopt's Drake cell, the cell's "
             "gripper opening from the ball's surface (its setting now; the row is part 1's) and from the fingers' "
             "pressed position (as before), the ball's way out of the hand replayed in the Drake cell's geometry "
             "(`tossopt.drake.exit`). \"touch the robot again\": the ball touched the robot more than "
             f"{1e3 * RECONTACT:g} ms after it separated from the fingers; \"opening\": the fingers' inner faces "
             "beyond the ball's surface. "
             f"Wall time {exit_time:.0f} s on {args.workers} worker(s).", "",
             markdown_table(SUMMARY_HEADERS, exit_rows), "",
             plan_sentence(exits), "",
             "Every target whose ball touched the robot again in a Drake run, by its error before (\"+5 ms\": "
             "5 ms after the separation, or after the planned release on the plan's own way out; \"ball across / "
             "sideways\": its velocity relative to the hand along the fingers' normal and along their thickness).",
             "", markdown_table(DETAIL_HEADERS, detail_rows(exits))]
    data = {"command": command, "environment": env, "workers": args.workers, "table_wall_time_s": table_time,
            "variants_wall_time_s": variant_time, "threshold_deg": THRESHOLD, "variants": summary,
            "variant_throws": throws, "paper_plans": PAPER_PLANS, "exit_wall_time_s": exit_time,
            "exit_summary": exit_summary, "exits": exits}
    json_path, md_path = write_results("seed_drake", args.quick, data, "\n".join(lines))
    print("\n".join(lines))
    print(f"wrote {json_path} and {md_path}", file=sys.stderr)


if __name__ == "__main__":
    main()
