"""One throw as sampled motion, from a Plan or a SimResult: what playback and figures draw.

A Plan gives the planned joint motion; the ball rides in the gripper until release and then
follows the ballistic path. A SimResult (anything with ``.times``, ``.ball_positions`` and
``.plan``) gives the simulated joint and ball motion; its plan still supplies the predicted
arc, the release point and the target.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import ballistics
from ..robot import Robot

HOLD_AFTER_LANDING = 0.5
"""Time [s] the scene stays still after the ball lands, so a looping playback reads as one throw."""


def _readonly(values: Any) -> np.ndarray:
    array = np.array(values, dtype=float)
    array.setflags(write=False)
    return array


def is_sim_result(obj: Any) -> bool:
    """Whether ``obj`` looks like a SimResult (duck-typed: ``.times``, ``.ball_positions``, ``.plan``)."""
    return all(hasattr(obj, name) for name in ("times", "ball_positions", "plan"))


def plan_of(plan_or_result: Any) -> Any:
    """The Plan behind a Plan or a SimResult."""
    return plan_or_result.plan if is_sim_result(plan_or_result) else plan_or_result


def finger_opening(robot: Robot, times_after_release: np.ndarray) -> np.ndarray:
    """Planned finger positions [m] (each finger, from the centre line) around release.

    The fingers hold the ball (at its radius) until release, then open at the gripper's
    acceleration and speed limits up to the full stroke: the WSG 50's own motion profile.

    Args:
        robot: the robot (its ``gripper`` facts and ``ball.radius`` are used).
        times_after_release: (N,) times [s] relative to the release instant.

    Returns:
        (N,) position [m] of each finger joint.
    """
    closed = robot.ball.radius
    stroke = float(robot.gripper.get("stroke_per_finger", 0.055))
    speed = float(robot.gripper.get("max_speed", 0.42))
    accel = float(robot.gripper.get("max_acceleration", 5.0))
    t = np.clip(np.asarray(times_after_release, dtype=float), 0.0, None)
    t_ramp = speed / accel
    ramped = np.where(t < t_ramp, 0.5 * accel * t**2, 0.5 * accel * t_ramp**2 + speed * (t - t_ramp))
    return np.minimum(closed + ramped, stroke)


def predicted_arc(plan: Any, n: int = 80) -> np.ndarray:
    """(n, 3) points [m] of the planned ballistic path from the release point to the landing."""
    t = np.linspace(0.0, float(plan.flight_time), n)
    return ballistics.position(plan.release.position, plan.release.velocity, t)


@dataclass(frozen=True, eq=False)
class ThrowMotion:
    """A throw sampled in time.

    Attributes:
        robot: the robot that throws.
        times: (N,) sample times [s] from the start of the stroke.
        joint_positions: (N, 7) arm configuration [rad].
        finger_positions: (N, 2) finger joint positions [m] (0 closed, 0.055 fully open).
        ball_positions: (N, 3) ball-centre position [m], world frame.
        release_time: [s]. release_position: (3,) [m]. release_velocity: (3,) [m/s].
        target: (3,) [m]. arc: (M, 3) predicted ballistic path [m], release to landing.
        landing: (3,) where the ball came down [m] (simulated, or planned for a Plan).
        simulated: True when the motion came from a simulation.
    """

    robot: Robot
    times: np.ndarray
    joint_positions: np.ndarray
    finger_positions: np.ndarray
    ball_positions: np.ndarray
    release_time: float
    release_position: np.ndarray
    release_velocity: np.ndarray
    target: np.ndarray
    arc: np.ndarray
    landing: np.ndarray
    simulated: bool

    def __post_init__(self) -> None:
        n = len(self.times)
        for name, width in (("joint_positions", 7), ("finger_positions", 2), ("ball_positions", 3)):
            value = _readonly(getattr(self, name))
            if value.shape != (n, width):
                raise ValueError(f"{name} must have shape ({n}, {width}), got {value.shape}")
            object.__setattr__(self, name, value)
        for name in ("times", "release_position", "release_velocity", "target", "arc", "landing"):
            object.__setattr__(self, name, _readonly(getattr(self, name)))

    @property
    def duration(self) -> float:
        """Length of the motion [s]."""
        return float(self.times[-1] - self.times[0])

    def full_configurations(self) -> np.ndarray:
        """(N, 9) configurations of the robot's full model: arm joints, then both fingers."""
        return np.hstack([self.joint_positions, self.finger_positions])

    def resampled(self, rate: float) -> ThrowMotion:
        """The same motion at ``rate`` [Hz], by linear interpolation (for animations)."""
        if rate <= 0:
            raise ValueError(f"rate must be positive, got {rate} Hz")
        t0, t1 = float(self.times[0]), float(self.times[-1])
        times = np.arange(t0, t1 + 0.5 / rate, 1.0 / rate)
        times[-1] = min(times[-1], t1)

        def interp(values: np.ndarray) -> np.ndarray:
            return np.column_stack([np.interp(times, self.times, col) for col in values.T])

        return ThrowMotion(
            robot=self.robot,
            times=times,
            joint_positions=interp(self.joint_positions),
            finger_positions=interp(self.finger_positions),
            ball_positions=interp(self.ball_positions),
            release_time=self.release_time,
            release_position=self.release_position,
            release_velocity=self.release_velocity,
            target=self.target,
            arc=self.arc,
            landing=self.landing,
            simulated=self.simulated,
        )


def planned_motion(plan: Any, dt: float = 1e-3, *, hold: float = HOLD_AFTER_LANDING) -> ThrowMotion:
    """Sample a Plan: joints from its trajectory, the ball in the hand and then in flight.

    Args:
        plan: a ``tossopt.Plan`` (or any object with the same fields).
        dt: sample spacing [s].
        hold: extra still time [s] after the later of the stroke's end and the landing.
    """
    robot: Robot = plan.robot
    trajectory = plan.trajectory
    t_release = float(trajectory.release_time)
    flight = float(plan.flight_time)
    end = max(float(trajectory.duration), t_release + flight) + hold
    times = np.unique(np.concatenate([np.arange(0.0, end, dt), [t_release, end]]))
    q, _, _, _ = trajectory.sample(np.clip(times, 0.0, trajectory.duration))
    ball = np.empty((len(times), 3))
    held = times <= t_release
    for k in np.flatnonzero(held):
        ball[k] = robot.object_placement(q[k]).translation
    flying = np.clip(times[~held] - t_release, 0.0, flight)
    ball[~held] = ballistics.position(plan.release.position, plan.release.velocity, flying)
    fingers = finger_opening(robot, times - t_release)
    return ThrowMotion(
        robot=robot,
        times=times,
        joint_positions=q,
        finger_positions=np.column_stack([fingers, fingers]),
        ball_positions=ball,
        release_time=t_release,
        release_position=plan.release.position,
        release_velocity=plan.release.velocity,
        target=plan.target,
        arc=predicted_arc(plan),
        landing=getattr(plan, "landing", plan.target),
        simulated=False,
    )


def simulated_motion(result: Any) -> ThrowMotion:
    """The motion of a SimResult: its joints, fingers (planned profile if absent) and ball."""
    plan = result.plan
    robot: Robot = plan.robot
    times = np.asarray(result.times, dtype=float)
    t_release = float(plan.trajectory.release_time)
    fingers = getattr(result, "finger_positions", None)
    if fingers is None:
        opening = finger_opening(robot, times - t_release)
        fingers = np.column_stack([opening, opening])
    ball = np.asarray(result.ball_positions, dtype=float)
    landing = getattr(result, "landing", None)
    return ThrowMotion(
        robot=robot,
        times=times,
        joint_positions=np.asarray(result.joint_positions, dtype=float),
        finger_positions=np.asarray(fingers, dtype=float),
        ball_positions=ball,
        release_time=t_release,
        release_position=plan.release.position,
        release_velocity=plan.release.velocity,
        target=plan.target,
        arc=predicted_arc(plan),
        landing=ball[-1] if landing is None else landing,
        simulated=True,
    )


def motion_of(plan_or_result: Any) -> ThrowMotion:
    """The ThrowMotion of a Plan or of a SimResult (duck-typed)."""
    if isinstance(plan_or_result, ThrowMotion):
        return plan_or_result
    if is_sim_result(plan_or_result):
        return simulated_motion(plan_or_result)
    return planned_motion(plan_or_result)
