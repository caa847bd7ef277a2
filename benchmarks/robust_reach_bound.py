"""How far a throw robust to the release instant can reach at all: relaxed reach problems, multi-start.

    python benchmarks/robust_reach_bound.py                 # iiwa 7, z = 0, -45 deg, 40 starts each
    python benchmarks/robust_reach_bound.py --robot iiwa7 panda --starts 20 --quick

A plan robust to the release instant holds the landing's first-order sensitivity to it at zero,
``dL/dδ = ∂L/∂v · (a − g) = 0`` (:mod:`tossopt.planning.timing`): the hand's acceleration at
release, ``a = J q̈ + J̇ q̇``, must cancel its centripetal part across the throw and put the rest
along the ball's arrival velocity. How much of the plain reach that costs is a property of the
arm's acceleration limits, whatever the stroke. Each bound here is the reach problem of the
release state alone — the farthest target at the height and exact approach angle, from a
release configuration ``q``, joint velocity ``q̇`` and acceleration ``q̈`` within their limits (and
the joint ranges, the ball at least 0.15 m above the base plane) — with none of the stroke's
constraints (windup and stop within the ranges, the ramps' jerk, the clean release, collisions,
torques, the ±jitter window check), solved by IPOPT from ``--starts`` seeded random starts:

* ``plain``: no timing condition (the plain throw's relaxation, beside the planner's verified reach);
* ``push``: ``q̈ = push · q̇`` (the straight stroke accelerating along itself, what
  ``release_jitter`` plans today), ``|q̈|`` within :data:`~tossopt.planning.timing.PUSH_SHARE`
  of the limits;
* ``free 0.8`` and ``free 1.0``: any ``q̈`` within that share of the acceleration limits (a
  stroke of any shape through the release).

Relaxations of the planner's problem, so each is above what a plan can reach — up to the
searches being local (the best of many starts; the figures are the distances of release
states that exist). Writes ``benchmarks/results/robust_reach_bound[_quick].md`` and ``.json``.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from planner_common import environment, header, markdown_table, write_results  # noqa: E402

from tossopt.ballistics import GRAVITY  # noqa: E402
from tossopt.kinematics import frame_kinematics  # noqa: E402
from tossopt.planning.timing import PUSH_SHARE  # noqa: E402
from tossopt.robot import load_robot  # noqa: E402

MIN_HEIGHT = 0.15
"""The ball's lowest height at release [m], as the planner's ``ProblemSettings.min_height``."""
POSITION_MARGIN = 0.02
"""Kept from each end of every joint range [rad], as the planner's ``ProblemSettings.position_margin``."""
VARIANTS = (("plain", None), ("push", PUSH_SHARE), ("free 0.8", 0.8), ("free 1.0", 1.0))
"""Each bound's name and the share of the acceleration limits its ``q̈`` may use."""


def bound(robot_name: str, variant: str, share: float | None, height: float, angle: float, starts: int,
          seed: int) -> dict[str, Any]:
    """The farthest release state of one relaxed reach problem over ``starts`` seeded starts."""
    robot = load_robot(robot_name, "datasheet")
    kin, lim = frame_kinematics(robot.model, robot.object_frame), robot.limits
    n = kin.nq
    q, dq = ca.SX.sym("q", n), ca.SX.sym("dq", n)
    flight, distance = ca.SX.sym("flight"), ca.SX.sym("distance")
    if variant == "push":
        extra = ca.SX.sym("push")
        ddq = extra * dq
    else:
        extra = ca.SX.sym("ddq", n)
        ddq = extra
    position, jacobian = kin.position(q), kin.jacobian(q)
    velocity = jacobian @ dq
    acceleration = jacobian @ ddq + kin.centripetal(q, dq)
    gravity = ca.DM([0.0, 0.0, -GRAVITY])
    landing = position + velocity * flight + 0.5 * gravity * flight**2 - ca.vertcat(distance, 0.0, height)
    horizontal = ca.sqrt(velocity[0] ** 2 + velocity[1] ** 2 + 1e-12)
    vz_land = velocity[2] - GRAVITY * flight
    groups = [(landing, 0.0, 0.0), (vz_land - math.tan(angle) * horizontal, 0.0, 0.0),
              (position[2] - MIN_HEIGHT, 0.0, math.inf)]
    if variant != "plain":
        drift = acceleration[0:2] * (-vz_land) + velocity[0:2] * (acceleration[2] + GRAVITY)
        groups.append((drift / GRAVITY, 0.0, 0.0))
    if variant == "push":
        groups.append((ddq / (share * lim.acceleration), -1.0, 1.0))
    g = ca.vertcat(*[expr for expr, _, _ in groups])
    lbg = np.concatenate([np.full(expr.numel(), lo) for expr, lo, _ in groups])
    ubg = np.concatenate([np.full(expr.numel(), hi) for expr, _, hi in groups])
    x = ca.vertcat(q, dq, extra, flight, distance)
    solver = ca.nlpsol("bound", "ipopt", {"x": x, "f": -distance, "g": g},
                       {"ipopt.print_level": 0, "print_time": False, "ipopt.max_iter": 500})
    if variant == "push":
        extra_low, extra_high = np.array([-100.0]), np.array([100.0])
    else:
        limit = (share or 0.0) * lim.acceleration
        extra_low, extra_high = -limit, limit
    low, high = lim.position_lower + POSITION_MARGIN, lim.position_upper - POSITION_MARGIN
    lbx = np.concatenate([low, -lim.velocity, extra_low, [0.05, 0.0]])
    ubx = np.concatenate([high, lim.velocity, extra_high, [5.0, 50.0]])
    rng = np.random.default_rng(seed)
    best, solved, began = 0.0, 0, time.perf_counter()
    for _ in range(starts):
        x0 = np.concatenate([rng.uniform(low, high), 0.5 * rng.uniform(-1.0, 1.0, n) * lim.velocity,
                             np.zeros(extra_low.size), [0.5, 1.0]])
        result = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
        if solver.stats()["return_status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level"):
            solved += 1
            best = max(best, float(result["x"][-1]))
    return {"robot": robot_name, "variant": variant, "share": share, "height": height, "angle_deg": math.degrees(angle),
            "starts": starts, "solved": solved, "distance": best, "time_s": time.perf_counter() - began}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", nargs="+", default=["iiwa7"], help="shipped arms (default iiwa7)")
    parser.add_argument("--height", type=float, default=0.0, help="target height [m] (default 0)")
    parser.add_argument("--angle-deg", type=float, default=-45.0, help="exact approach angle (default -45)")
    parser.add_argument("--starts", type=int, default=40, help="random starts per bound (default 40)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--quick", action="store_true", help="write the _quick results files")
    args = parser.parse_args()
    env = environment()
    rows = []
    for robot in args.robot:
        for variant, share in VARIANTS:
            row = bound(robot, variant, share, args.height, math.radians(args.angle_deg), args.starts, args.seed)
            print(f"{robot} {variant}: {row['distance']:.2f} m ({row['solved']}/{row['starts']} solved, "
                  f"{row['time_s']:.0f} s)", flush=True)
            rows.append(row)
    table = []
    for row in rows:
        plain = next(r["distance"] for r in rows if r["robot"] == row["robot"] and r["variant"] == "plain")
        table.append([row["robot"], row["variant"], "—" if row["share"] is None else f"{row['share']:g}",
                      f"{row['distance']:.2f}", f"{100 * row['distance'] / plain:.0f}" if plain else "—",
                      f"{row['solved']}/{row['starts']}"])
    command = "python benchmarks/robust_reach_bound.py " + " ".join(sys.argv[1:])
    lines = [header("How far a throw robust to the release instant can reach: relaxed bounds", command.strip(), env),
             f"Target height {args.height:+.2f} m, exact approach {args.angle_deg:.0f}°, datasheet limits. Each "
             "row is the farthest release state IPOPT found from the random starts of a relaxation of the "
             "planner's problem (the release alone: no stroke, clean-release, collision, torque or jitter-window "
             "constraints; see the script's docstring), so a plan reaches less. `push`: the joints accelerate "
             "along their velocity (what `release_jitter` plans); `free`: any joint acceleration within that "
             "share of the limits (a stroke of any shape).", "",
             markdown_table(["robot", "bound", "share of acceleration limits", "distance [m]", "of plain [%]",
                             "starts solved"], table)]
    json_path, md_path = write_results("robust_reach_bound", args.quick, {"environment": env, "rows": rows},
                                       "\n".join(lines))
    print(f"wrote {md_path} and {json_path}")


if __name__ == "__main__":
    main()
