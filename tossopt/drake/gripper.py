"""The gripper controller in the Drake cell: the MuJoCo rig's, writing PD set-points instead of MuJoCo controls.

The same grip (the set-point ``squeeze`` inside the ball, so the 40 N force limit saturates), the
same trapezoidal opening (:func:`tossopt.sim.gripper.opening_profile`: 5 m/s² up to 0.42 m/s), the
same command clock. The opening starts at the ball's surface (``DrakeSettings.opening_start``),
where MuJoCo's fingers are when they open: the grip presses Drake's compliant fingers 0.8 mm into
the ball, and a profile from there would pull them back onto the leaving ball. The finger servos
are Drake PD actuators, whose force is ``kp (q_d − q) + kd (v_d − v) + u_ff`` clipped at the force
limit: the profile's position and speed are the set-point and the finger's mass times its
acceleration the feed-forward, the force the MuJoCo scene's shifted servo set-point gives.
"""

from __future__ import annotations

import numpy as np

from ..sim.gripper import GripperClock, GripperSettings, opening_profile
from .cell import DrakeCell


class DrakeGripper(GripperClock):
    """Holds the grip until told to open, then runs the opening profile (as :class:`tossopt.sim.Gripper`).

    Args:
        cell: the Drake cell whose finger servos it drives.
        settings: motion limits and grip.
        latency: how long after its clock tick the opening really starts [s] (>= 0).
    """

    def __init__(self, cell: DrakeCell, settings: GripperSettings, latency: float = 0.0) -> None:
        super().__init__(settings, latency)
        self.cell = cell
        self.grip_setpoint = cell.robot.ball.radius - settings.squeeze
        self.finger_mass = float(cell.plant.get_body(cell.finger_bodies[0]).default_mass())
        self.slipped_at: float | None = None  # the Drake cell has no grip lock to slip from
        self._start = np.zeros(2)

    def __repr__(self) -> str:
        state = ("holding" if self.requested_at is None else
                 f"open requested at {self.requested_at:.4f} s" if self.opened_at is None else
                 f"opened at {self.opened_at:.4f} s")
        return f"DrakeGripper({self.settings.max_speed:g} m/s, {self.settings.max_acceleration:g} m/s², {state})"

    def update(self, t: float, fingers: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The finger servos' set-points at ``t`` [s], from the measured finger positions (2,) [m].

        Returns:
            Desired positions (2,) [m], desired velocities (2,) [m/s] and feed-forward forces (2,) [N].
        """
        start_time = self.command_time
        if start_time is None or t < start_time - 1e-9:
            return np.full(2, self.grip_setpoint), np.zeros(2), np.zeros(2)
        if self.opened_at is None:
            self.opened_at = t
            self._start = np.array(fingers, dtype=float)
            if self.cell.settings.opening_start == "surface":
                self._start = np.maximum(self._start, self.cell.robot.ball.radius)
        profile = [opening_profile(t - self.opened_at, float(start), self.settings) for start in self._start]
        position, speed, acc = (np.array(values) for values in zip(*profile))
        return position, speed, self.finger_mass * acc
