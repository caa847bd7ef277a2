"""How a simulated ball left the hand: its way out between the fingers, replayed in the Drake cell's geometry.

The ball "separates" (:class:`tossopt.sim.SimResult`'s ``separation_time``) at the first state in
which it touches no finger once they open; it is then still between them, with the fingers a
fraction of a millimetre open, and it must travel some centimetres (out past the fingertips or
sideways past the fingers' edges) before it is clear of the hand. :func:`exit_report` replays the
recorded states from the separation on in a Drake cell (the same URDF's boxes and cylinders as
MuJoCo's scene, so a MuJoCo throw can be replayed too) and reads Drake's signed distances of the
ball to each robot body: the closest it came to a finger, and the body it touched first, and when,
if it touched the robot again. Beside it, the plan's own way out in the same geometry: the ball on
its planned free flight from the planned release, the hand on the planned stroke and the fingers
opening from the ball's surface on the gripper's profile (what the planner's exit check assumes).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..ballistics import GRAVITY
from ..sim.gripper import GripperSettings, opening_profile
from ..sim.result import SimResult
from ..sim.settings import PlanLike
from .cell import DrakeCell
from .seed_throw import grasp_pose

EXIT_WINDOW = 0.04
"""How long after the separation [s] the ball's way out is replayed (it is clear of the hand by then)."""


@dataclass(frozen=True)
class ExitReport:
    """The ball's way out of the hand after it separated from the fingers.

    Attributes:
        separation_delay: separation minus the plan's release instant [s].
        finger_opening: (2,) the finger joints minus the ball's radius at the separation [m]
            (how far each inner face was from the undeformed ball's surface).
        finger_opening_later: the same, mean of the two, ``later`` seconds after the separation [m].
        later: [s].
        relative_velocity: (3,) the ball's velocity minus that of the grasp frame's point at the
            ball's centre, in the grasp frame (x across the fingers, y out of the palm) [m/s].
        closest_finger: the smallest signed distance [m] between the ball and a finger from
            ``skip`` after the separation on (negative: they touched).
        closest_at: when, after the separation [s].
        touched: the robot body the ball touched first after the separation (``""`` if none).
        touched_at: when, after the separation [s] (NaN if never).
        exit_margin: the planner's own exit check at release (``plan.checks.release_exit_margin``) [m],
            NaN for a plan without checks.
        planned_gap_later: on the plan's own way out, the ball's gap to the nearer finger
            ``later`` seconds after the planned release [m].
        planned_share: on the plan's own way out, the least gap to a finger over the fingers'
            opening, from ``skip`` to ``window`` after the planned release [-] (1: the ball keeps
            to the middle; 0: it grazes a finger).
    """

    separation_delay: float
    finger_opening: np.ndarray
    finger_opening_later: float
    later: float
    relative_velocity: np.ndarray
    closest_finger: float
    closest_at: float
    touched: str
    touched_at: float
    exit_margin: float
    planned_gap_later: float = math.nan
    planned_share: float = math.nan


def planned_exit(plan: PlanLike, cell: DrakeCell, after: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The plan's own way out at ``after`` (k,) [s] past the planned release, in the cell's geometry.

    Returns:
        The ball's gap to the nearer finger (k,) [m] and the fingers' opening (k,) [m] there.
    """
    robot, trajectory = plan.robot, plan.trajectory
    settings = GripperSettings.from_robot_facts(robot.gripper)
    p0, v0 = np.asarray(plan.release.position, float), np.asarray(plan.release.velocity, float)
    gravity = np.array([0.0, 0.0, -GRAVITY])
    radius = robot.ball.radius
    _, context = cell.new_context()
    finger_names = {cell.plant.get_body(b).name() for b in cell.finger_bodies}
    gaps, openings = [], []
    for dt in after:
        t = min(float(plan.release.time) + float(dt), trajectory.duration)
        q = trajectory.at(t)[0]
        opening = opening_profile(float(dt), radius, settings)[0]
        cell.pose(context, q, np.full(2, opening), p0 + v0 * dt + 0.5 * gravity * dt**2)
        found = cell.ball_gaps(context)
        gaps.append(min((found[name] for name in finger_names if name in found), default=math.inf))
        openings.append(opening - radius)
    return np.array(gaps), np.array(openings)


def exit_report(plan: PlanLike, result: SimResult, cell: DrakeCell, *, later: float = 0.005,
                skip: float = 0.002, window: float = EXIT_WINDOW) -> ExitReport:
    """Replay ``result``'s states after the separation in ``cell`` and measure the ball's way out.

    Args:
        plan: the plan that was thrown. result: its simulation (either engine).
        cell: a Drake cell of the same robot (:func:`tossopt.drake.build_cell`).
        later: when to read the fingers' opening again after the separation [s].
        skip: the closest approach to a finger is read from this long after the separation on [s]
            (just after it the ball has only begun to leave the faces).
        window: how long after the separation to replay [s].
    """
    robot = plan.robot
    times = result.joint_times
    radius = robot.ball.radius
    checks = getattr(plan, "checks", None)
    margin = float(checks.release_exit_margin) if checks is not None else math.nan
    nan3 = np.full(3, math.nan)
    if not math.isfinite(result.separation_time):
        return ExitReport(math.nan, np.full(2, math.nan), math.nan, later, nan3, math.nan, math.nan, "",
                          math.nan, margin)
    k0 = int(np.searchsorted(times, result.separation_time - 1e-9))
    q, dq = result.joint_positions[k0], result.joint_velocities[k0]
    rotation, _ = grasp_pose(robot, q)
    frame_velocity = robot.object_state(q, dq)[1]
    relative = rotation.T @ (np.asarray(result.ball_velocities[k0]) - frame_velocity)
    k_later = min(int(np.searchsorted(times, result.separation_time + later - 1e-9)), len(times) - 1)
    _, context = cell.new_context()
    finger_names = {cell.plant.get_body(b).name() for b in cell.finger_bodies}
    closest, closest_at, touched, touched_at = math.inf, math.nan, "", math.nan
    for k in range(k0 + 1, len(times)):
        after = float(times[k] - times[k0])
        if after > window:
            break
        cell.pose(context, result.joint_positions[k], result.finger_positions[k], result.ball_positions[k])
        gaps = cell.ball_gaps(context)
        finger_gap = min((gaps[name] for name in finger_names if name in gaps), default=math.inf)
        if after >= skip - 1e-9 and finger_gap < closest:
            closest, closest_at = finger_gap, after
        if not touched and result.robot_contact[k]:
            touched, touched_at = min(gaps, key=gaps.__getitem__), after
    planned_times = np.concatenate([[later], np.arange(skip, window + 1e-9, 5e-4)])
    planned_gaps, openings = planned_exit(plan, cell, planned_times)
    return ExitReport(
        separation_delay=float(result.separation_time - result.planned_release_time),
        finger_opening=np.asarray(result.finger_positions[k0]) - radius,
        finger_opening_later=float(np.mean(result.finger_positions[k_later]) - radius),
        later=later, relative_velocity=relative, closest_finger=float(closest), closest_at=closest_at,
        touched=touched, touched_at=touched_at, exit_margin=margin, planned_gap_later=float(planned_gaps[0]),
        planned_share=float(np.min(planned_gaps[1:] / openings[1:])))

