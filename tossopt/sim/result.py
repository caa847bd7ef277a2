"""SimResult: what a simulated throw did, measured the seed's way, with the evidence to trace a miss."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InvalidRequest
from ..robot import Limits

_ARRAYS = (
    "target", "landing", "release_position_error", "release_velocity_error", "release_slip_position",
    "release_slip_velocity", "times", "ball_positions", "ball_velocities", "joint_positions",
    "joint_velocities", "joint_references", "joint_torques", "commanded_torques", "finger_positions",
    "finger_contact", "robot_contact", "release_load", "rig_push", "release_tracking_position",
    "release_tracking_velocity",
)
_NAN3 = (math.nan, math.nan, math.nan)


def _point(values: np.ndarray, digits: int = 3) -> str:
    """``(x, y, z)`` rounded, without ``-0.000`` (a rounded negative zero reads as a sign)."""
    return "(" + ", ".join(f"{round(float(v), digits) + 0.0:.{digits}f}" for v in values) + ")"


@dataclass(frozen=True, eq=False)
class SimResult:
    """One simulated throw.

    Times are on the throw's clock: 0 at the start of the motion, negative while settling.

    Attributes:
        target: (3,) the plan's target [m].
        planned_approach_angle: the plan's approach angle [rad].
        landing: (3,) where the ball crosses the target height going down [m] (the seed's last
            sample above it, interpolated); NaN if it never does.
        approach_angle: angle of the ball's velocity there [rad], negative when descending.
        xy_error: horizontal distance from landing to target [m].
        range_error: signed: landing's horizontal distance from the planned release point minus
            the target's [m]; positive means the throw went long.
        angle_error: ``approach_angle − planned_approach_angle`` [rad].
        heading_error: the seed's φ error, ``atan2(ŷ, x̂) − atan2(y_t, x_t)`` from the base [rad].
        released: whether the ball left the fingers and flew free of the robot.
        landed: whether a landing was found (the path crosses the target height going down).
        release_mode: ``"compensated"`` or ``"seed"``. threshold: the seed controller's [rad].
        opening_delay: the delay the compensated controller used [s] (NaN for ``"seed"``): the
            effective release delay measured by the release rig for this plan's release
            (:func:`tossopt.sim.measure_release`), unless given.
        open_command_time: when the fingers started to open [s].
        separation_time: first sample after that with no ball–finger contact [s].
        free_flight_time: first sample after the ball's last contact with the robot [s].
        planned_release_time: the plan's release instant [s].
        release_position_error, release_velocity_error: (3,) ball state at separation minus the
            plan's release state [m], [m/s] (tracking, slip and timing together).
        release_slip_position, release_slip_velocity: (3,) ball state at separation minus the
            planned ball state at that same instant (tracking and slip, without timing).
        tracking_error: largest joint error during the motion [rad].
        times: (N,) sample times [s]: ``dt`` apart, ``release_timestep`` apart in the release
            window (see :func:`tossopt.sim.simulate`). ball_positions, ball_velocities: (N, 3) [m], [m/s];
            MuJoCo's while the ball touches the robot, the closed-form flight after.
        joint_positions, joint_velocities, joint_references: (M, nq) for ``times[:M]`` (M <= N):
            measured and planned arm state [rad], [rad/s].
        joint_torques: (M, nq) torques applied [N·m]. commanded_torques: (M, nq) before clipping.
        finger_positions: (M, 2) finger joint values [m].
        finger_contact, robot_contact: (M,) whether the ball touched a finger / any robot geom.
        limits: the limits the throw was simulated under.
        wall_time: seconds this simulation took.
        release_timestep: the physics step in the release window [s] (``times`` are ``dt``
            apart outside it and this far apart inside).
        release_load: (3,) planned acceleration of the ball relative to the grasp frame just
            after release, grasp frame (x finger normal, y out of the palm) [m/s²].
        rig_push: (3,) sideways exit velocity the release rig measured under that load, grasp
            frame [m/s] (NaN unless the delay was measured): what no timing can compensate.
        release_tracking_position, release_tracking_velocity: (3,) grasp frame state from the
            measured joints at separation minus the planned one at that instant [m], [m/s]:
            the arm's share of ``release_slip_*``; the rest is the ball moving in the fingers.
        grip_friction_use: largest share of the pads' friction the held ball needed [-] (above 1
            the grip lock lets go and the ball slips; NaN/0 without a lock).
        grip_slip_time: when the grip lock let go because friction could not hold [s], or NaN.
        perturbation: what the simulated cell did differently (:meth:`Perturbation.describe`);
            joint positions and velocities are the true ones, not the noisy measurements.
    """

    target: np.ndarray
    planned_approach_angle: float
    landing: np.ndarray
    approach_angle: float
    xy_error: float
    range_error: float
    angle_error: float
    heading_error: float
    released: bool
    landed: bool
    release_mode: str
    threshold: float
    opening_delay: float
    open_command_time: float
    separation_time: float
    free_flight_time: float
    planned_release_time: float
    release_position_error: np.ndarray
    release_velocity_error: np.ndarray
    release_slip_position: np.ndarray
    release_slip_velocity: np.ndarray
    tracking_error: float
    times: np.ndarray
    ball_positions: np.ndarray
    ball_velocities: np.ndarray
    joint_positions: np.ndarray
    joint_velocities: np.ndarray
    joint_references: np.ndarray
    joint_torques: np.ndarray
    commanded_torques: np.ndarray
    finger_positions: np.ndarray
    finger_contact: np.ndarray
    robot_contact: np.ndarray
    limits: Limits
    wall_time: float
    release_timestep: float = math.nan
    release_load: np.ndarray = _NAN3  # type: ignore[assignment]
    rig_push: np.ndarray = _NAN3  # type: ignore[assignment]
    release_tracking_position: np.ndarray = _NAN3  # type: ignore[assignment]
    release_tracking_velocity: np.ndarray = _NAN3  # type: ignore[assignment]
    grip_friction_use: float = math.nan
    grip_slip_time: float = math.nan
    perturbation: str = "none"

    def __post_init__(self) -> None:
        for name in _ARRAYS:
            array = np.array(getattr(self, name))
            array.setflags(write=False)
            object.__setattr__(self, name, array)
        n, m = len(self.times), len(self.joint_positions)
        if self.ball_positions.shape != (n, 3) or m > n:
            raise InvalidRequest(f"inconsistent sample counts: {n} times, {self.ball_positions.shape} ball, "
                             f"{m} joint samples")

    def __repr__(self) -> str:
        if self.landed:
            outcome = (f"landed at {_point(self.landing)} m, xy error {100 * self.xy_error:.2f} cm, "
                       f"angle error {math.degrees(self.angle_error):+.2f}°")
        else:
            outcome = f"no landing (released={self.released})"
        perturbed = "" if self.perturbation == "none" else f", perturbation: {self.perturbation}"
        return (f"SimResult(target {_point(self.target)} m, {self.release_mode} release: {outcome}, "
                f"{len(self.times)} samples{perturbed})")

    @property
    def joint_times(self) -> np.ndarray:
        """(M,) the times [s] of the joint samples."""
        return self.times[: len(self.joint_positions)]

    @property
    def release_time_error(self) -> float:
        """``separation_time − planned_release_time`` [s]."""
        return self.separation_time - self.planned_release_time

    @property
    def max_torque_ratio(self) -> np.ndarray:
        """(nq,) largest applied ``|τ|`` over the effort limit, per joint."""
        return np.max(np.abs(self.joint_torques), axis=0) / self.limits.effort

    @property
    def max_speed_ratio(self) -> np.ndarray:
        """(nq,) largest measured ``|dq|`` over the velocity limit, per joint."""
        return np.max(np.abs(self.joint_velocities), axis=0) / self.limits.velocity

    def limit_violations(self, tolerance: float = 0.01) -> list[str]:
        """Joint limits the simulated arm exceeded by more than ``tolerance`` (relative).

        Position ranges are checked with ``tolerance`` radians of slack, speeds and torques with
        ``1 + tolerance`` times the limit.
        """
        problems = []
        q = self.joint_positions
        low = np.any(q < self.limits.position_lower - tolerance, axis=0)
        high = np.any(q > self.limits.position_upper + tolerance, axis=0)
        for j in np.flatnonzero(low | high):
            problems.append(f"position of A{j + 1}")
        for j in np.flatnonzero(self.max_speed_ratio > 1 + tolerance):
            problems.append(f"velocity of A{j + 1} ({self.max_speed_ratio[j]:.3f}× the limit)")
        for j in np.flatnonzero(self.max_torque_ratio > 1 + tolerance):
            problems.append(f"torque of A{j + 1} ({self.max_torque_ratio[j]:.3f}× the limit)")
        return problems

    def summary(self) -> str:
        """One line: errors in cm and degrees, release timing in ms."""
        if not self.landed:
            return f"no landing (released={self.released})"
        return (
            f"xy {100 * self.xy_error:.2f} cm, angle {math.degrees(self.angle_error):+.3f}°, "
            f"φ {math.degrees(self.heading_error):+.4f}°, release Δt {1e3 * self.release_time_error:+.1f} ms, "
            f"|Δp| {1e3 * np.linalg.norm(self.release_position_error):.1f} mm, "
            f"|Δv| {1e3 * np.linalg.norm(self.release_velocity_error):.0f} mm/s"
        )

    def save(self, path: str | Path) -> None:
        """Write the result to an ``.npz`` file (the limits' name is kept; reload with :meth:`load`)."""
        values: dict[str, Any] = {}
        for f in fields(self):
            value = getattr(self, f.name)
            values[f.name] = value.name if f.name == "limits" else value
        np.savez_compressed(Path(path), **values)

    @classmethod
    def load(cls, path: str | Path, robot: str = "iiwa7") -> SimResult:
        """Read a result written by :meth:`save`."""
        with np.load(Path(path), allow_pickle=False) as stored:
            values: dict[str, Any] = {}
            for f in fields(cls):
                if f.name not in stored.files:  # written before the field existed
                    continue
                value = stored[f.name]
                values[f.name] = value if f.name in _ARRAYS else value.item()
        values["limits"] = Limits.load(robot, str(values["limits"]))
        return cls(**values)
