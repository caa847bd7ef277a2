"""MuJoCo reach grid of the arms of example-robot-data (datasheet limits): every throw planned and simulated.

For each arm (Panda, UR5, xArm 7), the iiwa's ``reach`` grid of ``tossopt eval`` scaled to that
arm (:func:`tossopt.eval.grids.scaled_reach_grid`): at each height −0.5/0/+0.5 m, 7 radii evenly
from 0.8 m to the arm's verified reach there, at 8 headings, approach −45°. Each target is planned
and simulated with ``tossopt eval``'s own machinery (:func:`tossopt.eval.run.run_grid`: the planner
without an iteration budget, datasheet limits, free stroke; MuJoCo, compensated release).

**The reach at each height** is the least, over the headings 0° and 180°, of the verified reach
``benchmarks/arm_reach_coverage.py --quick`` measured (its ``results/arm_reach_coverage_quick.json``:
a distance ``plan()`` plans with a refusal 1 cm farther). Where that search found no distance at a
heading (it starts from the reach problem's optimum and steps in 1, 2, 4, … cm, so refusals
far out can hide a nearer reach), it is measured here with the same machinery
(``planner_reach.farthest``) started from the first of its ladder 0.5, 1, 2, … m that plans.

The requirement per arm: RMS XY ≤ 1 cm over the landed throws, no joint limit or torque
exceeded by the simulated arm (``SimResult.limit_violations``: 1 % over), no re-contact (the
ball touching the robot more than 1.5 ms after leaving the fingers).

**Torques.** Under datasheet limits the simulated motors clip at the effort limits, so an applied
torque cannot exceed them and the torque part of ``limit_violations`` cannot fail. The script
also counts the throws whose *commanded* torque (the controller's, before clipping) passed a
limit by more than 1 %, and simulates each of them again (:func:`saturation`) to say when: at a
change of the physics step (into or out of the release window) or elsewhere.

    python benchmarks/arm_sim_grid.py --quick --workers 2     # 6 targets per arm, a few minutes
    python benchmarks/arm_sim_grid.py --workers 2             # 168 targets per arm
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import planner_reach  # noqa: E402
from planner_common import RESULTS, Progress, environment, header, markdown_table, run_jobs, write_results  # noqa: E402

ARMS = ("panda", "ur5", "xarm7")
LIMITS = "datasheet"
COVERAGE = RESULTS / "arm_reach_coverage_quick.json"
"""Where the arms' verified reach is read from (``benchmarks/arm_reach_coverage.py --quick``)."""
REACH_HEADINGS = (0.0, 180.0)
RMS_BOUND_CM = 1.0
SATURATION_TOLERANCE = 0.01
"""A commanded torque this share over its limit counts as a saturated motor (as ``limit_violations``)."""
ANGLE_DEG = -45.0


def measured_reach(coverage: dict[str, Any], robot: str) -> dict[tuple[float, float], float]:
    """``{(height, heading): verified reach [m] or NaN}`` of ``robot`` from the coverage results (−45°, free)."""
    out: dict[tuple[float, float], float] = {}
    for row in coverage["arms"][robot]["reach"]:
        if row["limits"] == LIMITS and row["stroke"] == "free" and row["angle"] == ANGLE_DEG:
            cold = row["cold"]
            out[(float(row["height"]), float(row["heading"]))] = math.nan if cold is None else float(cold)
    return out


def ladder_reach(job: tuple[str, float, float]) -> dict[str, Any]:
    """``(robot, height, heading_deg)``: the verified reach [m] searched from the ladder's first plan."""
    from tossopt.planning.planner import get_planner

    robot, height, heading_deg = job
    planner = get_planner(robot, LIMITS, "free")
    probe = planner_reach.Probe(planner, math.radians(heading_deg), height, ANGLE_DEG, None)
    reach, asked = planner_reach.farthest(0.0, probe.cold_plans)
    return {"robot": robot, "height": height, "heading": heading_deg, "reach": reach, "asked": asked,
            "probes": {str(k): v for k, v in sorted(probe.cold.items())}}


def arm_reach(robot: str, coverage: dict[str, Any], workers: int) -> tuple[dict[float, float], list[dict[str, Any]]]:
    """The reach [m] per height (least over :data:`REACH_HEADINGS`), and where each figure came from."""
    from tossopt.eval.grids import REACH_HEIGHTS

    known = measured_reach(coverage, robot)
    missing = [(robot, z, h) for z in REACH_HEIGHTS for h in REACH_HEADINGS if not math.isfinite(known.get((z, h),
                                                                                                          math.nan))]
    ladder = run_jobs(ladder_reach, missing, workers, Progress(len(missing), f"{robot} reach")) if missing else []
    sources = [{"height": z, "heading": h, "reach": known[(z, h)], "source": "arm_reach_coverage_quick.json"}
               for z in REACH_HEIGHTS for h in REACH_HEADINGS if (z, h) in known and math.isfinite(known[(z, h)])]
    sources += [{"height": r["height"], "heading": r["heading"], "reach": r["reach"], "source": "ladder, here",
                 "asked": r["asked"], "probes": r["probes"]} for r in ladder]
    sources.sort(key=lambda s: (s["height"], s["heading"]))
    reach = {}
    for z in REACH_HEIGHTS:
        values = [s["reach"] for s in sources if s["height"] == z and math.isfinite(s["reach"])]
        reach[z] = min(values) if values else math.nan
    return reach, sources


def saturation(job: tuple[str, list[float]]) -> dict[str, Any]:
    """``(robot, target)``: planned and simulated again, where and when the commanded torque passed its limit.

    The simulated motors clip at the effort limits (datasheet profile), so an applied torque
    never exceeds them; the controller's command before clipping says whether a motor saturated.
    A *step change* is a sample whose physics step differs from the one before (into and out of
    the release window's fine steps, and the coarse step shortened to land on the window's
    start): the computed-torque law's reference acceleration there is the change of the
    reference's mid-step velocity over the new step, ``(dq(t + h/2) − dq(t − h_before/2)) / h``,
    about ``(h_before + h) / (2 h)`` times the reference's own (the semi-implicit Euler velocity
    lags half a step, and the half step changes); the steps before and at each sample over the
    limit are kept (``steps_over``, [s]).
    """
    from tossopt.eval.grids import REACH_APPROACH
    from tossopt.eval.run import make_throw, simulate_throw

    robot, target = job
    result = simulate_throw("tossopt", make_throw("tossopt", np.asarray(target), REACH_APPROACH, robot, LIMITS), None)
    ratio = np.abs(result.commanded_torques) / result.limits.effort
    steps = np.diff(result.times)[: len(ratio)]
    change = np.zeros(len(ratio), bool)
    change[1:] = np.abs(steps[1:] - steps[:-1]) > 0.01 * steps[:-1]
    over = ratio > 1 + SATURATION_TOLERANCE
    times = result.times[: len(ratio)]
    elsewhere = ratio[~change]
    return {"robot": robot, "target": list(target), "max_ratio": ratio.max(axis=0).tolist(),
            "max_ratio_away_from_step_changes": elsewhere.max(axis=0).tolist(),
            "samples_over": int(over.any(axis=1).sum()),
            "samples_over_at_step_changes": int((over.any(axis=1) & change).sum()),
            "joints_over": [f"A{j + 1}" for j in np.flatnonzero(over.any(axis=0))],
            "times_over": times[over.any(axis=1)].tolist(), "release_time": float(result.planned_release_time),
            "step_changes": times[change].tolist(),
            "steps_over": [(float(steps[k - 1]), float(steps[k])) for k in np.flatnonzero(over.any(axis=1))],
            "xy_error": float(result.xy_error)}


def outliers(records: list[Any]) -> list[Any]:
    """Planned throws that failed the requirement one by one: no landing, > 1 cm, re-contact, limits, errors."""
    from tossopt.eval.metrics import RECONTACT

    return [r for r in records if r.planned and (r.error is not None or not r.landed or r.violations
                                                 or 100 * r.xy_error > RMS_BOUND_CM
                                                 or r.contact_after_separation > RECONTACT)]


def height_rows(records: list[Any], reach: dict[float, float]) -> list[list[Any]]:
    from tossopt.eval.metrics import RECONTACT, rms

    rows = []
    for z, r_max in reach.items():
        mine = [r for r in records if abs(r.target[2] - z) < 1e-9]
        landed = [r for r in mine if r.landed]
        rows.append([f"{z:+.1f}", f"{r_max:.2f}", f"{sum(r.planned for r in mine)}/{len(mine)}", len(landed),
                     f"{100 * rms([r.xy_error for r in landed]):.2f}" if landed else "—",
                     f"{100 * max(r.xy_error for r in landed):.2f}" if landed else "—",
                     sum(bool(r.violations) for r in mine if r.planned),
                     sum(r.contact_after_separation > RECONTACT for r in landed)])
    return rows


def describe(r: Any) -> str:
    from tossopt.eval.metrics import point_text

    extra = (f"; release Δt {1e3 * r.release_time_error:+.1f} ms, Δp {1e3 * r.release_position_error:.1f} mm, "
             f"Δv {1e3 * r.release_velocity_error:.0f} mm/s, slip {1e3 * r.release_slip_velocity:.0f} mm/s, "
             f"contact after separation {1e3 * r.contact_after_separation:.1f} ms" if r.landed else "")
    return f"- {point_text(r.target)} m (r = {r.distance:.2f} m): {r.summary()}{extra}"


def main() -> None:
    from tossopt.eval.grids import REACH_APPROACH, scaled_reach_grid
    from tossopt.eval.metrics import summarize
    from tossopt.eval.run import run_grid

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", nargs="+", default=list(ARMS), choices=ARMS, help="arms to throw with")
    parser.add_argument("--quick", action="store_true", help="6 targets per arm (the grid's small subset)")
    parser.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    args = parser.parse_args()
    env = environment()
    coverage = json.loads(COVERAGE.read_text())
    command = "python benchmarks/arm_sim_grid.py " + " ".join(sys.argv[1:])
    title = "MuJoCo reach grid of the arms of example-robot-data (datasheet limits)"
    results: dict[str, Any] = {"environment": env, "command": command, "reach_source": COVERAGE.name,
                               "reach_source_commit": coverage["environment"].get("commit", ""),
                               "rms_bound_cm": RMS_BOUND_CM, "arms": {}}
    lines = [header(title, command, env),
             f"Targets: at each height 7 radii evenly from 0.8 m to the arm's verified reach there (the least "
             f"over headings 0° and 180°; from `{COVERAGE.name}`, commit "
             f"`{results['reach_source_commit'][:10]}`, or measured here where it has none), 8 headings"
             f"{' (the small subset: 6 targets)' if args.quick else ''}, approach {ANGLE_DEG:g}°; planned with "
             f"`tossopt eval`'s machinery (no iteration budget, free stroke) and simulated in MuJoCo "
             f"(compensated release). Requirement: RMS XY ≤ {RMS_BOUND_CM:g} cm, no limit or torque "
             f"violation, no re-contact.\n"]
    summary = []
    for robot in args.robot:
        t0 = time.perf_counter()
        reach, sources = arm_reach(robot, coverage, args.workers)
        heights = [z for z, value in reach.items() if math.isfinite(value) and value >= 0.8]
        if len(heights) < len(reach):
            lines.append(f"\n## {robot}\n\nNo verified reach of at least 0.8 m at heights "
                         f"{[z for z in reach if z not in heights]} m: {reach}\n")
            results["arms"][robot] = {"reach": reach, "reach_sources": sources}
            continue
        targets = scaled_reach_grid(reach, small=args.quick)
        records = run_grid(targets, "tossopt", REACH_APPROACH, robot=robot, limits=LIMITS, workers=args.workers,
                           progress=True)
        saturated = [r for r in records if r.landed and r.max_commanded_torque_ratio > 1 + SATURATION_TOLERANCE]
        diagnosed = run_jobs(saturation, [(robot, r.target) for r in saturated], args.workers,
                             Progress(len(saturated), f"{robot} saturation")) if saturated else []
        diagnosed.sort(key=lambda d: [r.target for r in saturated].index(d["target"]))
        wall = time.perf_counter() - t0
        row = summarize(records)[0]
        bad = outliers(records)
        met = (row.landed > 0 and row.rms_xy_cm <= RMS_BOUND_CM and row.throws_with_violations == 0
               and row.recontacts == 0 and row.errors == 0 and row.landed == row.planned)
        results["arms"][robot] = {"reach": reach, "reach_sources": sources, "targets": targets.tolist(),
                                  "row": asdict(row), "met": met, "wall_time_s": wall, "saturated": diagnosed,
                                  "throws": [asdict(r) for r in records]}
        summary.append([robot, f"{row.planned}/{row.targets}", row.landed, f"{row.rms_xy_cm:.2f}",
                        f"{row.worst_xy_cm:.2f}", row.throws_with_violations, len(saturated), row.recontacts,
                        row.errors, "met" if met else "NOT met"])
        refused = [r for r in records if not r.planned]
        lines += [f"\n## {robot}\n",
                  "Reach per height [m]: " + ", ".join(
                      f"z = {z:+.1f}: {value:.2f}" for z, value in reach.items()) + "; from " + "; ".join(
                      f"{s['heading']:g}° at {s['height']:+.1f} m: {s['reach']:.2f} ({s['source']})"
                      for s in sources) + ".\n",
                  markdown_table(["z [m]", "reach [m]", "planned", "landed", "RMS XY [cm]", "worst XY [cm]",
                                  "limit/torque violations (applied)", "re-contacts"], height_rows(records, reach)),
                  f"\nMean plan time {row.mean_plan_time_s:.2f} s, simulation {row.mean_sim_time_s:.2f} s; "
                  f"wall time {wall:.0f} s on {args.workers} worker(s).\n"]
        landed = [r for r in records if r.landed]
        at_changes = sum(d["samples_over"] == d["samples_over_at_step_changes"] for d in diagnosed)
        text = (f"Torques: the simulated motors clip at the effort limits, so no applied torque exceeds them "
                f"(largest {max((r.max_torque_ratio for r in landed), default=math.nan):.3f} of the limit). The "
                f"controller's command before clipping exceeded a limit by more than "
                f"{100 * SATURATION_TOLERANCE:g} % in {len(saturated)} of {len(landed)} throws (largest "
                f"{max((r.max_commanded_torque_ratio for r in landed), default=math.nan):.2f}× the limit)")
        if diagnosed:
            joints = sorted({j for d in diagnosed for j in d["joints_over"]}, key=lambda j: int(j[1:]))
            text += (f", at {', '.join(joints)}; in {at_changes} of them only at a change of the physics step "
                     f"(into or out of the release window's fine steps); away from those, the largest command is "
                     f"{max(max(d['max_ratio_away_from_step_changes']) for d in diagnosed):.3f}× the limit. "
                     f"The steps there (the one before → the one taken, ms): " + ", ".join(sorted(
                         {f"{1e3 * a:.3g} → {1e3 * b:.3g}" for d in diagnosed for a, b in d["steps_over"]}))
                     + "; the shortest step taken there "
                     f"{1e3 * min(b for d in diagnosed for _, b in d['steps_over']):.3g} ms")
        lines.append(text + f". Largest joint speed {max((r.max_speed_ratio for r in landed), default=math.nan):.3f}"
                            f" of the limit.\n")
        if bad:
            lines += [f"Throws that miss by more than {RMS_BOUND_CM:g} cm, re-contact, exceed a limit or fail "
                      f"({len(bad)}):\n", *(describe(r) for r in bad), ""]
        if refused:
            lines += [f"Refused by the planner ({len(refused)}):\n", *(
                f"- {describe(r)[2:]}" for r in refused), ""]
    table = markdown_table(["arm", "planned", "landed", "RMS XY [cm]", "worst XY [cm]",
                            "limit/torque violations (applied)", "throws with a torque command over a limit",
                            "re-contacts", "simulator errors",
                            f"RMS ≤ {RMS_BOUND_CM:g} cm, 0, 0"], summary)
    lines.insert(1, table + "\n")
    json_path, md_path = write_results("arm_sim_grid", args.quick, results, "\n".join(lines))
    print("\n".join(lines))
    print(f"wrote {json_path} and {md_path}")


if __name__ == "__main__":
    main()
