"""One throw as sampled motion, from a Plan or a SimResult: what playback and figures draw.

A Plan gives the planned joint motion; the ball rides in the gripper until release and then
follows the ballistic path. A SimResult (anything with ``.times`` and ``.ball_positions``) gives
the simulated joint, finger and ball motion. The predicted arc and the release point come from
the plan: the result's ``.plan`` if it has one, a ``plan=`` passed alongside, or else the
planned joint motion the result recorded (``joint_references`` and ``planned_release_time``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import ballistics
from ..arrays import readonly as _readonly
from ..errors import InvalidRequest
from ..robot import Robot, load_robot

HOLD_AFTER_LANDING = 0.5
"""Time [s] the scene stays still after the ball lands, so a looping playback reads as one throw."""


def is_sim_result(obj: Any) -> bool:
    """Whether ``obj`` looks like a SimResult (duck-typed: it has ``.times`` and ``.ball_positions``)."""
    return hasattr(obj, "times") and hasattr(obj, "ball_positions")


def plan_of(plan_or_result: Any, plan: Any = None) -> Any:
    """The Plan behind a Plan or a SimResult: ``plan`` if given, else the result's ``.plan`` or None."""
    if plan is not None:
        return plan
    if is_sim_result(plan_or_result):
        return getattr(plan_or_result, "plan", None)
    return plan_or_result


def finger_opening(robot: Robot, times_after_release: np.ndarray) -> np.ndarray:
    """Planned finger positions [m] (each finger, from the centre line) around release.

    The fingers hold the ball (at its radius) until release, then open at the gripper's
    acceleration and speed limits up to the full stroke (:meth:`~tossopt.gripper.Gripper.opening`).

    Args:
        robot: the robot (its ``gripper`` facts and ``ball.radius`` are used).
        times_after_release: (N,) times [s] relative to the release instant.

    Returns:
        (N,) position [m] of each finger joint.
    """
    times = np.asarray(times_after_release, dtype=float)
    return np.array([robot.gripper.opening(robot.ball.radius, t) for t in times.ravel()]).reshape(times.shape)


def predicted_arc(position: np.ndarray, velocity: np.ndarray, flight_time: float, n: int = 80) -> np.ndarray:
    """(n, 3) points [m] of the ballistic path from a release state over ``flight_time`` [s]."""
    t = np.linspace(0.0, float(flight_time), n)
    return ballistics.position(position, velocity, t)


@dataclass(frozen=True, eq=False)
class ThrowMotion:
    """A throw sampled in time.

    Attributes:
        robot: the robot that throws.
        times: (N,) sample times [s] from the start of the stroke.
        joint_positions: (N, nq) arm configuration [rad].
        joint_velocities: (N, nq) arm joint velocities [rad/s].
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
    joint_velocities: np.ndarray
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
        nq = self.robot.nq
        for name, width in (("joint_positions", nq), ("joint_velocities", nq), ("finger_positions", 2),
                            ("ball_positions", 3)):
            value = _readonly(getattr(self, name))
            if value.shape != (n, width):
                raise InvalidRequest(f"{name} must have shape ({n}, {width}), got {value.shape}")
            object.__setattr__(self, name, value)
        for name in ("times", "release_position", "release_velocity", "target", "arc", "landing"):
            object.__setattr__(self, name, _readonly(getattr(self, name)))

    def __repr__(self) -> str:
        kind = "simulated" if self.simulated else "planned"
        target = ", ".join(f"{round(float(v), 2) + 0.0:.2f}" for v in self.target)
        return (f"ThrowMotion({self.robot.name}, {kind}, {len(self.times)} samples over {self.duration:.2f} s, "
                f"release at {self.release_time:.3f} s, target ({target}) m)")

    @property
    def duration(self) -> float:
        """Length of the motion [s]."""
        return float(self.times[-1] - self.times[0])

    def full_configurations(self) -> np.ndarray:
        """(N, 9) configurations of the robot's full model: arm joints, then both fingers."""
        return np.hstack([self.joint_positions, self.finger_positions])

    def resampled(self, rate: float) -> ThrowMotion:
        """The same motion at ``rate`` [Hz], by linear interpolation (for animations)."""
        if not rate > 0:
            raise InvalidRequest(f"rate must be positive, got {rate} Hz")
        t0, t1 = float(self.times[0]), float(self.times[-1])
        times = np.arange(t0, t1 + 0.5 / rate, 1.0 / rate)
        times[-1] = min(times[-1], t1)

        def interp(values: np.ndarray) -> np.ndarray:
            return np.column_stack([np.interp(times, self.times, col) for col in values.T])

        return ThrowMotion(
            robot=self.robot,
            times=times,
            joint_positions=interp(self.joint_positions),
            joint_velocities=interp(self.joint_velocities),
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
    q, dq, _, _ = trajectory.sample(np.clip(times, 0.0, trajectory.duration))
    dq[times > trajectory.duration] = 0.0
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
        joint_velocities=dq,
        finger_positions=np.column_stack([fingers, fingers]),
        ball_positions=ball,
        release_time=t_release,
        release_position=plan.release.position,
        release_velocity=plan.release.velocity,
        target=plan.target,
        arc=predicted_arc(plan.release.position, plan.release.velocity, flight),
        landing=getattr(plan, "landing", plan.target),
        simulated=False,
    )


def _hold_last(values: np.ndarray, n: int) -> np.ndarray:
    """Extend (M, k) samples to n rows by repeating the last (the arm rests after its motion)."""
    values = np.asarray(values, dtype=float)
    if len(values) >= n:
        return values[:n]
    return np.vstack([values, np.repeat(values[-1:], n - len(values), axis=0)])


def _robot_of(result: Any, plan: Any) -> Robot:
    if plan is not None:
        return plan.robot
    robot = getattr(result, "robot", None)
    if isinstance(robot, Robot):
        return robot
    limits = getattr(result, "limits", None)
    return load_robot("iiwa7", getattr(limits, "name", "datasheet"))


def _recorded_release(result: Any, robot: Robot) -> tuple[float, np.ndarray, np.ndarray, float]:
    """The planned release (time, position, velocity, flight time) from a result's own records."""
    t_release = float(result.planned_release_time)
    references = np.asarray(result.joint_references, dtype=float)
    times = np.asarray(result.times, dtype=float)[: len(references)]
    q = np.array([np.interp(t_release, times, col) for col in references.T])
    # The references sample a smooth planned trajectory finely: central differences give its velocity.
    dq = np.array([np.interp(t_release, times, col) for col in np.gradient(references, times, axis=0).T])
    position, velocity = robot.object_state(q, dq)
    crossing = ballistics.descending_crossing(position, velocity, float(np.asarray(result.target)[2]))
    flight = crossing.time if crossing is not None else 1.0
    return t_release, position, velocity, flight


def simulated_motion(result: Any, plan: Any = None) -> ThrowMotion:
    """The motion of a SimResult: its joints, fingers (the planned profile if absent) and ball.

    Joint and finger samples may stop before the ball's (the arm rests): the last is held.

    Args:
        result: a SimResult (``times``, ``ball_positions``, ``joint_positions``; optionally
            ``joint_velocities``, ``finger_positions``, ``landing``, ``plan``).
        plan: the Plan it simulated, if the result does not carry it.
    """
    plan = plan_of(result, plan)
    robot = _robot_of(result, plan)
    times = np.asarray(result.times, dtype=float)
    n = len(times)
    if plan is not None:
        t_release = float(plan.release.time)
        position, velocity = plan.release.position, plan.release.velocity
        flight, target = float(plan.flight_time), plan.target
    else:
        t_release, position, velocity, flight = _recorded_release(result, robot)
        target = result.target
    joints = np.asarray(result.joint_positions, dtype=float)
    joint_times = times[: len(joints)]
    velocities = getattr(result, "joint_velocities", None)
    if velocities is None or len(velocities) != len(joints):
        velocities = np.gradient(joints, joint_times, axis=0)
    velocities = np.vstack([velocities, np.zeros((n - len(joints), robot.nq))]) if len(joints) < n else velocities
    fingers = getattr(result, "finger_positions", None)
    if fingers is None:
        opening = finger_opening(robot, times - t_release)
        fingers = np.column_stack([opening, opening])
    ball = np.asarray(result.ball_positions, dtype=float)
    landing = np.asarray(getattr(result, "landing", ball[-1]), dtype=float)
    return ThrowMotion(
        robot=robot,
        times=times,
        joint_positions=_hold_last(joints, n),
        joint_velocities=velocities[:n],
        finger_positions=_hold_last(fingers, n),
        ball_positions=ball,
        release_time=t_release,
        release_position=position,
        release_velocity=velocity,
        target=target,
        arc=predicted_arc(position, velocity, flight),
        landing=landing if np.all(np.isfinite(landing)) else ball[-1],
        simulated=True,
    )


def reference_motion(result: Any, plan: Any = None) -> ThrowMotion:
    """The planned motion behind a SimResult, on the result's clock where it has no plan.

    With a plan (``plan=`` or ``result.plan``) this is ``planned_motion(plan)``; otherwise the
    result's ``joint_references`` with the planned ball path (held, then ballistic).
    """
    plan = plan_of(result, plan)
    if plan is not None:
        return planned_motion(plan)
    robot = _robot_of(result, None)
    t_release, position, velocity, flight = _recorded_release(result, robot)
    references = np.asarray(result.joint_references, dtype=float)
    times = np.asarray(result.times, dtype=float)[: len(references)]
    ball = np.array([robot.object_placement(q).translation for q in references])
    flying = times > t_release
    ball[flying] = ballistics.position(position, velocity, np.clip(times[flying] - t_release, 0.0, flight))
    opening = finger_opening(robot, times - t_release)
    return ThrowMotion(
        robot=robot,
        times=times,
        joint_positions=references,
        joint_velocities=np.gradient(references, times, axis=0),
        finger_positions=np.column_stack([opening, opening]),
        ball_positions=ball,
        release_time=t_release,
        release_position=position,
        release_velocity=velocity,
        target=result.target,
        arc=predicted_arc(position, velocity, flight),
        landing=result.target,
        simulated=False,
    )


def motion_of(plan_or_result: Any, plan: Any = None) -> ThrowMotion:
    """The ThrowMotion of a Plan or of a SimResult (duck-typed); ``plan`` helps a result without one.

    Raises:
        InvalidRequest: ``plan_or_result`` is none of them, or ``plan`` is not a plan.
    """
    if plan is not None and not hasattr(plan, "trajectory"):
        raise InvalidRequest(f"plan must be the Plan the result came from, got {type(plan).__name__}")
    if isinstance(plan_or_result, ThrowMotion):
        return plan_or_result
    if is_sim_result(plan_or_result):
        return simulated_motion(plan_or_result, plan)
    if not hasattr(plan_or_result, "trajectory"):
        raise InvalidRequest(f"expected a Plan, a SimResult or a ThrowMotion, got {type(plan_or_result).__name__}")
    return planned_motion(plan_or_result)
