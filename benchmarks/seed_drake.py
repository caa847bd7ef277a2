"""The seed's table in the seed's own simulator: the paper's Fig. 5 beside the rebuilt seed and tossopt in both engines.

    python benchmarks/seed_drake.py            # 175 targets (about 15 minutes on 2 cores)
    python benchmarks/seed_drake.py --quick    # 6 targets, written as seed_drake_quick.*

Two parts, written to benchmarks/results/seed_drake.md/.json:

1. ``tossopt eval --grid seed --limits seed --method both --engine both``: the paper's published
   figures (``tossopt/baselines/seed_paper.json``), the rebuilt seed in MuJoCo and in its own
   Drake cell (``tossopt.drake.seed_cell``), tossopt in MuJoCo and in tossopt's Drake cell.
2. The differences between the seed's Drake cell and tossopt's, each changed alone in the seed's
   cell at the +3° threshold (the paper's best), over the same targets: the decision reaching the
   fingers only on the gripper's 20 Hz clock, tossopt's gripper (the WSG 50's datasheet opening),
   SAP contact at tossopt's stiffness, the velocity estimated by differencing, the arm tracking
   the stroke's own velocity; the 0.1 ms step (ten times slower) on the targets within 3 m.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import math
import sys
import time
from dataclasses import asdict
from multiprocessing import Pool
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from planner_common import environment, header, markdown_table, write_results  # noqa: E402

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
}
FINE = ("0.1 ms step (targets within 3 m)", {"time_step": 1e-4})
THRESHOLD = 3.0


def throw_variant(job: tuple[int, tuple[float, ...], str, dict[str, Any]]) -> dict[str, Any]:
    """One target's seed throw in one variant of the seed's Drake cell."""
    from tossopt.baselines.seed_sim import plan_seed_throw
    from tossopt.drake.seed_cell import SeedCellOptions
    from tossopt.drake.seed_throw import simulate_seed_drake

    index, target, name, changes = job
    throw = plan_seed_throw(np.array(target))
    result = simulate_seed_drake(throw, THRESHOLD, SeedCellOptions(**changes))
    return {"index": index, "target": list(target), "variant": name, **asdict(result)}


def rms(values: list[float]) -> float:
    return float(np.sqrt(np.mean(np.square(values)))) if values else math.nan


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    env = environment()
    started = time.perf_counter()
    eval_args = argparse.Namespace(grid="seed", robot="iiwa7", limits="seed", method="both", engine="both",
                                   json=None, markdown=None, png=None, small=args.quick, workers=args.workers)
    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        eval_main(eval_args)
    table_time = time.perf_counter() - started
    table = buffer.getvalue().split("\n", 2)[2]  # the eval's Markdown without its title

    targets, _ = grid_targets("seed", args.quick)
    near = [i for i, t in enumerate(targets) if math.hypot(t[0], t[1]) <= 3.0 + 1e-9]
    jobs = [(i, tuple(map(float, t)), name, changes) for name, changes in VARIANTS.items()
            for i, t in enumerate(targets)]
    jobs += [(i, tuple(map(float, targets[i])), FINE[0], FINE[1]) for i in near]
    variant_started = time.perf_counter()
    with Pool(args.workers) as pool:
        throws = pool.map(throw_variant, jobs, chunksize=4)
    variant_time = time.perf_counter() - variant_started
    rows, summary = [], []
    for name in [*VARIANTS, FINE[0]]:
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
                 if mine else math.nan}
        summary.append(entry)
        rows.append([name, entry["landed"], f"{100 * entry['rms_xy_m']:.1f}", f"{100 * entry['near_rms_xy_m']:.1f}",
                     f"{entry['rms_angle_deg']:.2f}", f"{100 * entry['short_fraction']:.0f}%",
                     f"{entry['mean_decision_delay_ms']:.1f}", f"{entry['mean_slip_mm']:.2f}",
                     f"{entry['mean_release_speed_error_m_s']:+.3f}"])
    command = "python benchmarks/seed_drake.py" + (" --quick" if args.quick else "")
    title = "The seed's table in Drake: the paper, the rebuilt seed and tossopt in both engines"
    lines = [header(title, command, env).rstrip("\n"), "",
             f"Part 1 is `tossopt eval --grid seed --limits seed --method both --engine both --workers {args.workers}`"
             f"{' --small' if args.quick else ''}: {table_time:.0f} s wall time on {args.workers} worker(s).", "",
             table.strip(), "",
             "## What each difference does in the seed's Drake cell", "",
             f"The seed's own Drake cell at the +{THRESHOLD:g}° threshold, changed one piece at a time towards "
             f"tossopt's Drake cell ({len(targets)} targets; the 0.1 ms step only on the {len(near)} within 3 m). "
             "\"decision delay\": mean decision time minus the plan's release instant; \"slip\": mean "
             "displacement of the ball in the grasp frame from the start to the decision; \"speed error\": mean "
             "ball speed 30 ms after the decision minus the planned release speed. "
             f"Wall time {variant_time:.0f} s on {args.workers} worker(s).", "",
             markdown_table(["variant", "landed", "RMS XY [cm]", "≤ 3 m: RMS XY [cm]", "RMS angle [°]", "short",
                             "decision delay [ms]", "slip [mm]", "speed error [m/s]"], rows)]
    data = {"command": command, "environment": env, "workers": args.workers, "table_wall_time_s": table_time,
            "variants_wall_time_s": variant_time, "threshold_deg": THRESHOLD, "variants": summary,
            "variant_throws": throws}
    json_path, md_path = write_results("seed_drake", args.quick, data, "\n".join(lines))
    print("\n".join(lines))
    print(f"wrote {json_path} and {md_path}", file=sys.stderr)


if __name__ == "__main__":
    main()
