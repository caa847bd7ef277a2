"""Issue 2, accuracy: every returned plan lands within 1 mm and meets an exact angle within 0.1°.

Random targets (0.6–3 m from the base axis, any heading, heights −0.5..0.5 m, exact approach
angles −30°..−60°) go through ``tossopt.plan``. Each returned plan is re-checked here,
independently of ``plan.checks``:

* release state from ``plan.release`` and, separately, re-read from the trajectory at
  ``plan.release.time``;
* ball position and velocity with numeric Pinocchio, both ``plan.robot.object_state`` and a
  direct ``pinocchio.getFrameVelocity`` (LOCAL_WORLD_ALIGNED) on a fresh ``Data``;
* landing with the closed-form descending crossing (``tossopt.ballistics.descending_crossing``).

The worst landing and angle errors over all of these are reported, with the count of targets
declared infeasible.

    python benchmarks/planner_accuracy.py --quick      # 20 targets, < 60 s
    python benchmarks/planner_accuracy.py              # 400 targets, 2 processes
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
    random_targets,
    run_jobs,
    write_results,
)

LANDING_LIMIT = 1e-3  # m
ANGLE_LIMIT = 0.1  # deg


def _pin_state(robot, q, dq):
    import pinocchio as pin
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, np.asarray(q, float), np.asarray(dq, float))
    pin.updateFramePlacements(robot.model, data)
    fid = robot.model.getFrameId(robot.object_frame)
    v = pin.getFrameVelocity(robot.model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    return data.oMf[fid].translation.copy(), np.array(v.linear)


def evaluate(job: tuple[int, list[float], float]) -> dict:
    import tossopt
    from tossopt.ballistics import descending_crossing

    index, target, angle_deg = job
    target_arr = np.array(target)
    t0 = time.perf_counter()
    try:
        plan = tossopt.plan(target_arr, math.radians(angle_deg))
    except tossopt.InfeasibleThrow as exc:
        return {"index": index, "target": target, "angle_deg": angle_deg, "found": False,
                "time": time.perf_counter() - t0, "reason": exc.reason,
                "max_distance": exc.max_distance}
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
        "index": index, "target": target, "angle_deg": angle_deg, "found": True, "time": elapsed,
        "landing_error": landing_err, "angle_error_deg": angle_err, "per_method": worst,
        "never_crosses": never,
        "release_state_error": float(max(np.max(np.abs(q_t - plan.release.q)),
                                         np.max(np.abs(dq_t - plan.release.dq)))),
        "reported_position_diff": float(np.linalg.norm(p_rel - plan.release.position)),
        "reported_velocity_diff": float(np.linalg.norm(v_rel - plan.release.velocity)),
        "reported_landing_diff": float(np.linalg.norm(plan.landing - target_arr)),
        "plan_checks_landing_error": plan.checks.landing_error,
        "starts_tried": plan.solver.starts_tried,
        "max_speed_ratio": plan.checks.max_speed_ratio,
        "max_torque_ratio": plan.checks.max_torque_ratio,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="20 targets, one process (CI)")
    parser.add_argument("-n", type=int, default=None, help="number of targets (default 400, quick 20)")
    parser.add_argument("--seed", type=int, default=2)
    parser.add_argument("--workers", type=int, default=None, help="processes (default 2, quick 1)")
    args = parser.parse_args()
    n = args.n or (20 if args.quick else 400)
    workers = args.workers or (1 if args.quick else 2)
    env = environment()
    rng = np.random.default_rng(args.seed)
    targets = random_targets(rng, n, (0.6, 3.0), (-0.5, 0.5))
    angles = rng.uniform(-60.0, -30.0, n)
    jobs = [(i, targets[i].tolist(), float(angles[i])) for i in range(n)]
    print(f"planner accuracy: {n} targets, {workers} process(es)", flush=True)
    start = time.perf_counter()
    progress = Progress(n, "accuracy")
    results = run_jobs(evaluate, jobs, workers, progress)
    wall = time.perf_counter() - start
    results.sort(key=lambda r: r["index"])
    found = [r for r in results if r["found"]]
    missed = [r for r in results if not r["found"]]
    max_le = max((r["landing_error"] for r in found), default=math.nan)
    max_ae = max((r["angle_error_deg"] for r in found), default=math.nan)
    never = [r for r in found if r["never_crosses"]]
    ok = bool(found) and max_le <= LANDING_LIMIT and max_ae <= ANGLE_LIMIT and not never

    rows = [
        ["targets", n, ""],
        ["plans returned", len(found), ""],
        ["declared infeasible", len(missed), ""],
        ["max landing error [mm]", max_le * 1e3, f"≤ {LANDING_LIMIT * 1e3:g} mm"],
        ["median landing error [mm]", percentile([r["landing_error"] for r in found], 50) * 1e3, ""],
        ["max approach-angle error [°]", max_ae, f"≤ {ANGLE_LIMIT:g}°"],
        ["median approach-angle error [°]", percentile([r["angle_error_deg"] for r in found], 50), ""],
        ["plans whose ball never comes down through the target height", len(never), "0"],
        ["max trajectory-vs-release state error", max((r["release_state_error"] for r in found),
                                                     default=math.nan), ""],
        ["max ‖object_state − plan.release.position‖ [m]",
         max((r["reported_position_diff"] for r in found), default=math.nan), ""],
        ["max ‖object_state − plan.release.velocity‖ [m/s]",
         max((r["reported_velocity_diff"] for r in found), default=math.nan), ""],
        ["max ‖plan.landing − target‖ [mm]",
         max((r["reported_landing_diff"] for r in found), default=math.nan) * 1e3, ""],
        ["requirement met", "yes" if ok else "NO", ""],
    ]
    table = markdown_table(["quantity", "value", "requirement"], rows)
    by_dist = []
    edges = [0.6, 1.2, 1.8, 2.4, 3.0]
    for lo, hi in zip(edges[:-1], edges[1:]):
        group = [r for r in results if lo <= math.hypot(*r["target"][:2]) < hi]
        by_dist.append([f"{lo:.1f}–{hi:.1f}", len(group), sum(r["found"] for r in group),
                        max((r["landing_error"] * 1e3 for r in group if r["found"]), default=math.nan),
                        max((r["angle_error_deg"] for r in group if r["found"]), default=math.nan)])
    dist_table = markdown_table(["distance [m]", "targets", "plans", "max landing err [mm]",
                                 "max angle err [°]"], by_dist)
    miss_rows = [[r["index"], "(" + ", ".join(f"{v:.3f}" for v in r["target"]) + ")",
                  f"{math.hypot(*r['target'][:2]):.2f}", f"{r['angle_deg']:.1f}",
                  "–" if r["max_distance"] is None else f"{r['max_distance']:.2f}", r["reason"]]
                 for r in missed]
    command = "python benchmarks/planner_accuracy.py" + (" --quick" if args.quick else "")
    md = header("Planner accuracy (issue 2)", command, env)
    md += (f"\n{n} random targets (seed {args.seed}): 0.6–3 m from the base axis, any heading, "
           "height −0.5..0.5 m, exact approach angle uniform in −60°..−30°; iiwa7, datasheet "
           "limits, free stroke. Each returned plan re-checked with numeric Pinocchio "
           "(object_state at plan.release and at the trajectory's release instant, and "
           "getFrameVelocity) and the closed-form descending crossing; the worst of these is "
           f"reported. Wall time {wall:.0f} s with {workers} process(es).\n\n")
    md += table + "\n\n" + dist_table + "\n"
    if miss_rows:
        md += "\nDeclared infeasible (the planner's own reason):\n\n" + markdown_table(
            ["#", "target [m]", "dist [m]", "angle [°]", "reported max reach [m]", "reason"],
            miss_rows) + "\n"
    print()
    print(md)
    data = {"benchmark": "planner_accuracy", "quick": args.quick, "seed": args.seed, "n": n,
            "workers": workers, "wall_time": wall, "environment": env,
            "summary": {"plans": len(found), "infeasible": len(missed),
                        "max_landing_error_m": max_le, "max_angle_error_deg": max_ae,
                        "never_crosses": len(never), "requirement_met": ok},
            "results": results}
    paths = write_results("planner_accuracy", args.quick, data, md)
    print("wrote", *paths)


if __name__ == "__main__":
    main()
