"""Part 3 of ``benchmarks/seed_drake.py``: tossopt's throws after the ball leaves the fingers, in MuJoCo and Drake.

Each target's tossopt plan (seed limits) is thrown in MuJoCo and in tossopt's Drake cell, and the
ball's way out of the hand after it separates from the fingers is replayed in the Drake cell's
geometry (:func:`tossopt.drake.exit.exit_report`): how far the fingers had opened, the ball's
velocity in the grasp frame, its closest approach to a finger and the body it touched again. The
Drake cell runs with its opening profile from the ball's surface (``DrakeSettings()``) and, as it
was before, from the pressed fingers (``opening_start="fingers"``).
"""

from __future__ import annotations

import functools
import math
from dataclasses import asdict
from typing import Any

import numpy as np

RUNS = {
    "mujoco": "MuJoCo",
    "drake:fingers": "Drake, opening from the pressed fingers (the cell before)",
    "drake:surface": "Drake, opening from the ball's surface (the cell now)",
}


@functools.lru_cache(maxsize=1)
def _cell() -> Any:
    from tossopt import load_robot
    from tossopt.drake import build_cell

    return build_cell(load_robot("iiwa7", "seed"))


def exit_job(job: tuple[int, tuple[float, ...], tuple[str, ...]]) -> list[dict[str, Any]]:
    """One target: tossopt's plan thrown in each of ``runs`` (keys of :data:`RUNS`), with its exit report."""
    from tossopt.drake import DrakeSettings
    from tossopt.drake.exit import exit_report
    from tossopt.errors import TossoptError
    from tossopt.eval.grids import SEED_APPROACH
    from tossopt.eval.metrics import RECONTACT
    from tossopt.eval.run import make_throw
    from tossopt.sim import simulate

    index, target, runs = job
    try:
        plan = make_throw("tossopt", np.array(target), SEED_APPROACH, "iiwa7", "seed")
    except TossoptError:
        return []
    records = []
    check_at = _check_minimum_at(plan)
    for run in runs:
        if run == "mujoco":
            result = simulate(plan)
        else:
            result = simulate(plan, engine="drake", engine_options=DrakeSettings(opening_start=run.split(":")[1]))
        report = exit_report(plan, result, _cell())
        after = float(result.free_flight_time - result.separation_time)
        k_open = min(int(np.searchsorted(result.joint_times, result.open_command_time - 1e-9)),
                     len(result.joint_times) - 1)
        press = plan.robot.ball.radius - float(np.mean(result.finger_positions[k_open]))
        records.append({"index": index, "target": list(target), "distance": math.hypot(target[0], target[1]),
                        "run": run, "landed": bool(result.landed), "xy_error": float(result.xy_error),
                        "contact_after_separation": after, "recontact": bool(result.landed and after > RECONTACT),
                        "release_speed": float(np.linalg.norm(plan.release.velocity)), "check_minimum_at": check_at,
                        "press_at_open": press,
                        **asdict(report)})
    return records


def _check_minimum_at(plan: Any) -> float:
    """When after release [s] the planner's exit check (:func:`tossopt.checks.release.release_exit_margin`)
    finds its least margin, on the check's own samples."""
    from tossopt.checks.limits import CHECK_STEP
    from tossopt.checks.release import EXIT_WINDOW, exit_gaps

    trajectory = plan.trajectory
    after = np.arange(CHECK_STEP, EXIT_WINDOW, CHECK_STEP)
    s = trajectory.sample_path(trajectory.release_time + after)[0]
    margins = exit_gaps(plan.robot)(np.stack([s, after], axis=1), shared=(
        trajectory.q_pre, trajectory.stroke, plan.release.position, plan.release.velocity))
    return float(after[int(np.argmin(np.asarray(margins).ravel()))])


def rms(values: list[float]) -> float:
    return float(np.sqrt(np.mean(np.square(values)))) if values else math.nan


def summary_rows(records: list[dict[str, Any]],
                 part1: list[dict[str, Any]]) -> tuple[list[dict[str, Any]], list[list[Any]]]:
    """One row per run over every target it threw; the cell now's over all targets from part 1's records."""
    entries, rows = [], []
    for run, label in RUNS.items():
        if run == "drake:surface":
            mine = [{"distance": r["distance"], "xy_error": r["xy_error"], "recontact": r["recontact"],
                     "landed": r["landed"]} for r in part1]
        else:
            mine = [r for r in records if r["run"] == run]
        landed = [r for r in mine if r["landed"]]
        far = [r["xy_error"] for r in landed if r["distance"] > 3.0 + 1e-9]
        clean = [r["xy_error"] for r in landed if not r["recontact"]]
        entry = {"run": run, "throws": len(mine), "landed": len(landed),
                 "recontacts": sum(r["recontact"] for r in landed), "rms_xy_m": rms([r["xy_error"] for r in landed]),
                 "far_rms_xy_m": rms(far), "clean_rms_xy_m": rms(clean),
                 "worst_xy_m": max((r["xy_error"] for r in landed), default=math.nan)}
        if run != "drake:surface":
            entry["median_press_um"] = 1e6 * float(np.median([r["press_at_open"] for r in landed]))
            entry["median_opening_later_um"] = 1e6 * float(np.median([r["finger_opening_later"] for r in landed]))
            entry["median_closest_finger_um"] = 1e6 * float(np.median([r["closest_finger"] for r in landed]))
        entries.append(entry)
        rows.append([label, entry["landed"], entry["recontacts"], f"{100 * entry['rms_xy_m']:.1f}",
                     f"{100 * entry['far_rms_xy_m']:.1f}", f"{100 * entry['clean_rms_xy_m']:.2f}",
                     f"{100 * entry['worst_xy_m']:.1f}",
                     f"{entry['median_press_um']:.0f}" if "median_press_um" in entry else "—",
                     f"{entry['median_opening_later_um']:.0f}" if "median_opening_later_um" in entry else "—",
                     f"{entry['median_closest_finger_um']:.0f}" if "median_closest_finger_um" in entry else "—"])
    return entries, rows


SUMMARY_HEADERS = ["cell", "landed", "touch the robot again", "RMS XY [cm]", "> 3 m: RMS XY [cm]",
                   "without a second touch: RMS XY [cm]", "worst XY [cm]",
                   "fingers pressed into the ball at the open command, median [µm]",
                   "fingers' opening 5 ms after separation, median [µm]",
                   "closest to a finger from 2 ms on, median [µm]"]


def detail_rows(records: list[dict[str, Any]]) -> list[list[Any]]:
    """One row per target that touched the robot again in either Drake run, all three runs side by side."""
    by_target: dict[int, dict[str, dict[str, Any]]] = {}
    for r in records:
        by_target.setdefault(r["index"], {})[r["run"]] = r
    rows = []
    for index in sorted(by_target, key=lambda i: -by_target[i]["drake:fingers"]["xy_error"]
                        if "drake:fingers" in by_target[i] else 0.0):
        runs = by_target[index]
        if not any(runs[k]["recontact"] for k in ("drake:fingers", "drake:surface") if k in runs):
            continue
        mujoco, before, now = (runs.get(k) for k in RUNS)
        first = before or now
        if first is None or mujoco is None:
            continue
        v = first["relative_velocity"]

        def touch(r: dict[str, Any] | None) -> str:
            if r is None:
                return "—"
            if not r["recontact"]:
                return f"none, {100 * r['xy_error']:.1f}"
            return f"{r['touched'].removeprefix('wsg_')} +{1e3 * r['touched_at']:.1f} ms, {100 * r['xy_error']:.1f}"

        rows.append([
            "(" + ", ".join(f"{c:g}" for c in first["target"]) + ")", f"{first['distance']:.2f}",
            f"{first['release_speed']:.1f}", f"{1e6 * first['planned_gap_later']:.0f}",
            f"{first['planned_share']:.2f}",
            f"{1e6 * mujoco['closest_finger']:.0f}", f"{1e6 * mujoco['finger_opening_later']:.0f}",
            f"{1e6 * before['finger_opening_later']:.0f}" if before else "—",
            f"{1e6 * now['finger_opening_later']:.0f}" if now else "—",
            f"{1e3 * v[0]:+.0f} / {1e3 * v[2]:+.0f}",
            f"{1e3 * before['separation_delay']:+.1f}" if before else "—",
            f"{100 * mujoco['xy_error']:.1f}", touch(before), touch(now)])
    return rows


DETAIL_HEADERS = ["target [m]", "distance [m]", "release speed [m/s]", "plan: gap at +5 ms [µm]",
                  "plan: least gap / opening",
                  "MuJoCo: closest to a finger [µm]", "MuJoCo: opening at +5 ms [µm]",
                  "Drake before: opening at +5 ms [µm]", "Drake now: opening at +5 ms [µm]",
                  "Drake before: ball across / sideways at separation [mm/s]", "Drake before: separation − plan [ms]",
                  "MuJoCo: XY [cm]", "Drake before: touches, XY [cm]", "Drake now: touches, XY [cm]"]


def plan_sentence(records: list[dict[str, Any]]) -> str:
    """The plans' own way out (the planner's exit check's model): how close to a finger, over all and the touched."""
    plans = {r["index"]: r for r in records if r["run"] == "mujoco"}
    touched = {r["index"] for r in records if r["run"].startswith("drake") and r["recontact"]}
    shares = np.array([r["planned_share"] for r in plans.values()])
    mine = np.array([plans[i]["planned_share"] for i in touched if i in plans])
    margins = np.array([r["exit_margin"] for r in plans.values()])
    first = np.array([r["check_minimum_at"] for r in plans.values()])
    text = (f"On the plans' own way out (free flight from the planned release, the fingers opening from the "
            f"ball's surface: the planner's exit check's model, here in Drake's geometry) the ball's least gap "
            f"to a finger is {np.median(shares):.2f} of the fingers' opening (median over {len(plans)} plans; "
            f"least {shares.min():.2f}, {int(np.sum(shares < 0.5))} under 0.5)")
    if mine.size:
        text += (f"; over the {mine.size} that touched again in a Drake run, median {np.median(mine):.2f}, "
                 f"largest {mine.max():.2f}")
    return (text + f". The planner's reported exit margin (`plan.checks.release_exit_margin`) is "
            f"{1e6 * np.median(margins):.1f} µm (median; {1e6 * margins.min():.1f} to {1e6 * margins.max():.1f} µm); "
            f"for {int(np.sum(first <= first.min() + 1e-9))} of the {len(plans)} plans its least value falls on the "
            f"check's first sample, {1e3 * first.min():g} ms after release, where the gap and the gap asked for "
            "are both near zero.")
