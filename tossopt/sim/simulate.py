"""``simulate(plan)``: settle, throw and fly a plan in MuJoCo, and measure it the seed's way.

Phases, on one clock whose zero is the start of the throw (so ``plan.release.time`` reads
directly on it):

1. settle (``t < 0``): the arm holds ``q_pre``, the fingers grip the ball;
2. throw (``0 <= t <= duration``): the arm tracks the plan at every physics step; the release
   controller commands the gripper open; ``separation_time`` is the first sample at which the
   ball touches neither finger after the command;
3. hold: the arm holds ``q_post`` until the ball has been clear of the robot for ``hold``
   seconds (at most ``max_hold``);
4. flight: from the ball's state just after its last contact with the robot, the path is the
   closed-form projectile (nothing but gravity acts on a free ball without drag; this is also
   what MuJoCo would integrate, less its first-order integration error), sampled on the same clock.

The landing is the seed's: the last sample at which the ball is still above the target height,
here interpolated linearly to the crossing; the approach angle is that of the ball's velocity
there. The heading error is measured from the robot's base, as the seed did.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time as _time
from typing import Any, Protocol

import mujoco
import numpy as np

from ..ballistics import GRAVITY, descending_crossing
from ..robot import Robot
from .control import ArmController, ArmGains
from .gripper import Gripper, GripperSettings, opening_delay
from .release import CompensatedRelease, LaunchAngleRelease, ReleaseController
from .result import SimResult
from .scene import Scene, SceneOptions, build_scene

RELEASE_MODES = ("compensated", "seed")


class TrajectoryLike(Protocol):
    """What :func:`simulate` needs of a trajectory (``ThrowTrajectory`` has it)."""

    @property
    def duration(self) -> float: ...

    @property
    def release_time(self) -> float: ...

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...

    def sample(self, times: np.ndarray) -> tuple[np.ndarray, ...]: ...


class PlanLike(Protocol):
    """What :func:`simulate` needs of a plan (``tossopt.Plan`` has it)."""

    target: np.ndarray
    approach_angle: float
    release: Any  # .position (3,), .velocity (3,), .time [s]
    trajectory: Any  # a TrajectoryLike
    robot: Robot


@functools.lru_cache(maxsize=16)
def scene_for(robot: Robot, options: SceneOptions) -> Scene:
    """The compiled scene for a robot and options, built once and reused."""
    return build_scene(robot, options)


def simulate(
    plan: PlanLike,
    *,
    release: str = "compensated",
    threshold_deg: float = 0.0,
    dt: float = 1e-3,
    settle: float = 0.3,
    hold: float = 0.05,
    max_hold: float = 1.0,
    gains: ArmGains | None = None,
    scene_options: SceneOptions | None = None,
    gripper_period: float | None = None,
    gripper_settings: GripperSettings | None = None,
    opening_delay_s: float | None = None,
) -> SimResult:
    """Simulate a plan in MuJoCo with a contact gripper and report where the ball lands.

    Args:
        plan: a :class:`tossopt.Plan` (or anything with its ``target``, ``approach_angle``,
            ``release``, ``trajectory`` and ``robot``).
        release: ``"compensated"`` (open early by the measured opening delay so the ball leaves
            at the planned instant) or ``"seed"`` (the seed's launch-angle threshold controller).
        threshold_deg: the seed controller's threshold [deg] (the seed tried −3, 0, +3, +6).
        dt: physics and control step [s].
        settle: grip-and-hold time at ``q_pre`` before the throw [s].
        hold: how long the ball must be clear of the robot after the motion ends before the
            flight is taken over by the closed-form projectile [s].
        max_hold: stop simulating this long after the motion ends even if the ball is still in
            contact (then ``released`` is False) [s].
        gains: arm feedback gains; default :class:`ArmGains()`.
        scene_options: contact and servo settings; its ``timestep`` is replaced by ``dt``.
        gripper_period: gripper command clock [s]; default 0.05 s (the seed's 20 Hz) for
            ``release="seed"`` and 0 (every step) for ``"compensated"``.
        gripper_settings: finger motion limits and grip; default: the robot's gripper facts
            (0.42 m/s, 5 m/s²). Its ``command_period`` is replaced by ``gripper_period``.
        opening_delay_s: the delay the compensated controller subtracts [s]; default: measured
            in the rig of :func:`tossopt.sim.gripper.measure_opening_delay` on this scene.

    Returns:
        A :class:`SimResult`.

    Raises:
        ValueError: for an unknown release mode or non-positive times.
    """
    started = _time.perf_counter()
    if release not in RELEASE_MODES:
        raise ValueError(f"release must be one of {RELEASE_MODES}, got {release!r}")
    if dt <= 0 or settle < 0 or hold < 0 or max_hold < hold:
        raise ValueError(f"need dt > 0, settle >= 0 and 0 <= hold <= max_hold; got {dt}, {settle}, "
                         f"{hold}, {max_hold}")
    robot = plan.robot
    options = scene_options or SceneOptions()
    if options.timestep != dt:
        options = dataclasses.replace(options, timestep=dt)
    scene = scene_for(robot, options)
    trajectory = plan.trajectory
    target = np.asarray(plan.target, dtype=float)
    planned_p = np.asarray(plan.release.position, dtype=float)
    planned_v = np.asarray(plan.release.velocity, dtype=float)
    release_time = float(plan.release.time)
    if gripper_period is None:
        gripper_period = 0.05 if release == "seed" else 0.0
    base = gripper_settings or GripperSettings.from_robot_facts(robot.gripper)
    settings = dataclasses.replace(base, command_period=gripper_period)
    gripper = Gripper(scene, settings)

    delay = math.nan
    controller: ReleaseController
    if release == "compensated":
        if opening_delay_s is None:
            delay = opening_delay(scene, settings=dataclasses.replace(settings, command_period=0.0)).separation
        else:
            delay = float(opening_delay_s)
        controller = CompensatedRelease(release_time, delay, dt)
    else:
        controller = LaunchAngleRelease.for_trajectory(robot, trajectory, planned_v,
                                                       math.radians(threshold_deg))

    # Reference on the simulation clock: q_pre while settling, the plan, then q_post.
    n_settle = round(settle / dt)
    n_motion = math.ceil(trajectory.duration / dt - 1e-9) + 1
    n_max = n_settle + n_motion + round(max_hold / dt)
    times = (np.arange(n_max) - n_settle) * dt
    q_ref, dq_ref, ddq_ref = (np.empty((n_max, 7)) for _ in range(3))
    motion = slice(n_settle, n_settle + n_motion)
    q_s, dq_s, ddq_s = trajectory.sample(np.clip(times[motion], 0.0, trajectory.duration))[:3]
    q_ref[motion], dq_ref[motion], ddq_ref[motion] = q_s, dq_s, ddq_s
    q_pre, q_post = q_s[0], trajectory.at(trajectory.duration)[0]
    q_ref[:n_settle], q_ref[n_settle + n_motion :] = q_pre, q_post
    dq_ref[:n_settle] = dq_ref[n_settle + n_motion :] = 0.0
    ddq_ref[:n_settle] = ddq_ref[n_settle + n_motion :] = 0.0

    arm = ArmController(scene, gains)
    data = scene.make_data()
    scene.place(data, q_pre)
    model = scene.model
    bq, bv = scene.ball_qpos, scene.ball_dof
    ball_p, ball_v = np.empty((n_max, 3)), np.empty((n_max, 3))
    joint_q, joint_dq = np.empty((n_max, 7)), np.empty((n_max, 7))
    applied, commanded = np.empty((n_max, 7)), np.empty((n_max, 7))
    fingers = np.empty((n_max, 2))
    on_finger = np.zeros(n_max, dtype=bool)
    on_robot = np.zeros(n_max, dtype=bool)
    separation_k: int | None = None
    clear_steps_needed = max(1, round(hold / dt))
    motion_end = n_settle + n_motion
    n = n_max
    for k in range(n_max):
        t = times[k]
        q = data.qpos[scene.arm_qpos].copy()
        dq = data.qvel[scene.arm_dof].copy()
        joint_q[k], joint_dq[k] = q, dq
        ball_p[k], ball_v[k] = data.qpos[bq : bq + 3], data.qvel[bv : bv + 3]
        fingers[k] = data.qpos[scene.finger_qpos]
        if gripper.requested_at is None and t >= 0 and controller.should_open(t, q, dq):
            gripper.request_open(t)
        gripper.update(t, data)
        applied[k] = arm.apply(data, q_ref[k], dq_ref[k], ddq_ref[k], holding=separation_k is None)
        commanded[k] = arm.last_command
        mujoco.mj_step(model, data)
        on_finger[k], other = scene.ball_touches(data)
        on_robot[k] = on_finger[k] or other
        if separation_k is None and gripper.opened_at is not None and not on_finger[k]:
            separation_k = k
        if k >= motion_end and separation_k is not None and k >= clear_steps_needed and \
                not on_robot[k - clear_steps_needed + 1 : k + 1].any():
            n = k + 1
            break

    contacts = np.flatnonzero(on_robot[:n])
    free_k = int(contacts[-1]) + 1 if contacts.size else 0
    released = separation_k is not None and free_k < n
    times_all, ball_p_all, ball_v_all = times[:n], ball_p[:n], ball_v[:n]
    landing = np.full(3, math.nan)
    approach = math.nan
    if released:
        # From the first contact-free state on, the ball is a projectile: replace MuJoCo's
        # first-order integration with the exact path and extend it past the target height.
        p0, v0, t0 = ball_p[free_k].copy(), ball_v[free_k].copy(), times[free_k]
        crossing = descending_crossing(p0, v0, float(target[2]))
        t_last = t0 + (crossing.time if crossing is not None else 0.0) + dt
        t_end = max(times_all[-1], t_last)
        extra = np.arange(1, math.ceil((t_end - times_all[-1]) / dt - 1e-9) + 1) * dt + times_all[-1]
        times_all = np.concatenate([times_all, extra])
        h = (times_all[free_k:] - t0)[:, None]
        gravity = np.array([0.0, 0.0, -GRAVITY])
        flight_p = p0 + v0 * h + 0.5 * gravity * h**2
        flight_v = v0 + gravity * h
        ball_p_all = np.concatenate([ball_p_all[:free_k], flight_p])
        ball_v_all = np.concatenate([ball_v_all[:free_k], flight_v])
        landing, approach = _crossing(times_all, ball_p_all, ball_v_all, float(target[2]))

    landed = bool(np.all(np.isfinite(landing)))
    t_sep = times[separation_k] if separation_k is not None else math.nan
    if separation_k is not None:
        sep_p, sep_v = ball_p[separation_k], ball_v[separation_k]
        t_in_plan = min(max(t_sep, 0.0), trajectory.duration)
        q_at, dq_at, _ = trajectory.at(t_in_plan)
        plan_p_at, plan_v_at = robot.object_state(q_at, dq_at)
    else:
        sep_p = sep_v = plan_p_at = plan_v_at = np.full(3, math.nan)

    release_xy = planned_p[:2]
    xy = landing[:2]
    in_motion = slice(n_settle, min(motion_end, n))
    return SimResult(
        target=target,
        planned_approach_angle=float(plan.approach_angle),
        landing=landing,
        approach_angle=approach,
        xy_error=float(np.linalg.norm(xy - target[:2])),
        range_error=float(np.linalg.norm(xy - release_xy) - np.linalg.norm(target[:2] - release_xy)),
        angle_error=approach - float(plan.approach_angle),
        heading_error=_wrap(math.atan2(xy[1], xy[0]) - math.atan2(target[1], target[0])),
        released=released,
        landed=landed,
        release_mode=release,
        threshold=math.radians(threshold_deg) if release == "seed" else math.nan,
        opening_delay=delay,
        open_command_time=gripper.opened_at if gripper.opened_at is not None else math.nan,
        separation_time=t_sep,
        free_flight_time=times[free_k] if released else math.nan,
        planned_release_time=release_time,
        release_position_error=sep_p - planned_p,
        release_velocity_error=sep_v - planned_v,
        release_slip_position=sep_p - plan_p_at,
        release_slip_velocity=sep_v - plan_v_at,
        tracking_error=float(np.max(np.abs(joint_q[in_motion] - q_ref[in_motion]))),
        times=times_all,
        ball_positions=ball_p_all,
        ball_velocities=ball_v_all,
        joint_positions=joint_q[:n],
        joint_velocities=joint_dq[:n],
        joint_references=q_ref[:n],
        joint_torques=applied[:n],
        commanded_torques=commanded[:n],
        finger_positions=fingers[:n],
        finger_contact=on_finger[:n],
        robot_contact=on_robot[:n],
        limits=robot.limits,
        wall_time=_time.perf_counter() - started,
    )


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2 * math.pi) - math.pi if math.isfinite(angle) else math.nan


def _crossing(times: np.ndarray, p: np.ndarray, v: np.ndarray, height: float) -> tuple[np.ndarray, float]:
    """The seed's landing: last sample above ``height``, interpolated to the crossing."""
    above = np.flatnonzero(p[:-1, 2] > height)
    if above.size == 0 or p[above[-1] + 1, 2] > height:
        return np.full(3, math.nan), math.nan
    i = int(above[-1])
    w = (p[i, 2] - height) / (p[i, 2] - p[i + 1, 2])
    point = p[i] + w * (p[i + 1] - p[i])
    velocity = v[i] + w * (v[i + 1] - v[i])
    return point, math.atan2(velocity[2], math.hypot(velocity[0], velocity[1]))
