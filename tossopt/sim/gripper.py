"""The WSG 50-like gripper: a grip command, a speed- and acceleration-limited opening, its delay.

The fingers are MuJoCo position servos limited to 40 N (see :mod:`tossopt.sim.scene`). The
servo cannot limit speed, so the gripper controller moves the servo set-point along a
trapezoidal profile: from the fingers' measured position, at most ``max_acceleration``
(5 m/s²) up to ``max_speed`` (0.42 m/s), to fully open. The grip command puts the set-point
``squeeze`` metres inside the ball, so the servo pushes with its full force limit.

:func:`measure_opening_delay` measures, in a test rig built from the same scene, how long the
ball stays in contact with the fingers after the open command — the delay the compensated
release controller subtracts — and how long the fingers take to open by 1 cm.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import math
from dataclasses import dataclass

import mujoco
import numpy as np

from ..ballistics import GRAVITY
from .control import ArmController
from .scene import Scene


@dataclass(frozen=True)
class GripperSettings:
    """Motion limits and grip of the gripper controller.

    Attributes:
        max_speed: finger speed limit [m/s] (WSG 50: 0.42).
        max_acceleration: finger acceleration limit [m/s²] (WSG 50: 5).
        open_position: finger joint value when fully open [m] (the 55 mm stroke per finger).
        squeeze: how far inside the ball surface the grip set-point lies [m]; with the servo's
            stiffness it must ask for more than the force limit so the grip saturates at it.
        command_period: the gripper accepts commands only on this clock [s]; 0 for every step.
            The seed's Drake gripper took commands at 20 Hz (0.05 s).
    """

    max_speed: float = 0.42
    max_acceleration: float = 5.0
    open_position: float = 0.055
    squeeze: float = 0.03
    command_period: float = 0.0

    def __post_init__(self) -> None:
        for name in ("max_speed", "max_acceleration", "open_position", "squeeze"):
            if getattr(self, name) <= 0:
                raise ValueError(f"gripper {name} must be positive, got {getattr(self, name)}")
        if self.command_period < 0:
            raise ValueError(f"command_period must be >= 0 s, got {self.command_period}")

    @classmethod
    def from_robot_facts(cls, gripper: dict[str, float], *, command_period: float = 0.0) -> GripperSettings:
        """Settings from ``Robot.gripper`` (the facts in ``robots/limits.json``)."""
        return cls(
            max_speed=float(gripper["max_speed"]),
            max_acceleration=float(gripper["max_acceleration"]),
            open_position=float(gripper["stroke_per_finger"]),
            command_period=command_period,
        )

    def next_command_time(self, t: float) -> float:
        """The first gripper clock tick at or after ``t`` [s]."""
        if self.command_period == 0:
            return t
        return math.ceil(t / self.command_period - 1e-9) * self.command_period


def opening_profile(elapsed: float, start: float, settings: GripperSettings) -> tuple[float, float, float]:
    """Finger set-point ``elapsed`` [s] after an open command, starting at rest from ``start`` [m].

    A trapezoid: constant acceleration up to the speed limit, cruise, stop at ``open_position``
    (the stop is abrupt; the servo's damping absorbs it and the ball is long gone by then).

    Returns:
        Position [m], velocity [m/s] and acceleration [m/s²] of the set-point.
    """
    a, v = settings.max_acceleration, settings.max_speed
    t_ramp = v / a
    if elapsed <= 0:
        travel, speed, acc = 0.0, 0.0, 0.0
    elif elapsed < t_ramp:
        travel, speed, acc = 0.5 * a * elapsed**2, a * elapsed, a
    else:
        travel, speed, acc = 0.5 * v * t_ramp + v * (elapsed - t_ramp), v, 0.0
    if start + travel >= settings.open_position:
        return settings.open_position, 0.0, 0.0
    return start + travel, speed, acc


class Gripper:
    """The gripper controller: holds the grip until told to open, then runs the opening profile.

    Args:
        scene: the scene whose finger servos it drives.
        settings: motion limits; defaults to the robot's facts.
    """

    def __init__(self, scene: Scene, settings: GripperSettings | None = None) -> None:
        self.scene = scene
        self.settings = settings or GripperSettings.from_robot_facts(scene.robot.gripper)
        self.grip_setpoint = scene.robot.ball.radius - self.settings.squeeze
        finger_body = scene.model.jnt_bodyid[scene.model.dof_jntid[scene.finger_dof[0]]]
        self.finger_mass = float(scene.model.body_mass[finger_body])
        self.requested_at: float | None = None
        self.opened_at: float | None = None
        self._start = np.zeros(2)

    def request_open(self, t: float) -> None:
        """Ask the gripper to open at time ``t`` [s]; it acts on its next clock tick."""
        if self.requested_at is None:
            self.requested_at = t

    @property
    def command_time(self) -> float | None:
        """When the opening actually starts [s] (the clock tick after the request), or ``None``."""
        if self.requested_at is None:
            return None
        return self.settings.next_command_time(self.requested_at)

    def update(self, t: float, data: mujoco.MjData) -> None:
        """Write the finger set-points for time ``t`` [s] into ``data.ctrl``."""
        start_time = self.command_time
        if start_time is None or t < start_time - 1e-12:
            data.ctrl[self.scene.finger_actuators] = self.grip_setpoint
            return
        if self.opened_at is None:
            self.opened_at = t
            self._start = np.array(data.qpos[self.scene.finger_qpos])
        elapsed = t - self.opened_at
        options = self.scene.options
        for k, actuator in enumerate(self.scene.finger_actuators):
            position, speed, acc = opening_profile(elapsed, self._start[k], self.settings)
            # A MuJoCo position servo damps the joint velocity, not the error's: shift the
            # set-point so the force is kp (r − q) + kv (ṙ − q̇) + m r̈ and the finger keeps to
            # its profile instead of lagging it by kv·ṙ/kp.
            data.ctrl[actuator] = position + (options.finger_kv * speed + self.finger_mass * acc) / options.finger_kp


@dataclass(frozen=True)
class OpeningDelay:
    """What the test rig measured.

    Attributes:
        separation: time from the open command until the ball touches neither finger [s].
        one_centimetre: time from the open command until the fingers have opened 1 cm more [s].
        grip_force: finger servo force while holding, per finger [N].
        held_drift: how far the ball moved relative to the gripper while held [m].
    """

    separation: float
    one_centimetre: float
    grip_force: float
    held_drift: float


def measure_opening_delay(
    scene: Scene,
    q: np.ndarray | None = None,
    *,
    settle: float = 0.3,
    settings: GripperSettings | None = None,
    max_time: float = 1.0,
    pull: float | None = None,
) -> OpeningDelay:
    """Measure the gripper's opening delay in a rig: the arm held still at ``q``, the ball gripped.

    The arm is held by the same computed-torque controller as in a throw; the ball is gripped for
    ``settle`` seconds, then the gripper is told to open and the simulation runs until the ball has
    left both fingers and the fingers have opened by 1 cm.

    By default the rig turns gravity to pull the ball out through the open end of the grasp (the
    gripper's +y axis), the way a planned throw's release sends it (the planner requires the ball
    to leave through the open side). With real gravity the delay would depend on the pose: a ball
    lying on a finger that opens at 5 m/s² < g rides down on it.

    Args:
        scene: the scene to measure in (its contact and servo settings are what is measured).
        q: (7,) arm configuration [rad]; default: the zero configuration (arm straight up).
        settle: grip time before the command [s].
        settings: gripper settings (a ``command_period`` is ignored: the command is on a tick).
        max_time: give up this long after the command [s].
        pull: acceleration [m/s²] pulling the ball out along the gripper's +y axis; default
            g (9.81). ``0`` keeps the world's gravity unchanged.

    Returns:
        The measured :class:`OpeningDelay`.

    Raises:
        RuntimeError: if the ball does not separate or the fingers do not open within ``max_time``.
    """
    q = np.zeros(7) if q is None else np.asarray(q, dtype=float)
    base = settings or GripperSettings.from_robot_facts(scene.robot.gripper)
    gripper = Gripper(scene, dataclasses.replace(base, command_period=0.0))
    arm = ArmController(scene)
    data = scene.make_data()
    scene.place(data, q)
    pull = GRAVITY if pull is None else float(pull)
    model = scene.model
    if pull > 0:
        # A private copy: the scene's own model must keep the world's gravity.
        model = copy.copy(scene.model)
        axis_y = data.site_xmat[scene.ball_site].reshape(3, 3)[:, 1]
        model.opt.gravity[:] = pull * axis_y
    dt = scene.timestep
    zeros = np.zeros(7)
    steps_settle = round(settle / dt)
    offset0 = _ball_in_gripper(scene, data)
    drift = 0.0
    t_sep = t_cm = None
    start_opening = None
    for k in range(steps_settle + round(max_time / dt)):
        t = k * dt
        if k == steps_settle:
            gripper.request_open(t)
            start_opening = float(np.mean(data.qpos[scene.finger_qpos]))
            grip_force = float(np.mean(np.abs(data.actuator_force[scene.finger_actuators])))
        gripper.update(t, data)
        arm.apply(data, q, zeros, zeros, holding=True)
        mujoco.mj_step(model, data)
        on_finger, _ = scene.ball_touches(data)
        if k < steps_settle:
            drift = max(drift, float(np.linalg.norm(_ball_in_gripper(scene, data) - offset0)))
            continue
        if t_sep is None and not on_finger:
            t_sep = t - steps_settle * dt
        if t_cm is None and start_opening is not None and \
                np.mean(data.qpos[scene.finger_qpos]) >= start_opening + 0.01:
            t_cm = t + dt - steps_settle * dt
        if t_sep is not None and t_cm is not None:
            return OpeningDelay(separation=t_sep, one_centimetre=t_cm, grip_force=grip_force,
                                held_drift=drift)
    raise RuntimeError(f"the gripper did not release the ball within {max_time} s of the open command")


@functools.lru_cache(maxsize=64)
def _cached_delay(scene: Scene, q_key: tuple[float, ...], settings: GripperSettings | None) -> OpeningDelay:
    return measure_opening_delay(scene, np.array(q_key), settings=settings)


def opening_delay(scene: Scene, q: np.ndarray | None = None,
                  settings: GripperSettings | None = None) -> OpeningDelay:
    """:func:`measure_opening_delay` in the default rig, cached per scene, configuration and settings."""
    key = tuple(np.round(np.zeros(7) if q is None else np.asarray(q, float), 6))
    return _cached_delay(scene, key, settings)


def _ball_in_gripper(scene: Scene, data: mujoco.MjData) -> np.ndarray:
    """The ball centre relative to the grasp site, in the site's frame [m]."""
    rotation = data.site_xmat[scene.ball_site].reshape(3, 3)
    offset = data.qpos[scene.ball_qpos : scene.ball_qpos + 3] - data.site_xpos[scene.ball_site]
    return np.asarray(rotation.T @ offset)
