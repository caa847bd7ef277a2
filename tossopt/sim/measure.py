"""A recorded throw measured the seed's way: the free flight, the landing, the release state's errors.

From the ball's state just after its last contact with the robot, the path is the closed-form
projectile (nothing but gravity acts on a free ball without drag; this is also what MuJoCo would
integrate, less its first-order integration error), sampled on the same clock. The landing is
the seed's: the last sample at which the ball is still above the target height, interpolated
linearly to the crossing; the approach angle is that of the ball's velocity there. The heading
error is measured from the robot's base, as the seed did.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..ballistics import GRAVITY, descending_crossing
from .result import SimResult
from .rollout import Recording, ThrowSetup
from .settings import PlanLike, SimSettings


def wrap_angle(angle: float) -> float:
    """``angle`` [rad] in ``[−π, π)`` (NaN stays NaN)."""
    return (angle + math.pi) % (2 * math.pi) - math.pi if math.isfinite(angle) else math.nan


def seed_landing(times: np.ndarray, p: np.ndarray, v: np.ndarray, height: float) -> tuple[np.ndarray, float]:
    """The seed's landing: last sample above ``height``, interpolated to the crossing."""
    above = np.flatnonzero(p[:-1, 2] > height)
    if above.size == 0 or p[above[-1] + 1, 2] > height:
        return np.full(3, math.nan), math.nan
    i = int(above[-1])
    w = (p[i, 2] - height) / (p[i, 2] - p[i + 1, 2])
    point = p[i] + w * (p[i + 1] - p[i])
    velocity = v[i] + w * (v[i + 1] - v[i])
    return point, math.atan2(velocity[2], math.hypot(velocity[0], velocity[1]))


@dataclass(frozen=True)
class Flight:
    """The ball's whole path: MuJoCo's while it touches the robot, the closed-form projectile after.

    Attributes:
        times: (N,) [s]. ball_positions, ball_velocities: (N, 3) [m], [m/s].
        free: the first recorded step after the ball's last contact with the robot.
        released: whether the ball left the fingers and flew free of the robot.
        landing: (3,) the seed's landing [m] (NaN if none). approach: the approach angle there [rad].
    """

    times: np.ndarray
    ball_positions: np.ndarray
    ball_velocities: np.ndarray
    free: int
    released: bool
    landing: np.ndarray
    approach: float


def fly(recording: Recording, height: float, dt: float) -> Flight:
    """The flight after the last contact, sampled every ``dt`` [s] past the crossing of ``height`` [m]."""
    times_rec, ball_p, ball_v = recording.times, recording.ball_positions, recording.ball_velocities
    contacts = np.flatnonzero(recording.robot_contact)
    free_k = int(contacts[-1]) + 1 if contacts.size else 0
    released = recording.separation is not None and free_k < len(times_rec)
    times_all, ball_p_all, ball_v_all = times_rec, ball_p, ball_v
    landing = np.full(3, math.nan)
    approach = math.nan
    if released:
        # From the first contact-free state on, the ball is a projectile: replace MuJoCo's
        # first-order integration with the exact path and extend it past the target height.
        p0, v0, t0 = ball_p[free_k].copy(), ball_v[free_k].copy(), times_rec[free_k]
        crossing = descending_crossing(p0, v0, height)
        t_last = t0 + (crossing.time if crossing is not None else 0.0) + dt
        t_end_flight = max(times_all[-1], t_last)
        extra = np.arange(1, math.ceil((t_end_flight - times_all[-1]) / dt - 1e-9) + 1) * dt + times_all[-1]
        times_all = np.concatenate([times_all, extra])
        h = (times_all[free_k:] - t0)[:, None]
        gravity = np.array([0.0, 0.0, -GRAVITY])
        flight_p = p0 + v0 * h + 0.5 * gravity * h**2
        flight_v = v0 + gravity * h
        ball_p_all = np.concatenate([ball_p_all[:free_k], flight_p])
        ball_v_all = np.concatenate([ball_v_all[:free_k], flight_v])
        landing, approach = seed_landing(times_all, ball_p_all, ball_v_all, height)
    return Flight(times_all, ball_p_all, ball_v_all, free_k, released, landing, approach)


@dataclass(frozen=True)
class Separation:
    """The ball's state where it left the fingers, and the plan's and the arm's at that instant.

    Attributes:
        time: the separation time [s] (NaN if none). position, velocity: (3,) the ball's [m], [m/s].
        planned_position, planned_velocity: (3,) the planned grasp-frame state at that time.
        tracking_position, tracking_velocity: (3,) the measured joints' grasp-frame state minus
            the planned one. All NaN without a separation.
    """

    time: float
    position: np.ndarray
    velocity: np.ndarray
    planned_position: np.ndarray
    planned_velocity: np.ndarray
    tracking_position: np.ndarray
    tracking_velocity: np.ndarray


def separation_state(plan: PlanLike, recording: Recording) -> Separation:
    """The state of ball, plan and arm at the recorded separation."""
    k = recording.separation
    nan3 = np.full(3, math.nan)
    if k is None:
        return Separation(math.nan, nan3, nan3, nan3, nan3, nan3, nan3)
    robot, trajectory = plan.robot, plan.trajectory
    t_sep = recording.times[k]
    t_in_plan = min(max(t_sep, 0.0), trajectory.duration)
    q_at, dq_at, _ = trajectory.at(t_in_plan)
    plan_p_at, plan_v_at = robot.object_state(q_at, dq_at)
    frame_p, frame_v = robot.object_state(recording.joint_positions[k], recording.joint_velocities[k])
    return Separation(t_sep, recording.ball_positions[k], recording.ball_velocities[k], plan_p_at, plan_v_at,
                      frame_p - plan_p_at, frame_v - plan_v_at)


def measure(plan: PlanLike, settings: SimSettings, setup: ThrowSetup, recording: Recording,
            started: float) -> SimResult:
    """The :class:`SimResult` of a recorded throw; ``started``: its ``time.perf_counter()`` at the start."""
    target = np.asarray(plan.target, dtype=float)
    planned_p = np.asarray(plan.release.position, dtype=float)
    planned_v = np.asarray(plan.release.velocity, dtype=float)
    flight = fly(recording, float(target[2]), settings.dt)
    landing, approach = flight.landing, flight.approach
    at = separation_state(plan, recording)
    gripper, times_rec = setup.gripper, recording.times
    joint_q, q_ref = recording.joint_positions, recording.joint_references
    release_xy = planned_p[:2]
    xy = landing[:2]
    in_motion = (times_rec >= 0.0) & (times_rec <= plan.trajectory.duration)
    return SimResult(
        target=target,
        planned_approach_angle=float(plan.approach_angle),
        landing=landing,
        approach_angle=approach,
        xy_error=float(np.linalg.norm(xy - target[:2])),
        range_error=float(np.linalg.norm(xy - release_xy) - np.linalg.norm(target[:2] - release_xy)),
        angle_error=approach - float(plan.approach_angle),
        heading_error=wrap_angle(math.atan2(xy[1], xy[0]) - math.atan2(target[1], target[0])),
        released=flight.released,
        landed=bool(np.all(np.isfinite(landing))),
        release_mode=settings.release,
        threshold=math.radians(settings.threshold_deg) if settings.release == "seed" else math.nan,
        opening_delay=setup.delay,
        open_command_time=gripper.opened_at if gripper.opened_at is not None else math.nan,
        separation_time=at.time,
        free_flight_time=times_rec[flight.free] if flight.released else math.nan,
        planned_release_time=float(plan.release.time),
        release_position_error=at.position - planned_p,
        release_velocity_error=at.velocity - planned_v,
        release_slip_position=at.position - at.planned_position,
        release_slip_velocity=at.velocity - at.planned_velocity,
        tracking_error=float(np.max(np.abs(joint_q[in_motion] - q_ref[in_motion]))) if in_motion.any() else 0.0,
        times=flight.times,
        ball_positions=flight.ball_positions,
        ball_velocities=flight.ball_velocities,
        joint_positions=joint_q,
        joint_velocities=recording.joint_velocities,
        joint_references=q_ref,
        joint_torques=recording.joint_torques,
        commanded_torques=recording.commanded_torques,
        finger_positions=recording.finger_positions,
        finger_contact=recording.finger_contact,
        robot_contact=recording.robot_contact,
        limits=plan.robot.limits,
        wall_time=time.perf_counter() - started,
        release_timestep=settings.release_dt,
        release_load=np.asarray(setup.motion.load),
        rig_push=setup.rig_push,
        release_tracking_position=at.tracking_position,
        release_tracking_velocity=at.tracking_velocity,
        grip_friction_use=recording.friction_use,
        grip_slip_time=gripper.slipped_at if gripper.slipped_at is not None else math.nan,
        perturbation=settings.perturbation.describe(),
    )
