"""``simulate(plan)``: settle, throw and fly a plan in MuJoCo, and measure it the seed's way.

Phases, on one clock whose zero is the start of the throw (so ``plan.release.time`` reads
directly on it):

1. settle (``t < 0``): the arm holds ``q_pre``, the fingers grip the ball (grip lock engaged,
   see :mod:`tossopt.sim.scene`);
2. throw (``0 <= t <= duration``): the arm tracks the plan at every physics step; the release
   controller commands the gripper open; ``separation_time`` is the first sample at which the
   ball touches neither finger after the command;
3. hold: the arm holds ``q_post`` until the ball has been clear of the robot for ``hold``
   seconds (at most ``max_hold``);
4. flight: from the ball's state just after its last contact with the robot, the path is the
   closed-form projectile (nothing but gravity acts on a free ball without drag; this is also
   what MuJoCo would integrate, less its first-order integration error), sampled on the same clock.

**Release window.** The step is ``dt`` except around the release, where it is ``release_dt``
(0.1 ms by default) from ``release_window[0]`` before the open command to ``release_window[1]``
after it. Two first-order errors of the 1 ms step matter at the release: a held ball's
velocity in semi-implicit Euler lags the grasp frame's by half a step of its acceleration
(~15 mm/s for the throw's ~30 m/s²), and the open command can only fall on a step. In the
window the step lands exactly on the compensated open instant and both errors shrink tenfold.
The arm and gripper controllers run at every step.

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
import pinocchio as pin

from ..ballistics import GRAVITY, descending_crossing
from ..errors import InvalidRequest
from ..robot import Robot
from ..validation import finite_number
from .control import ArmController, ArmGains
from .gripper import GraspMotion, Gripper, GripperSettings, release_timing
from .perturb import JointSensor, Perturbation
from .release import CompensatedRelease, LaunchAngleRelease, ReleaseController
from .result import SimResult
from .scene import Scene, SceneOptions, build_scene

RELEASE_MODES = ("compensated", "seed")
MAX_DT = 0.01
"""Largest physics step [s] (the scene's contacts are stiff; the seed used 1 ms)."""
MIN_RELEASE_DT = 1e-6
"""Smallest step [s] in the release window."""
MAX_SETTLE = 10.0
"""Longest grip-and-hold time before the throw [s]."""
MAX_HOLD = 10.0
"""Longest ``hold`` and ``max_hold`` after the motion [s]."""
MAX_WINDOW = 0.1
"""Longest part of the release window either side of the open command [s]."""
MAX_GRIPPER_PERIOD = 1.0
"""Slowest gripper command clock [s]."""
MAX_THRESHOLD_DEG = 45.0
"""Largest |threshold| of the seed's launch-angle controller [deg] (the seed tried −3° to +6°)."""
MAX_STEPS = 200_000
"""Most physics steps one simulation may take (about 300 MB of records and minutes of time)."""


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


def grasp_motion(robot: Robot, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> GraspMotion:
    """How the grasp frame moves at the joint state ``q``, ``dq``, ``ddq`` (7,), in its own axes.

    Its ``load`` is ``R^T (g − a)``, with ``a`` the frame origin's acceleration and ``R`` its
    rotation: the ball's acceleration relative to the gripper just after a sharp release (the
    relative velocity is zero then, so there is no Coriolis term). x is the finger normal, y
    points out of the palm.
    """
    if not isinstance(robot, Robot):
        raise InvalidRequest(f"grasp_motion() takes a tossopt.Robot, got {type(robot).__name__}")
    model = robot.model
    data = model.createData()
    q, dq, ddq = (_joints(a, name, model.nq) for a, name in ((q, "q"), (dq, "dq"), (ddq, "ddq")))
    pin.forwardKinematics(model, data, q, dq, ddq)
    pin.updateFramePlacements(model, data)
    frame = robot.object_frame_id
    local = pin.ReferenceFrame.LOCAL
    acc = pin.getFrameClassicalAcceleration(model, data, frame, local)
    velocity = pin.getFrameVelocity(model, data, frame, local)
    rotation = data.oMf[frame].rotation
    # LOCAL spatial acceleration: its angular part is the frame's α in its own axes (the
    # angular velocity of a frame does not differ between the spatial and classical forms).
    return GraspMotion(load=rotation.T @ np.array([0.0, 0.0, -GRAVITY]) - acc.linear,
                       angular_velocity=np.asarray(velocity.angular),
                       angular_acceleration=np.asarray(acc.angular))


def release_load(robot: Robot, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
    """``grasp_motion(...).load``: the (3,) ball acceleration relative to the gripper after release [m/s²]."""
    return np.asarray(grasp_motion(robot, q, dq, ddq).load)


_ARGUMENT_OF = {ArmGains: "gains", SceneOptions: "scene_options", GripperSettings: "gripper_settings"}


def _number(value: Any, name: str, unit: str, low: float, high: float, *, low_open: bool = False,
            why: str = "") -> float:
    """``value`` as a float in ``[low, high]`` (``(low, high]`` with ``low_open``), or :class:`InvalidRequest`."""
    number = finite_number(value, name, expected=f"a number {unit}")
    if number < low or number > high or (low_open and number == low):
        bounds = f"{'above' if low_open else 'at least'} {low:g} and at most {high:g}"
        raise InvalidRequest(f"{name} must be {bounds} {unit}{f' ({why})' if why else ''}, got {number:g}")
    return number


def _pair(value: Any, name: str) -> tuple[float, float]:
    """A ``(before, after)`` pair of durations [s], each in ``[0, MAX_WINDOW]``."""
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 2:
        raise InvalidRequest(f"{name} must be a pair (before, after) of durations [s], e.g. (0.005, 0.02), "
                             f"got {value!r}")
    before, after = (_number(v, f"{name}[{k}]", "[s]", 0.0, MAX_WINDOW) for k, v in enumerate(value))
    return before, after


def _joints(value: Any, name: str, n: int) -> np.ndarray:
    try:
        array = np.asarray(value, dtype=float).reshape(n)
    except (TypeError, ValueError) as exc:
        raise InvalidRequest(f"{name} must be {n} joint values, got {value!r}") from exc
    if not np.all(np.isfinite(array)):
        raise InvalidRequest(f"{name} must be finite, got {array.tolist()}")
    return array


def _schedule(t0: float, t_end: float, dt: float, window: tuple[float, float] | None, h: float) -> np.ndarray:
    """Sample times from ``t0`` to at least ``t_end``: steps of ``dt``, of ``h`` inside ``window``.

    The fine steps lie on the grid ``window[0] + j h`` (so a window placed ``N h`` before an
    instant hits it exactly); a coarse step shortens to land on ``window[0]``.
    """
    if window is None or window[1] <= t0:
        n = max(1, math.ceil((t_end - t0) / dt - 1e-9))
        return t0 + dt * np.arange(n + 1)
    start, stop = window
    parts = []
    if start > t0 + 1e-12:
        n = math.ceil((start - t0) / dt - 1e-9)
        parts.append(t0 + dt * np.arange(n))  # the last coarse step lands on ``start``
        first = 0
    else:
        parts.append(np.array([t0]))
        first = math.floor((t0 - start) / h + 1e-6) + 1
    last = math.ceil((stop - start) / h - 1e-6)
    parts.append(start + h * np.arange(first, last + 1))
    end = parts[-1][-1] if parts[-1].size else t0
    if end < t_end:
        n = math.ceil((t_end - end) / dt - 1e-9)
        parts.append(end + dt * np.arange(1, n + 1))
    return np.concatenate(parts)


def _reference(trajectory: TrajectoryLike, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Joint reference at ``times``: ``q_pre`` at rest before 0, the plan, ``q_post`` at rest after."""
    duration = trajectory.duration
    q, dq, ddq = (np.asarray(a) for a in trajectory.sample(np.clip(times, 0.0, duration))[:3])
    resting = (times < 0.0) | (times > duration)
    dq, ddq = dq.copy(), ddq.copy()
    dq[resting] = 0.0
    ddq[resting] = 0.0
    return q, dq, ddq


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
    release_dt: float | None = 1e-4,
    release_window: tuple[float, float] = (0.005, 0.02),
    perturbation: Perturbation | None = None,
) -> SimResult:
    """Simulate a plan in MuJoCo with a contact gripper and report where the ball lands.

    Args:
        plan: a :class:`tossopt.Plan` (or anything with its ``target``, ``approach_angle``,
            ``release``, ``trajectory`` and ``robot``).
        release: ``"compensated"`` (open early by the measured effective release delay so the
            ball leaves at the planned instant) or ``"seed"`` (the seed's launch-angle
            threshold controller).
        threshold_deg: the seed controller's threshold [deg] (the seed tried −3, 0, +3, +6).
        dt: physics and control step [s] outside the release window.
        settle: grip-and-hold time at ``q_pre`` before the throw [s].
        hold: how long the ball must be clear of the robot after the motion ends before the
            flight is taken over by the closed-form projectile [s].
        max_hold: stop simulating this long after the motion ends even if the ball is still in
            contact (then ``released`` is False) [s].
        gains: arm feedback gains; default :class:`ArmGains()`.
        scene_options: contact and servo settings; its ``timestep`` and ``fine_timestep`` are
            replaced by ``dt`` and ``release_dt``.
        gripper_period: gripper command clock [s]; default 0.05 s (the seed's 20 Hz) for
            ``release="seed"`` and 0 (every step) for ``"compensated"``.
        gripper_settings: finger motion limits and grip; default: the robot's gripper facts
            (0.42 m/s, 5 m/s²). Its ``command_period`` is replaced by ``gripper_period``.
        opening_delay_s: the delay the compensated controller subtracts [s]; default: measured
            by :func:`tossopt.sim.gripper.measure_release` on this scene, under this plan's
            release load (:func:`release_load`).
        release_dt: physics and control step in the release window [s]; ``None`` keeps ``dt``.
        release_window: how long before and after the open command the window lasts [s]
            (the ball normally leaves 1–4 ms after the command).
        perturbation: what the simulated cell does that the planner and controllers do not
            know (:class:`tossopt.sim.perturb.Perturbation`): a slower or faster gripper, another
            ball mass, an off-centre grasp, other friction, noisy joint sensors. The controllers
            keep their beliefs (the compensated delay is measured in the nominal rig). A gripper
            faster than the controller believes (negative delay) opens that long before the
            command; for the seed controller, whose command time is not known in advance, the
            throw is first run unperturbed in timing to find it. Default: none.

    Returns:
        A :class:`SimResult`.

    Raises:
        InvalidRequest: (a ``ValueError`` too) for something that is not a plan, an unknown release
            mode, settings of the wrong type, or times and thresholds that are not finite numbers
            (NumPy scalars are numbers) or lie outside their ranges: ``0 < dt <= 0.01`` s,
            ``1e-6 <= release_dt <= dt``, ``settle`` and ``max_hold`` at most 10 s,
            ``hold <= max_hold``, each side of ``release_window`` at most 0.1 s,
            ``0 <= gripper_period <= 1`` s, ``|threshold_deg| <= 45``, an ``opening_delay_s``
            that puts the open command within the motion (compensated release only), and at
            most :data:`MAX_STEPS` steps in all.
    """
    started = _time.perf_counter()
    if perturbation is not None and not isinstance(perturbation, Perturbation):
        raise InvalidRequest(f"perturbation must be a tossopt.sim.Perturbation or None, got "
                             f"{type(perturbation).__name__}")
    missing = [name for name in ("robot", "trajectory", "target", "release") if not hasattr(plan, name)]
    if missing:
        raise InvalidRequest(
            f"simulate() takes a plan from tossopt.plan(...) (or a seed throw), got {type(plan).__name__} "
            f"without {', '.join(missing)}")
    if not isinstance(release, str) or release not in RELEASE_MODES:
        raise InvalidRequest(f"release must be one of {', '.join(repr(m) for m in RELEASE_MODES)}, got {release!r}")
    threshold_deg = _number(threshold_deg, "threshold_deg", "[deg]", -MAX_THRESHOLD_DEG, MAX_THRESHOLD_DEG)
    dt = _number(dt, "dt", "[s]", 0.0, MAX_DT, low_open=True)
    settle = _number(settle, "settle", "[s]", 0.0, MAX_SETTLE)
    hold = _number(hold, "hold", "[s]", 0.0, MAX_HOLD)
    max_hold = _number(max_hold, "max_hold", "[s]", hold, MAX_HOLD,
                       why=f"at least hold ({hold:g} s): the ball must be clear for hold seconds before it")
    fine = dt if release_dt is None else _number(release_dt, "release_dt", "[s]", MIN_RELEASE_DT, dt,
                                                 why=f"at most dt ({dt:g} s); None keeps dt")
    if gripper_period is not None:
        gripper_period = _number(gripper_period, "gripper_period", "[s]", 0.0, MAX_GRIPPER_PERIOD,
                                 why="0 for every step; None for the release mode's default")
    window = _pair(release_window, "release_window")
    for value, what in ((gains, ArmGains), (scene_options, SceneOptions), (gripper_settings, GripperSettings)):
        if value is not None and not isinstance(value, what):
            raise InvalidRequest(f"{_ARGUMENT_OF[what]} must be a tossopt.sim.{what.__name__} or None, got "
                                 f"{type(value).__name__}")
    duration = float(plan.trajectory.duration)
    release_time = float(plan.release.time)
    if opening_delay_s is not None and release != "compensated":
        raise InvalidRequest(f"opening_delay_s is the compensated controller's belief; release={release!r} opens "
                             f"on the launch angle instead: leave opening_delay_s out")
    if opening_delay_s is not None:
        # The command goes out at release_time - delay (plus a perturbation's extra delay): it must
        # fall inside the motion, not before it starts (it would open at once) or after it ends.
        shift = 0.0 if perturbation is None else perturbation.opening_delay
        opening_delay_s = _number(opening_delay_s, "opening_delay_s", "[s]", release_time + shift - duration,
                                  release_time + shift,
                                  why=f"the open command (at the planned release, {release_time:.3f} s, minus the "
                                      f"delay) must fall within the {duration:.3f} s motion")
    steps = (settle + duration + max_hold) / dt + (window[0] + window[1]) / fine
    if steps > MAX_STEPS:
        raise InvalidRequest(
            f"this simulation would take about {steps:,.0f} steps (settle {settle:g} s + motion {duration:.3f} s + "
            f"max_hold {max_hold:g} s at dt {dt:g} s, and the release window at {fine:g} s); at most {MAX_STEPS:,} "
            f"are allowed: shorten settle or max_hold, or take a larger dt or release_dt")
    release_window = window
    options = dict(release=release, threshold_deg=threshold_deg, dt=dt, settle=settle, hold=hold,
                   max_hold=max_hold, gains=gains, scene_options=scene_options, gripper_period=gripper_period,
                   gripper_settings=gripper_settings, opening_delay_s=opening_delay_s, fine=fine,
                   release_window=release_window)
    perturbation = perturbation or Perturbation()
    open_at = None
    if release == "seed" and perturbation.opening_delay < 0:
        # A gripper faster than the controller believes acts before the command: find when the
        # controller commands (the arm's motion up to then does not depend on the gripper).
        dry = _simulate(plan, started, perturbation=dataclasses.replace(perturbation, opening_delay=0.0),
                        open_at=None, **options)  # type: ignore[arg-type]
        if not math.isfinite(dry.open_command_time):
            return dry
        open_at = max(dry.open_command_time + perturbation.opening_delay, 0.0)
    return _simulate(plan, started, perturbation=perturbation, open_at=open_at, **options)  # type: ignore[arg-type]


def _simulate(plan: PlanLike, started: float, *, release: str, threshold_deg: float, dt: float, settle: float,
              hold: float, max_hold: float, gains: ArmGains | None, scene_options: SceneOptions | None,
              gripper_period: float | None, gripper_settings: GripperSettings | None,
              opening_delay_s: float | None, fine: float, release_window: tuple[float, float],
              perturbation: Perturbation, open_at: float | None) -> SimResult:
    """:func:`simulate` after validation; ``open_at`` [s]: open then, whatever the controller says."""
    robot = plan.robot
    options = scene_options or SceneOptions()
    if options.timestep != dt or options.fine_timestep != fine:
        options = dataclasses.replace(options, timestep=dt, fine_timestep=fine)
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
    model = scene.private_model()
    perturbation.apply(scene, model)
    delay_error = perturbation.opening_delay
    if open_at is not None:
        settings = dataclasses.replace(settings, command_period=0.0)
    gripper = Gripper(scene, settings, model,
                      latency=delay_error if release == "seed" and open_at is None and delay_error > 0 else 0.0)
    sensor = JointSensor(perturbation)

    motion = grasp_motion(robot, *trajectory.at(min(max(release_time, 0.0), trajectory.duration)))
    load = np.asarray(motion.load)
    delay = math.nan
    rig_push = np.full(3, math.nan)
    controller: ReleaseController
    open_time: float | None = None
    if release == "compensated":
        if opening_delay_s is None:
            timing = release_timing(scene, motion, dataclasses.replace(settings, command_period=0.0), fine)
            delay, rig_push = timing.delay, np.asarray(timing.push)
        else:
            delay = float(opening_delay_s)
        # The real gripper starts ``delay_error`` after the command the controller gives.
        controller = CompensatedRelease(release_time + delay_error, delay, fine)
        open_time = controller.open_time
    elif open_at is not None:
        controller = CompensatedRelease(open_at, 0.0, fine)
        open_time = controller.open_time
    else:
        controller = LaunchAngleRelease.for_trajectory(robot, trajectory, planned_v,
                                                       math.radians(threshold_deg))

    pre, post = release_window
    t_end = trajectory.duration + max_hold
    t_start = -round(settle / dt) * dt

    def window_at(anchor: float) -> tuple[float, float]:
        n_pre = math.ceil(pre / fine - 1e-9)
        return anchor - n_pre * fine, anchor + post

    times = _schedule(t_start, t_end, dt, window_at(open_time) if open_time is not None else None, fine)
    q_ref, dq_ref, _ = _reference(trajectory, times)
    dq_mid = _reference(trajectory, 0.5 * (times[:-1] + times[1:]))[1]

    arm = ArmController(scene, gains)
    data = mujoco.MjData(model)
    scene.place(data, trajectory.at(0.0)[0])
    perturbation.place_ball(scene, model, data)
    gripper.grip(data)
    bq, bv = scene.ball_qpos, scene.ball_dof
    rec_t: list[float] = []
    rec: dict[str, list[np.ndarray]] = {k: [] for k in ("ball_p", "ball_v", "q", "dq", "q_ref", "tau", "cmd",
                                                      "fingers")}
    on_finger_l: list[bool] = []
    on_robot_l: list[bool] = []
    separation_k: int | None = None
    last_contact_t = -math.inf
    friction_use = 0.0
    rescheduled = open_time is not None
    k = 0
    while k < len(times) - 1:
        t = float(times[k])
        q = data.qpos[scene.arm_qpos].copy()
        dq = data.qvel[scene.arm_dof].copy()
        rec_t.append(t)
        rec["q"].append(q)
        rec["dq"].append(dq)
        rec["q_ref"].append(q_ref[k])
        rec["ball_p"].append(data.qpos[bq : bq + 3].copy())
        rec["ball_v"].append(data.qvel[bv : bv + 3].copy())
        rec["fingers"].append(data.qpos[scene.finger_qpos].copy())
        q_seen, dq_seen = sensor.read(q, dq)
        if gripper.requested_at is None and t >= -1e-12 and controller.should_open(t, q_seen, dq_seen):
            gripper.request_open(t)
            command = gripper.command_time
            if not rescheduled and command is not None:
                # Refine the steps from here on around the actual open command.
                rescheduled = True
                rest = _schedule(t, t_end, dt, window_at(command), fine)
                times = np.concatenate([times[:k], rest])
                q_ref, dq_ref = (np.concatenate([a[:k], b]) for a, b in
                                 zip((q_ref, dq_ref), _reference(trajectory, rest)[:2]))
                dq_mid = np.concatenate([dq_mid[:k], _reference(trajectory, 0.5 * (rest[:-1] + rest[1:]))[1]])
        gripper.update(t, data)
        h = float(times[k + 1] - t)
        # Semi-implicit Euler: the measured velocity is the mean over the step just taken (the
        # reference's at its midpoint), the position the one at t. Track the reference in that
        # sense, so that the feedback does not fight a half-step lead of the positions (which
        # cost ~3 mm/s of release speed, and jumps when the step changes).
        v_before = dq_mid[k - 1] if k > 0 else dq_ref[0]
        rec["tau"].append(arm.apply(data, q_ref[k], v_before, (dq_mid[k] - v_before) / h,
                                    holding=separation_k is None,
                                    measured=(q_seen, dq_seen) if perturbation.noisy else None))
        rec["cmd"].append(arm.last_command)
        model.opt.timestep = float(times[k + 1] - t)
        mujoco.mj_step(model, data)
        # From the start of the throw: while settling the grip is still building up.
        use = gripper.check_stiction(t, data) if t >= 0.0 else math.nan
        if math.isfinite(use):
            friction_use = max(friction_use, use)
        on_finger, other = scene.ball_touches(data)
        on_finger_l.append(on_finger)
        on_robot_l.append(on_finger or other)
        if on_finger or other:
            last_contact_t = t
        if separation_k is None and gripper.opened_at is not None and not on_finger:
            separation_k = k
        k += 1
        if t >= trajectory.duration and separation_k is not None and t - last_contact_t >= hold - 1e-9:
            break

    n = len(rec_t)
    times_rec = np.array(rec_t)
    ball_p, ball_v = np.array(rec["ball_p"]), np.array(rec["ball_v"])
    joint_q, joint_dq = np.array(rec["q"]), np.array(rec["dq"])
    q_ref_rec = np.array(rec["q_ref"])
    on_finger_a, on_robot_a = np.array(on_finger_l), np.array(on_robot_l)
    contacts = np.flatnonzero(on_robot_a)
    free_k = int(contacts[-1]) + 1 if contacts.size else 0
    released = separation_k is not None and free_k < n
    times_all, ball_p_all, ball_v_all = times_rec, ball_p, ball_v
    landing = np.full(3, math.nan)
    approach = math.nan
    if released:
        # From the first contact-free state on, the ball is a projectile: replace MuJoCo's
        # first-order integration with the exact path and extend it past the target height.
        p0, v0, t0 = ball_p[free_k].copy(), ball_v[free_k].copy(), times_rec[free_k]
        crossing = descending_crossing(p0, v0, float(target[2]))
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
        landing, approach = _crossing(times_all, ball_p_all, ball_v_all, float(target[2]))

    landed = bool(np.all(np.isfinite(landing)))
    nan3 = np.full(3, math.nan)
    t_sep = times_rec[separation_k] if separation_k is not None else math.nan
    sep_p = sep_v = plan_p_at = plan_v_at = track_p = track_v = nan3
    if separation_k is not None:
        sep_p, sep_v = ball_p[separation_k], ball_v[separation_k]
        t_in_plan = min(max(t_sep, 0.0), trajectory.duration)
        q_at, dq_at, _ = trajectory.at(t_in_plan)
        plan_p_at, plan_v_at = robot.object_state(q_at, dq_at)
        frame_p, frame_v = robot.object_state(joint_q[separation_k], joint_dq[separation_k])
        track_p, track_v = frame_p - plan_p_at, frame_v - plan_v_at

    release_xy = planned_p[:2]
    xy = landing[:2]
    in_motion = (times_rec >= 0.0) & (times_rec <= trajectory.duration)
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
        free_flight_time=times_rec[free_k] if released else math.nan,
        planned_release_time=release_time,
        release_position_error=sep_p - planned_p,
        release_velocity_error=sep_v - planned_v,
        release_slip_position=sep_p - plan_p_at,
        release_slip_velocity=sep_v - plan_v_at,
        tracking_error=float(np.max(np.abs(joint_q[in_motion] - q_ref_rec[in_motion]))) if in_motion.any() else 0.0,
        times=times_all,
        ball_positions=ball_p_all,
        ball_velocities=ball_v_all,
        joint_positions=joint_q,
        joint_velocities=joint_dq,
        joint_references=q_ref_rec,
        joint_torques=np.array(rec["tau"]),
        commanded_torques=np.array(rec["cmd"]),
        finger_positions=np.array(rec["fingers"]),
        finger_contact=on_finger_a,
        robot_contact=on_robot_a,
        limits=robot.limits,
        wall_time=_time.perf_counter() - started,
        release_timestep=fine,
        release_load=load,
        rig_push=rig_push,
        release_tracking_position=track_p,
        release_tracking_velocity=track_v,
        grip_friction_use=friction_use,
        grip_slip_time=gripper.slipped_at if gripper.slipped_at is not None else math.nan,
        perturbation=perturbation.describe(),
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
