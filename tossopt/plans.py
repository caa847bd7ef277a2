"""What a plan is: its release state, how it was solved, and the plan itself (value types).

A :class:`Plan` carries its own evidence (the independent checks' residuals, the solver's
report, the solution and multipliers) and can be saved and replayed (:meth:`Plan.save`,
:func:`tossopt.load_plan`). Plans are made by :mod:`tossopt.planning`.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .arrays import readonly as _readonly
from .errors import InvalidRequest

if TYPE_CHECKING:
    from .checks import PlanChecks
    from .export import ControllerTrajectory
    from .robot import Robot
    from .trajectory import ThrowTrajectory
    from .validation import AngleRequest


@dataclass(frozen=True)
class Release:
    """The state at the release instant.

    Attributes:
        q: (n,) joint positions [rad]. dq: (n,) joint velocities [rad/s].
        position: (3,) ball centre in the world frame [m]. velocity: (3,) [m/s].
        time: [s] from the start of the trajectory.
        fraction: λ, the release point's share of the stroke.
        throw_time: τ [s], with ``dq = (q_post − q_pre)/τ``.
    """

    q: np.ndarray
    dq: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    time: float
    fraction: float
    throw_time: float

    def __post_init__(self) -> None:
        joints = np.asarray(self.q).size
        for key, n in (("q", joints), ("dq", joints), ("position", 3), ("velocity", 3)):
            value = _readonly(getattr(self, key))
            if value.shape != (n,):
                raise ValueError(f"Release.{key} must have shape ({n},), got {value.shape}")
            object.__setattr__(self, key, value)

    @property
    def speed(self) -> float:
        """Ball speed at release [m/s]."""
        return float(np.linalg.norm(self.velocity))

    def __repr__(self) -> str:
        p = ", ".join(f"{v:.3f}" for v in self.position + 0.0)
        return (f"Release(at {self.time:.3f} s, {self.fraction:.0%} of the stroke, ball at ({p}) m, "
                f"{self.speed:.2f} m/s)")


@dataclass(frozen=True)
class SolverReport:
    """How the plan was found.

    Attributes:
        status: IPOPT's status of the solve that gave the plan (``Solved_Earlier`` for a throw solved
            while the search gathered a refusal's evidence).
        iterations: of the successful solve. starts_tried: starts used, the successful one included.
        warm_started: whether the caller's ``warm_start`` plan was the successful start.
        solve_time, total_time: optimiser time and the whole call [s].
        start: where the successful start came from (``"warm start"``, ``"table"``, ``"farthest throw"``, ...).
        rejected: why each earlier start failed: the solver's status, or the check that refused
            its solution (``"check failed: ..."``).
    """

    status: str
    iterations: int
    starts_tried: int
    warm_started: bool
    solve_time: float
    total_time: float
    start: str = ""
    rejected: tuple[str, ...] = ()

    def __repr__(self) -> str:
        return (f"SolverReport({self.status}, {self.iterations} iterations, start {self.start!r} "
                f"({self.starts_tried} tried), {self.total_time * 1e3:.1f} ms)")


@dataclass(frozen=True, eq=False)
class Plan:
    """A throw that passed every check.

    Attributes:
        target: (3,) [m]. release: the release state. flight_time: [s] from release to target.
        approach_angle: achieved angle at the target [rad], negative = descending.
        requested_angle: the request, as an :class:`AngleRequest`.
        landing: (3,) predicted crossing of the target height, descending [m].
        trajectory: the joint motion (``.at(t)``, ``.duration``).
        robot: the robot (model, limits) the plan was made with.
        stroke: ``"free"`` or ``"seed"``.
        checks: the independent checks' residuals. solver: how it was solved.
        solution: the optimiser's variable vector, and ``multipliers`` for warm starts.
        release_tightening: the share of the default finger cone and finger drift bound the
            throw was solved with: 1, or less where the default's ball would have grazed a finger
            on its way out (a warm start from this plan tries the same share first).
        acceleration_share: the share of the joints' acceleration limits the stroke's ramps were
            planned at: 1, or less where the full ramps' torques exceeded their limits.
    """

    target: np.ndarray
    release: Release
    flight_time: float
    approach_angle: float
    requested_angle: AngleRequest
    landing: np.ndarray
    trajectory: ThrowTrajectory
    robot: Robot
    stroke: str
    checks: PlanChecks
    solver: SolverReport
    solution: np.ndarray
    multipliers: dict[str, np.ndarray] = field(repr=False)
    release_tightening: float = 1.0
    acceleration_share: float = 1.0

    @property
    def heading(self) -> float:
        """Heading of the target from the robot base [rad]."""
        return math.atan2(self.target[1], self.target[0])

    def __repr__(self) -> str:
        t = ", ".join(f"{v:.3f}" for v in self.target + 0.0)
        return (f"Plan({self.robot.name}, {self.robot.limits.name} limits, {self.stroke} stroke: ({t}) m at "
                f"{math.degrees(self.approach_angle):.1f}°, release {self.release.speed:.2f} m/s at "
                f"{self.release.time:.3f} s, lands {self.checks.landing_error * 1e3:.3f} mm off)")

    def summary(self) -> str:
        """A few lines on the throw: where it goes, how it is released, how close to the limits."""
        c, r = self.checks, self.release
        t = ", ".join(f"{v:.3f}" for v in self.target + 0.0)
        return "\n".join([
            f"throw of {self.robot.name} ({self.robot.limits.name} limits, {self.stroke} stroke) to ({t}) m",
            f"  approach {math.degrees(self.approach_angle):.2f}° (asked {self.requested_angle.describe()}), "
            f"flight {self.flight_time:.3f} s, lands {c.landing_error * 1e3:.3f} mm off",
            f"  release at {r.time:.3f} s of {self.trajectory.duration:.3f} s, ball {r.speed:.2f} m/s",
            f"  peaks: joint speed {c.max_speed_ratio:.0%}, acceleration {c.max_acceleration_ratio:.0%}, "
            f"torque {c.max_torque_ratio:.0%} of the limits",
            f"  solved by {self.solver.status} in {self.solver.iterations} iterations "
            f"({self.solver.total_time * 1e3:.1f} ms, start: {self.solver.start})",
        ])

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready summary (SI units) that :meth:`load` can replay."""
        return {
            "robot": self.robot.name,
            "limits": self.robot.limits.name,
            "stroke": self.stroke,
            "target": self.target.tolist(),
            "approach_angle_request": list(self.requested_angle.bounds),
            "approach_angle": self.approach_angle,
            "flight_time": self.flight_time,
            "landing": self.landing.tolist(),
            "release": {
                "q": self.release.q.tolist(), "dq": self.release.dq.tolist(),
                "position": self.release.position.tolist(), "velocity": self.release.velocity.tolist(),
                "time": self.release.time, "fraction": self.release.fraction,
                "throw_time": self.release.throw_time,
            },
            "q_pre": self.trajectory.q_pre.tolist(),
            "q_post": self.trajectory.q_post.tolist(),
            "duration": self.trajectory.duration,
            "checks": self.checks.to_dict(),
            "solver": {"status": self.solver.status, "iterations": self.solver.iterations,
                       "starts_tried": self.solver.starts_tried, "warm_started": self.solver.warm_started,
                       "start": self.solver.start, "rejected": list(self.solver.rejected),
                       "solve_time": self.solver.solve_time, "total_time": self.solver.total_time},
            "solution": self.solution.tolist(),
            "multipliers": {k: v.tolist() for k, v in self.multipliers.items()},
            "release_tightening": self.release_tightening,
            "acceleration_share": self.acceleration_share,
        }

    def save(self, path: str | Path) -> None:
        """Write the plan as JSON, so that a case can be replayed with :func:`tossopt.load_plan`.

        Raises:
            InvalidRequest: the path cannot be written (a missing folder, a folder, no permission).
        """
        try:
            Path(path).write_text(json.dumps(self.to_dict(), indent=2))
        except OSError as exc:
            raise InvalidRequest(f"cannot write the plan to {str(path)!r}: {exc.strerror or exc}") from None

    def export(self, path: str | Path, *, rate_hz: float = 1000.0,
               opening_delay: float | None = None) -> ControllerTrajectory:
        """Write the trajectory for a robot controller: ``.csv``, ``.json``, ``.yaml`` (ROS 2
        ``JointTrajectory``) or ``.mcap`` (rosbag2), sampled at ``rate_hz`` [Hz] and checked safe
        first; the robot must rest at ``q_pre`` before it plays. See :func:`tossopt.export.export`."""
        from .export import export

        return export(self, path, rate_hz=rate_hz, opening_delay=opening_delay)
