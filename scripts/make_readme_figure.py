"""The README's picture: one planned throw, its simulation, and its joint speeds against the limits.

Plans the README's throw (1.8, 0.6, 0.0) m at -45 degrees on the iiwa 7 under datasheet limits,
simulates it in MuJoCo and draws two panels:

* left, the vertical plane through the base axis and the target: the arm (its joint origins
  and the ball centre, from Pinocchio) at rest before the stroke, at release and at rest after,
  the ball's path in the hand, the planned flight, the simulated ball, and the target;
* right, every joint's speed as a share of its limit over the stroke (the release a vertical line).

Usage: python scripts/make_readme_figure.py [OUT.png]   (default: docs/throw.png)
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

import tossopt
from tossopt.viz import motion_of

TARGET = (1.8, 0.6, 0.0)
APPROACH_DEG = -45.0
DEFAULT_OUT = Path(__file__).resolve().parent.parent / "docs" / "throw.png"


def arm_points(robot: tossopt.Robot, q: np.ndarray) -> np.ndarray:
    """(k, 3) points [m] of a stick figure of the arm: the base, each joint's origin, the ball centre."""
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, np.asarray(q, float))
    joints = [data.oMi[i].translation.copy() for i in range(1, robot.model.njoints)]
    return np.array([np.zeros(3), *joints, robot.object_placement(q).translation])


def in_plane(points: np.ndarray, heading: float) -> tuple[np.ndarray, np.ndarray]:
    """Points [m] seen from the side: (distance along ``heading`` from the base axis, height)."""
    points = np.atleast_2d(points)
    return points[:, 0] * math.cos(heading) + points[:, 1] * math.sin(heading), points[:, 2]


def from_above(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Points [m] seen from above: (x, y)."""
    points = np.atleast_2d(points)
    return points[:, 0], points[:, 1]


def draw(plan: tossopt.Plan, result: tossopt.sim.SimResult, out: Path) -> None:
    robot, heading, trajectory = plan.robot, plan.heading, plan.trajectory
    planned = motion_of(plan)
    held = planned.times <= planned.release_time
    flying = (result.times >= result.free_flight_time) & (result.ball_positions[:, 2] >= plan.target[2] - 0.02)
    figure = Figure(figsize=(13.0, 4.1), layout="constrained")
    FigureCanvasAgg(figure)
    side, top, speeds = figure.subplots(1, 3, width_ratios=(1.6, 1.0, 0.95))
    figure.suptitle(
        f"{robot.name} throw to ({', '.join(f'{c:g}' for c in plan.target)}) m, arriving at "
        f"{math.degrees(plan.approach_angle):.0f}°, {robot.limits.name} limits: planned, then "
        f"simulated in MuJoCo ({100 * result.xy_error:.1f} cm from the target)"
    )

    # The same throw from the side (in the vertical plane of the target's heading) and from above.
    poses = (
        (trajectory.q_pre, "0.72", "arm at rest before the stroke"),
        (plan.release.q, "C0", "arm at release"),
        (trajectory.q_post, "0.45", "arm at rest after"),
    )
    for ax, view in ((side, lambda p: in_plane(p, heading)), (top, from_above)):
        for q, colour, label in poses:
            ax.plot(
                *view(arm_points(robot, q)), "-o", color=colour, linewidth=3.0, markersize=3.5, label=label, zorder=3
            )
        ax.plot(*view(planned.ball_positions[held]), ":", color="C1", linewidth=1.6, label="ball in the hand")
        ax.plot(*view(planned.arc), "-", color="C1", linewidth=2.0, label="planned flight")
        ax.plot(
            *view(result.ball_positions[flying][::25]),
            "o",
            color="C3",
            markersize=3.0,
            label="simulated ball (MuJoCo)",
            zorder=4,
        )
        ax.plot(
            *view(plan.release.position),
            "o",
            color="C1",
            markersize=9,
            markerfacecolor="white",
            markeredgewidth=2,
            zorder=4,
        )
        ax.plot(*view(plan.target), "x", color="k", markersize=11, markeredgewidth=2.5, zorder=5, label="target")
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
    x, z = in_plane(plan.release.position, heading)
    side.annotate(
        f"release, {plan.release.speed:.2f} m/s",
        (x[0], z[0]),
        xytext=(8, -14),
        textcoords="offset points",
        fontsize="small",
    )
    side.axhline(0.0, color="0.3", linewidth=0.8)
    side.set_xlabel("distance along the target's heading [m]")
    side.set_ylabel("height [m]")
    side.set_title("from the side", fontsize="medium")
    top.plot(0.0, 0.0, "s", color="0.3", markersize=7)
    top.set_xlabel("x [m]")
    top.set_ylabel("y [m]")
    top.set_title("from above", fontsize="medium")

    figure.legend(*side.get_legend_handles_labels(), loc="outside lower left", ncol=4, fontsize="small", frameon=False)

    # Joint speeds as a share of their limits, over the stroke.
    stroke = planned.times <= trajectory.duration
    ratios = np.abs(planned.joint_velocities[stroke]) / robot.limits.velocity
    for j in range(ratios.shape[1]):
        speeds.plot(planned.times[stroke], 100 * ratios[:, j], label=f"A{j + 1}")
    speeds.axhline(100.0, color="k", linestyle="--", linewidth=1.0)
    speeds.text(planned.times[stroke][-1], 102.0, "joint speed limit", ha="right", fontsize="small")
    speeds.axvline(plan.release.time, color="C1", linewidth=1.0)
    speeds.text(plan.release.time, 104.0, "release ", color="C1", ha="right", fontsize="small")
    speeds.set_ylim(0.0, 112.0)
    speeds.set_xlabel("time [s]")
    speeds.set_ylabel("|joint speed| / limit [%]")
    speeds.set_title(f"joint speeds: at most {plan.checks.max_speed_ratio:.0%} of a limit", fontsize="medium")
    speeds.legend(fontsize="x-small", loc="center left", bbox_to_anchor=(1.0, 0.5))
    speeds.grid(alpha=0.3)

    out.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(out, dpi=100)


def main(argv: list[str]) -> int:
    out = Path(argv[0]) if argv else DEFAULT_OUT
    plan = tossopt.plan(TARGET, approach_angle=math.radians(APPROACH_DEG))
    result = tossopt.simulate(plan)
    draw(plan, result, out)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
