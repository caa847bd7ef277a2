"""The gripper controller (any parallel gripper): a grip command, a speed- and acceleration-limited opening.

The fingers are MuJoCo position servos limited to the gripper's force (40 N for the WSG 50;
see :mod:`tossopt.sim.scene`). The servo cannot limit speed, so the gripper controller moves the servo set-point along a
trapezoidal profile: from the fingers' measured position, at most ``max_acceleration``
(5 m/s²) up to ``max_speed`` (0.42 m/s), to fully open. The grip command puts the set-point
``squeeze`` metres inside the ball, so the servo pushes with its full force limit; with a private
model (:meth:`Scene.private_model`) the grip also engages the scene's grip lock (stiction),
which lets go when the opening starts.

How long the ball takes to leave the opening fingers is measured in a rig
(:mod:`tossopt.sim.rig`, :mod:`tossopt.sim.delays`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from ..errors import InvalidRequest
from ..validation import finite_number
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
        units = {"max_speed": "[m/s]", "max_acceleration": "[m/s²]", "open_position": "[m]", "squeeze": "[m]",
                 "command_period": "[s]"}
        for name, unit in units.items():
            value = finite_number(getattr(self, name), f"gripper {name}", expected=f"a number {unit}")
            if value < 0 or (value == 0 and name != "command_period"):
                allowed = "0 or more" if name == "command_period" else "positive"
                raise InvalidRequest(f"gripper {name} must be {allowed} {unit}, got {value:g}")
            object.__setattr__(self, name, value)

    @classmethod
    def from_robot_facts(cls, gripper: Mapping[str, Any], *, command_period: float = 0.0) -> GripperSettings:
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


class GripperClock:
    """When a gripper controller opens: a request, acted on at the command clock's next tick
    plus a latency (the part every engine's gripper shares).

    Args:
        settings: motion limits, grip and command clock.
        latency: how long after its clock tick the opening really starts [s] (>= 0).
    """

    def __init__(self, settings: GripperSettings, latency: float = 0.0) -> None:
        if not latency >= 0 or not math.isfinite(latency):
            raise InvalidRequest(f"a gripper latency must be a finite number of seconds >= 0, got {latency}")
        self.settings = settings
        self.latency = float(latency)
        self.requested_at: float | None = None
        self.opened_at: float | None = None

    def request_open(self, t: float) -> None:
        """Ask the gripper to open at time ``t`` [s]; it acts on its next clock tick."""
        if self.requested_at is None:
            self.requested_at = t

    @property
    def command_time(self) -> float | None:
        """When the opening actually starts [s] (the clock tick after the request, plus any latency), or ``None``."""
        if self.requested_at is None:
            return None
        return self.settings.next_command_time(self.requested_at) + self.latency


class Gripper(GripperClock):
    """The gripper controller: holds the grip until told to open, then runs the opening profile.

    Args:
        scene: the scene whose finger servos it drives.
        settings: motion limits; defaults to the robot's facts.
        model: the simulation's own model (:meth:`Scene.private_model`), needed to engage the
            grip lock; with the default (``scene.model``) the ball is held by contacts alone.
        latency: how long after its clock tick the opening really starts [s] (>= 0): a gripper
            slower than its controller believes (:class:`tossopt.sim.perturb.Perturbation`).
    """

    def __init__(self, scene: Scene, settings: GripperSettings | None = None,
                 model: mujoco.MjModel | None = None, latency: float = 0.0) -> None:
        super().__init__(settings or GripperSettings.from_robot_facts(scene.robot.gripper), latency)
        self.scene = scene
        self.model = scene.model if model is None else model
        self.grip_setpoint = scene.robot.ball.radius - self.settings.squeeze
        finger_body = scene.model.jnt_bodyid[scene.model.dof_jntid[scene.finger_dof[0]]]
        self.finger_mass = float(scene.model.body_mass[finger_body])
        self.slipped_at: float | None = None
        self._start = np.zeros(2)

    def __repr__(self) -> str:
        state = ("holding" if self.requested_at is None else
                 f"open requested at {self.requested_at:.4f} s" if self.opened_at is None else
                 f"opened at {self.opened_at:.4f} s")
        return (f"Gripper({self.scene.robot.name}, {self.settings.max_speed:g} m/s, "
                f"{self.settings.max_acceleration:g} m/s², {state})")

    @property
    def can_lock(self) -> bool:
        """Whether this gripper models stiction with the scene's grip lock."""
        return self.scene.grip_lock >= 0 and self.model is not self.scene.model

    def grip(self, data: mujoco.MjData) -> None:
        """Close on the ball (placed by :meth:`Scene.place`) and engage the grip lock if there is one."""
        data.ctrl[self.scene.finger_actuators] = self.grip_setpoint
        if self.can_lock:
            self.scene.set_grip_lock(self.model, data, True)

    def check_stiction(self, t: float, data: mujoco.MjData) -> float:
        """After a step: release the lock if the grip's friction could not have held the ball.

        Returns:
            The share of the available friction the ball needed (:meth:`Scene.grip_friction_use`),
            NaN when the lock is not engaged.
        """
        if not (self.can_lock and self.scene.grip_locked(data)):
            return math.nan
        use = self.scene.grip_friction_use(data, self.model)
        if use > 1.0:
            self.slipped_at = t
            self.scene.set_grip_lock(self.model, data, False)
        return use

    def update(self, t: float, data: mujoco.MjData) -> None:
        """Write the finger set-points for time ``t`` [s] into ``data.ctrl``."""
        start_time = self.command_time
        if start_time is None or t < start_time - 1e-9:
            data.ctrl[self.scene.finger_actuators] = self.grip_setpoint
            return
        if self.opened_at is None:
            self.opened_at = t
            self._start = np.array(data.qpos[self.scene.finger_qpos])
            # The grip lets go: from here only the contacts hold the ball.
            if self.can_lock:
                self.scene.set_grip_lock(self.model, data, False)
        elapsed = t - self.opened_at
        options = self.scene.options
        for k, actuator in enumerate(self.scene.finger_actuators):
            position, speed, acc = opening_profile(elapsed, self._start[k], self.settings)
            # A MuJoCo position servo damps the joint velocity, not the error's: shift the
            # set-point so the force is kp (r − q) + kv (ṙ − q̇) + m r̈ and the finger keeps to
            # its profile instead of lagging it by kv·ṙ/kp.
            data.ctrl[actuator] = position + (options.finger_kv * speed + self.finger_mass * acc) / options.finger_kp
