"""Release controllers: when to tell the gripper to open.

* :class:`CompensatedRelease` (the default) opens early by the gripper's measured opening
  delay, so that the ball leaves the fingers at the planned release instant.
* :class:`LaunchAngleRelease` is the seed's controller (its ``GripperControllerUsingIiwaStateV3``):
  it opens when the launch angle of the ball's velocity, computed from the measured joint
  positions and velocities, passes the planned launch angle plus a threshold.
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np
import pinocchio as pin

from ..errors import InvalidRequest
from ..robot import Robot
from ..validation import finite_number


class ReleaseController(Protocol):
    """Decides, once per control step, whether to command the gripper open."""

    def should_open(self, t: float, q: np.ndarray, dq: np.ndarray) -> bool:
        """Whether to open at time ``t`` [s] given measured ``q`` [rad] and ``dq`` [rad/s] (nq,)."""
        ...


class CompensatedRelease:
    """Open at ``release_time − delay`` so the ball separates at ``release_time``.

    Args:
        release_time: planned release instant [s] from the start of the throw.
        delay: the gripper's effective release delay [s] (from :func:`tossopt.sim.measure_release`);
            negative when a learned correction says the ball leaves before the command's effect
            (:func:`tossopt.eval.correct_once`).
        timestep: the control step [s] around the open time; the command goes out on the step
            nearest it (:func:`tossopt.sim.simulate` puts a step exactly on it).
    """

    def __init__(self, release_time: float, delay: float, timestep: float) -> None:
        release_time = finite_number(release_time, "release_time", expected="a number [s]")
        delay = finite_number(delay, "an opening delay", expected="a number [s]")
        timestep = finite_number(timestep, "timestep", expected="a number [s]")
        if timestep <= 0:
            raise InvalidRequest(f"timestep must be positive [s], got {timestep:g}")
        self.open_time = release_time - delay
        self._half_step = 0.5 * timestep

    def __repr__(self) -> str:
        return f"CompensatedRelease(open at {self.open_time:.4f} s)"

    def should_open(self, t: float, q: np.ndarray, dq: np.ndarray) -> bool:
        return t >= self.open_time - self._half_step


def launch_angle(velocity: np.ndarray) -> float:
    """Angle [rad] of a velocity above the horizontal: ``atan2(v_z, |v_xy|)``."""
    return math.atan2(float(velocity[2]), math.hypot(float(velocity[0]), float(velocity[1])))


class LaunchAngleRelease:
    """The seed's launch-angle threshold controller, on measured joint state.

    The seed opened when ``launch_angle − planned_launch_angle > threshold``: on its stroke the
    ball's velocity turns upwards through the release, so a positive threshold releases later.
    A general stroke may turn the velocity either way; here the threshold is applied in the
    direction the planned launch angle moves at the planned release (``direction``), which is
    the seed's rule on the seed's stroke. Two departures, both needed off the seed's stroke:
    the angle is signed (the seed used ``|v_z|``, so it could not throw downwards), and the
    controller is armed only once the ball moves at ``arm_fraction`` of the planned release
    speed (a stroke that starts from rest has no launch direction at first; the seed's velocity
    step had one at once).

    Args:
        robot: gives the kinematics of the ball frame.
        planned_velocity: (3,) planned release velocity of the ball [m/s].
        threshold: [rad], the seed's −3°, 0°, +3°, +6°.
        direction: +1 if the launch angle grows through the planned release, −1 if it shrinks.
        arm_fraction: share of the planned release speed at which the controller arms.
    """

    def __init__(self, robot: Robot, planned_velocity: np.ndarray, threshold: float, direction: int,
                 arm_fraction: float = 0.1) -> None:
        if direction not in (-1, 1):
            raise InvalidRequest(f"direction must be +1 or -1, got {direction!r}")
        threshold = finite_number(threshold, "threshold", expected="a number [rad]")
        if abs(threshold) >= math.pi / 2:
            raise InvalidRequest(f"threshold is in radians and must lie within ±pi/2, got {threshold:g}")
        arm_fraction = finite_number(arm_fraction, "arm_fraction", expected="a number")
        if not 0 <= arm_fraction < 1:
            raise InvalidRequest(f"arm_fraction must lie in [0, 1), got {arm_fraction:g}")
        self.robot = robot
        self.planned_angle = launch_angle(planned_velocity)
        self.threshold = float(threshold)
        self.direction = direction
        self.arm_speed = arm_fraction * float(np.linalg.norm(planned_velocity))
        self._data = robot.model.createData()
        self.last_angle = math.nan

    def __repr__(self) -> str:
        return (f"LaunchAngleRelease(planned launch angle {math.degrees(self.planned_angle):.2f}°, threshold "
                f"{math.degrees(self.threshold):+.2f}°, direction {self.direction:+d})")

    def ball_velocity(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """World velocity [m/s] of the ball centre for joint state ``q``, ``dq``."""
        model, data = self.robot.model, self._data
        pin.forwardKinematics(model, data, q, dq)
        return np.asarray(
            pin.getFrameVelocity(model, data, self.robot.object_frame_id,
                                 pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).linear
        )

    def should_open(self, t: float, q: np.ndarray, dq: np.ndarray) -> bool:
        if t < 0:
            return False
        velocity = self.ball_velocity(q, dq)
        if np.linalg.norm(velocity) < self.arm_speed:
            return False
        self.last_angle = launch_angle(velocity)
        return self.direction * (self.last_angle - self.planned_angle) > self.threshold

    @classmethod
    def for_trajectory(cls, robot: Robot, trajectory: object, planned_velocity: np.ndarray,
                       threshold: float, arm_fraction: float = 0.1) -> LaunchAngleRelease:
        """Build the controller with ``direction`` read from the planned motion around release.

        Args:
            trajectory: has ``release_time`` [s] and ``at(t) -> (q, dq, ddq)``.
        """
        t_rel = float(trajectory.release_time)  # type: ignore[attr-defined]
        angles = []
        for t in (max(t_rel - 2e-3, 0.0), t_rel + 2e-3):
            q, dq, _ = trajectory.at(t)  # type: ignore[attr-defined]
            angles.append(launch_angle(robot.object_state(q, dq)[1]))
        direction = 1 if angles[1] >= angles[0] else -1
        return cls(robot, planned_velocity, threshold, direction, arm_fraction)
