"""Accuracy: every returned plan lands within 1 mm and meets its exact approach angle within 0.1°.

Random requests (seeded) over the domain users ask for, cycling through every robot (iiwa7,
iiwa14), limits profile (datasheet, seed) and stroke (free, seed): horizontal distance uniform
from 0.4 m to 3.3 m (datasheet limits) or 6 m (seed limits), any heading, height uniform in
±1 m (datasheet) or ±4 m (seed), an exact approach angle uniform in −80°..−15°. Each goes through
``tossopt.plan``. Each returned plan is re-checked here, independently of ``plan.checks``:

* release state from ``plan.release`` and, separately, re-read from the trajectory at
  ``plan.release.time``;
* ball position and velocity with numeric Pinocchio, both ``plan.robot.object_state`` and a
  direct ``pinocchio.getFrameVelocity`` (LOCAL_WORLD_ALIGNED) on a fresh ``Data``;
* landing with the closed-form descending crossing (``tossopt.ballistics.descending_crossing``).

The worst landing and angle errors over all of these are reported, per approach angle, distance
and (robot, limits, stroke), with the requests refused.

    python benchmarks/planner_accuracy.py --quick      # 24 requests, < 1 min
    python benchmarks/planner_accuracy.py              # 400 requests, 2 processes (about 10 min)
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from planner_common import (  # noqa: E402
    Progress,
    environment,
    header,
    markdown_table,
    percentile,
    run_jobs,
    write_results,
)

LANDING_LIMIT = 1e-3  # m
ANGLE_LIMIT = 0.1  # deg
CONFIGS = tuple((robot, limits, stroke) for robot in ("iiwa7", "iiwa14") for limits in ("datasheet", "seed")
                for stroke in ("free", "seed"))
REACH = {"datasheet": 3.3, "seed": 6.0}
"""Largest horizontal distance [m] drawn under each limits profile."""
HEIGHT = {"datasheet": 1.0, "seed": 4.0}
"""Largest |height| [m] drawn under each limits profile."""
NEAREST = 0.4
ANGLE_DEG = (-80.0, -15.0)
ANGLE_BINS = (-80.0, -65.0, -50.0, -35.0, -15.0)
DISTANCE_BINS = (0.4, 1.2, 2.0, 2.8, 3.3, 4.5, 6.0)


def requests(n: int, seed: int) -> list[tuple]:
    """``n`` jobs ``(index, robot, limits, stroke, target, angle_deg)``, cycling through :data:`CONFIGS`."""
    rng = np.random.default_rng(seed)
    jobs = []
    for i in range(n):
        robot, limits, stroke = CONFIGS[i % len(CONFIGS)]
        distance, heading = rng.uniform(NEAREST, REACH[limits]), rng.uniform(-math.pi, math.pi)
        target = [distance * math.cos(heading), distance * math.sin(heading),
                  rng.uniform(-HEIGHT[limits], HEIGHT[limits])]
        jobs.append((i, robot, limits, stroke, target, float(rng.uniform(*ANGLE_DEG))))
    return jobs


def _pin_state(robot, q, dq):
    import pinocchio as pin
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, np.asarray(q, float), np.asarray(dq, float))
    pin.updateFramePlacements(robot.model, data)
    fid = robot.model.getFrameId(robot.object_frame)
    v = pin.getFrameVelocity(robot.model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    return data.oMf[fid].translation.copy(), np.array(v.linear)


def evaluate(job: tuple) -> dict:
    import tossopt
    from tossopt.ballistics import descending_crossing

    index, robot, limits, stroke, target, angle_deg = job
    target_arr = np.array(target)
    base = {"index": index, "robot": robot, "limits": limits, "stroke": stroke, "target": target,
            "angle_deg": angle_deg, "distance": math.hypot(target[0], target[1])}
    t0 = time.perf_counter()
    try:
        plan = tossopt.plan(target_arr, math.radians(angle_deg), robot=robot, limits=limits, stroke=stroke)
    except tossopt.InfeasibleThrow as exc:
        return {**base, "found": False, "time": time.perf_counter() - t0, "reason": exc.reason,
                "budget_spent": bool(exc.budget_spent), "max_distance": exc.max_distance}
    elapsed = time.perf_counter() - t0
    q_t, dq_t, _ = plan.trajectory.at(plan.release.time)
    states = {
        "object_state(release)": plan.robot.object_state(plan.release.q, plan.release.dq),
        "object_state(trajectory)": plan.robot.object_state(q_t, dq_t),
        "frame_velocity(release)": _pin_state(plan.robot, plan.release.q, plan.release.dq),
    }
    landing_err, angle_err, worst = 0.0, 0.0, {}
    never = []
    for name, (p, v) in states.items():
        crossing = descending_crossing(p, v, float(target_arr[2]))
        if crossing is None:
            never.append(name)
            continue
        le = float(np.linalg.norm(crossing.position - target_arr))
        ae = abs(math.degrees(crossing.approach_angle) - angle_deg)
        worst[name] = (le, ae)
        landing_err, angle_err = max(landing_err, le), max(angle_err, ae)
    p_rel, v_rel = states["object_state(release)"]
    return {
        **base, "found": True, "time": elapsed,
        "landing_error": landing_err, "angle_error_deg": angle_err, "per_method": worst,
        "never_crosses": never,
        "release_state_error": float(max(np.max(np.abs(q_t - plan.release.q)),
                                         np.max(np.abs(dq_t - plan.release.dq)))),
        "reported_position_diff": float(np.linalg.norm(p_rel - plan.release.position)),
        "reported_velocity_diff": float(np.linalg.norm(v_rel - plan.release.velocity)),
        "reported_landing_diff": float(np.linalg.norm(plan.landing - target_arr)),
        "plan_checks_landing_error": plan.checks.landing_error,
        "starts_tried": plan.solver.starts_tried, "start": plan.solver.start,
        "max_speed_ratio": plan.checks.max_speed_ratio,
        "max_torque_ratio": plan.checks.max_torque_ratio,
    }


def worst(group: list[dict], key: str, scale: float = 1.0) -> float:
    return max((r[key] * scale for r in group if r["found"]), default=math.nan)


def breakdown(results: list[dict], bins: tuple[float, ...], value) -> list[list]:  # noqa: ANN001
    """Rows of requests, plans, refusals and the worst errors per bin of ``value(result)``."""
    rows = []
    for k, (lo, hi) in enumerate(zip(bins[:-1], bins[1:])):
        last = k == len(bins) - 2
        group = [r for r in results if lo <= value(r) < hi or (last and value(r) == hi)]
        rows.append([f"{lo:g}–{hi:g}", len(group), sum(r["found"] for r in group),
                     worst(group, "landing_error", 1e3), worst(group, "angle_error_deg")])
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="24 requests (3 per robot, limits and stroke)")
    parser.add_argument("-n", type=int, default=None, help="number of requests (default 400, quick 24)")
    parser.add_argument("--seed", type=int, default=2)
    parser.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    args = parser.parse_args()
    n = args.n or (24 if args.quick else 400)
    env = environment()
    jobs = requests(n, args.seed)
    print(f"planner accuracy: {n} requests, {args.workers} process(es)", flush=True)
    start = time.perf_counter()
    results = run_jobs(evaluate, jobs, args.workers, Progress(n, "accuracy"))
    wall = time.perf_counter() - start
    results.sort(key=lambda r: r["index"])
    found = [r for r in results if r["found"]]
    missed = [r for r in results if not r["found"]]
    max_le = worst(results, "landing_error")
    max_ae = worst(results, "angle_error_deg")
    never = [r for r in found if r["never_crosses"]]
    ok = bool(found) and max_le <= LANDING_LIMIT and max_ae <= ANGLE_LIMIT and not never

    rows = [
        ["requests", n, ""],
        ["plans returned", len(found), ""],
        ["refused (InfeasibleThrow)", len(missed), ""],
        ["max landing error [mm]", max_le * 1e3, f"≤ {LANDING_LIMIT * 1e3:g} mm"],
        ["median landing error [mm]", percentile([r["landing_error"] for r in found], 50) * 1e3, ""],
        ["max approach-angle error [°]", max_ae, f"≤ {ANGLE_LIMIT:g}°"],
        ["median approach-angle error [°]", percentile([r["angle_error_deg"] for r in found], 50), ""],
        ["plans whose ball never comes down through the target height", len(never), "0"],
        ["max trajectory-vs-release state error", worst(results, "release_state_error"), ""],
        ["max ‖object_state − plan.release.position‖ [m]", worst(results, "reported_position_diff"), ""],
        ["max ‖object_state − plan.release.velocity‖ [m/s]", worst(results, "reported_velocity_diff"), ""],
        ["max ‖plan.landing − target‖ [mm]", worst(results, "reported_landing_diff", 1e3), ""],
        ["requirement met", "yes" if ok else "NO", ""],
    ]
    columns = ["requests", "plans", "max landing err [mm]", "max angle err [°]"]
    by_angle = breakdown(results, ANGLE_BINS, lambda r: r["angle_deg"])
    by_distance = breakdown(results, DISTANCE_BINS, lambda r: r["distance"])
    by_config = []
    for config in CONFIGS:
        group = [r for r in results if (r["robot"], r["limits"], r["stroke"]) == config]
        by_config.append(["/".join(config), len(group), sum(r["found"] for r in group),
                          worst(group, "landing_error", 1e3), worst(group, "angle_error_deg")])
    miss_rows = [[r["index"], f"{r['robot']}/{r['limits']}/{r['stroke']}",
                  "(" + ", ".join(f"{v:.3f}" for v in r["target"]) + ")", f"{r['distance']:.2f}",
                  f"{r['angle_deg']:.1f}", "–" if r["max_distance"] is None else f"{r['max_distance']:.2f}",
                  r["reason"] + (" (budget spent)" if r["budget_spent"] else ""), f"{r['time']:.2f}"]
                 for r in missed]
    command = "python benchmarks/planner_accuracy.py" + (" --quick" if args.quick else "")
    md = header("Planner accuracy", command, env)
    md += (f"\n{n} random requests (seed {args.seed}), cycling through iiwa7 and iiwa14, datasheet and seed "
           "limits, free and seed strokes: 0.4 m to 3.3 m (datasheet) or 6 m (seed) from the base axis, any "
           "heading, height ±1 m (datasheet) or ±4 m (seed), exact approach angle uniform in −80°..−15°, through "
           "`tossopt.plan`. Each returned plan re-checked with numeric Pinocchio (object_state at plan.release "
           "and at the trajectory's release instant, and getFrameVelocity) and the closed-form descending "
           f"crossing; the worst of these is reported. Wall time {wall:.0f} s with {args.workers} process(es).\n\n")
    md += markdown_table(["quantity", "value", "requirement"], rows) + "\n\n"
    md += "By approach angle:\n\n" + markdown_table(["approach [°]", *columns], by_angle) + "\n\n"
    md += "By distance:\n\n" + markdown_table(["distance [m]", *columns], by_distance) + "\n\n"
    md += "By robot, limits and stroke:\n\n" + markdown_table(["robot/limits/stroke", *columns], by_config) + "\n"
    if miss_rows:
        md += "\nRefused (the planner's own reason):\n\n" + markdown_table(
            ["#", "robot/limits/stroke", "target [m]", "distance [m]", "angle [°]", "reported max reach [m]",
             "reason", "time [s]"], miss_rows) + "\n"
    print()
    print(md)
    data = {"benchmark": "planner_accuracy", "quick": args.quick, "seed": args.seed, "n": n,
            "workers": args.workers, "wall_time": wall, "environment": env,
            "summary": {"plans": len(found), "refused": len(missed),
                        "max_landing_error_m": max_le, "max_angle_error_deg": max_ae,
                        "never_crosses": len(never), "requirement_met": ok},
            "results": results}
    paths = write_results("planner_accuracy", args.quick, data, md)
    print("wrote", *(p.name for p in paths))


if __name__ == "__main__":
    main()
