"""One of the seed's throws in its own Drake cell (:mod:`tossopt.drake.seed_cell`), measured as the seed measured it.

The seed's command (its ``benchmark.py``): a 1 s hold at the pre-throw pose (ten knots), then the
stroke as 30 evenly spaced knots of the constant-velocity interpolation from ``q_pre`` to
``q_post`` over τ, all through Drake's ``PiecewisePolynomial.CubicShapePreserving`` (so the
first stroke interval, τ/29, ramps up from rest). The throw starts with the ball held at the
pre-throw pose (the seed's pick-up and transit phases are left out; ``SeedCellOptions.ball_offset``
seats the ball where a pick-up could have left it). The seed's measurement,
from the ball's position logged at 1 kHz:

* landing: the last sample at which the ball is above the target's height;
* XY error: horizontal distance to the target, signed + for an overthrow (the seed's code kept
  the sign; its error also had the sample's height offset, under one sample's fall);
* angle error: the approach angle from the finite difference of that sample and the one before,
  minus the *planned* one (eq. 20 of the plan);
* φ error: the landing's heading from the base minus the target's.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..ballistics import seed_prediction
from ..baselines.seed_sim import SeedThrow
from ..robot import Robot
from .seed_cell import SeedCell, SeedCellOptions, build_seed_cell, planned_launch_angle

HOLD = 1.0
"""The seed's hold at the pre-throw pose before the stroke [s]."""
STROKE_KNOTS = 30
"""The seed's knots along the stroke (``num_samples=30, include_end=True``)."""


@dataclass(frozen=True)
class SeedDrakeResult:
    """One seed throw in the seed's Drake cell.

    Attributes:
        landed: a sample above and one below the target's height exist after the release.
        released: the release system decided to open.
        xy_error: horizontal landing error [m] (≥ 0). range_error: signed, + overthrow [m].
        angle_error: measured minus planned approach angle [rad]. heading_error: [rad].
        decision_delay: decision time minus the plan's release time λτ [s].
        slip: how far the ball moved in the grasp frame between the start and the decision [m].
        slip_offset: that displacement in the grasp frame (x, y, z) [m] (NaN without a decision).
        release_speed_error: ball speed 30 ms after the decision minus the planned speed [m/s].
        wall_time: [s].
    """

    landed: bool
    released: bool
    xy_error: float
    range_error: float
    angle_error: float
    heading_error: float
    decision_delay: float
    slip: float
    release_speed_error: float
    wall_time: float
    slip_offset: tuple[float, float, float] = (math.nan, math.nan, math.nan)


def seed_command(throw: SeedThrow) -> tuple[object, float]:
    """The seed's joint command as a pydrake ``PiecewisePolynomial`` and the stroke's start time [s]."""
    from pydrake.trajectories import PiecewisePolynomial

    stroke = throw.trajectory
    hold_times = np.linspace(0.0, HOLD, 10, endpoint=False)
    stroke_times = HOLD + np.linspace(0.0, stroke.throw_time, STROKE_KNOTS)
    knots = [stroke.q_pre] * len(hold_times)
    knots += [stroke.q_pre + (t - HOLD) / stroke.throw_time * stroke.stroke for t in stroke_times]
    times = np.concatenate([hold_times, stroke_times])
    samples: Any = np.array(knots).T
    breaks: Any = times
    return PiecewisePolynomial.CubicShapePreserving(breaks, samples, zero_end_point_derivatives=False), HOLD


def simulate_seed_drake(throw: SeedThrow, threshold_deg: float = 0.0,
                        options: SeedCellOptions | None = None) -> SeedDrakeResult:
    """Throw ``throw`` in the seed's Drake cell with its launch-angle release at ``threshold_deg`` [deg].

    Raises:
        EngineUnavailable: pydrake is not installed.
    """
    from pydrake.systems.analysis import Simulator

    started = time.perf_counter()
    robot = throw.robot
    q_traj, t0 = seed_command(throw)
    release_velocity = np.asarray(throw.release.velocity, dtype=float)
    cell = build_seed_cell(robot, q_traj, t0, planned_launch_angle(release_velocity), math.radians(threshold_deg),
                           options)
    plant = cell.plant
    simulator = Simulator(cell.diagram)
    context = simulator.get_mutable_context()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    seat_robot_and_ball(cell, context, throw)
    simulator.Initialize()
    target = np.asarray(throw.target, dtype=float)
    _, planned_angle = seed_prediction(np.asarray(throw.release.position), release_velocity, target)
    end = t0 + throw.trajectory.throw_time + max(throw.flight_time if math.isfinite(throw.flight_time) else 0, 1) + 1
    t, risen = 0.0, False
    while t < end:
        t = min(t + 0.05, end)
        simulator.AdvanceTo(t)
        z = plant.EvalBodyPoseInWorld(plant_context, cell.ball_body).translation()[2]
        risen = risen or (cell.release.decided_at is not None and z > target[2])
        if risen and z < target[2] - 0.05:
            break
    ball = cell.ball_log.FindLog(context)
    times, positions = ball.sample_times(), ball.data()[4:7].T
    decided = cell.release.decided_at
    above = np.nonzero(positions[:, 2] > target[2])[0]
    landed = decided is not None and len(above) > 0 and above[-1] + 1 < len(times) and above[-1] > 0
    xy = signed = angle = heading = math.nan
    if landed:
        k = int(above[-1])
        p = positions[k]
        xy = float(np.hypot(*(p[:2] - target[:2])))
        signed = xy if np.hypot(*p[:2]) > np.hypot(*target[:2]) else -xy
        v = (positions[k] - positions[k - 1]) / (times[k] - times[k - 1])
        angle = math.atan(v[2] / np.hypot(v[0], v[1])) - planned_angle
        heading = math.atan2(p[1], p[0]) - math.atan2(target[1], target[0])
    slip = speed_error = delay = math.nan
    slip_offset = (math.nan, math.nan, math.nan)
    if decided is not None:
        delay = decided - t0 - throw.release.time
        moved = _slip(cell, context, times, positions, decided)
        slip, slip_offset = float(np.linalg.norm(moved)), (float(moved[0]), float(moved[1]), float(moved[2]))
        after = np.searchsorted(times, decided + 0.03)
        if after < len(times) - 1:
            v = (positions[after + 1] - positions[after]) / (times[after + 1] - times[after])
            speed_error = float(np.linalg.norm(v) - np.linalg.norm(release_velocity))
    return SeedDrakeResult(landed=bool(landed), released=decided is not None, xy_error=xy, range_error=signed,
                           angle_error=angle, heading_error=heading, decision_delay=delay, slip=slip,
                           release_speed_error=speed_error, wall_time=time.perf_counter() - started,
                           slip_offset=slip_offset)


def seat_robot_and_ball(cell: SeedCell, context: Any, throw: SeedThrow) -> None:
    """Put the arm at the throw's pre-throw pose, the fingers closed on the ball's width and the ball at
    its seat (the grasp frame moved by ``cell.options.ball_offset``), in the diagram's ``context``."""
    from pydrake.math import RigidTransform

    plant = cell.plant
    plant_context = plant.GetMyMutableContextFromRoot(context)
    for joint, value in zip(cell.arm_joints, throw.trajectory.q_pre):
        joint.set_angle(plant_context, float(value))
    for joint, value in zip(cell.finger_joints, cell.finger_closed):
        joint.set_translation(plant_context, value)
    grasp = plant.CalcRelativeTransform(plant_context, plant.world_frame(), cell.grasp_frame)
    offset: Any = np.array(cell.options.ball_offset)
    plant.SetFreeBodyPose(plant_context, cell.ball_body, grasp @ RigidTransform(offset))


def _slip(cell, context, times: np.ndarray, positions: np.ndarray, decided: float) -> np.ndarray:  # type: ignore[no-untyped-def]
    """The ball's displacement in the grasp frame from the first sample to the decision [m] (3,)."""
    robot_log = cell.robot_log.FindLog(context)
    k = min(int(np.searchsorted(times, decided)), len(times) - 1)
    offsets = []
    n = robot_log.data().shape[0] // 2
    arm = list(cell.arm_positions)
    for i in (0, k):
        q = robot_log.data()[:n, i][arm]
        rotation, origin = grasp_pose(cell.robot, q)
        offsets.append(rotation.T @ (positions[i] - origin))
    return np.asarray(offsets[1] - offsets[0])


def grasp_pose(robot: Robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The grasp frame's world rotation (3, 3) and origin (3,) [m] at arm configuration ``q`` [rad]."""
    import pinocchio as pin

    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    pose = data.oMf[robot.object_frame_id]
    return np.array(pose.rotation), np.array(pose.translation)
