"""The throw stroke in time: jerk-limited Ruckig segments along a straight joint-space line.

A throw is the line ``q(s) = q_pre + s (q_post − q_pre)`` for ``0 <= s <= 1``. The path
parameter ``s`` is moved by two Ruckig state-to-state segments: from rest at ``s = 0`` to the
release state ``(λ, 1/τ)`` with zero acceleration, then on to rest at ``s = 1``. Moving ``s``
(one degree of freedom) rather than the seven joints keeps the motion exactly on the line,
so the joint ranges hold along the whole motion whenever both ends are inside them (Ruckig's
community edition ignores position limits; the line makes it not matter). The path limits are
the tightest joint limits divided by each joint's share of the stroke.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import ruckig

from .errors import PlanCheckFailed
from .robot import Limits


@dataclass(frozen=True)
class PathLimits:
    """Limits on the path parameter ``s`` implied by joint limits and a stroke ``u`` [1/s^k]."""

    velocity: float
    acceleration: float
    jerk: float

    @classmethod
    def from_joint_limits(cls, limits: Limits, stroke: np.ndarray) -> PathLimits:
        share = np.maximum(np.abs(stroke), 1e-12)
        return cls(
            velocity=float(np.min(limits.velocity / share)),
            acceleration=float(np.min(limits.acceleration / share)),
            jerk=float(np.min(limits.jerk / share)),
        )


def ramp_distance(speed: float, acceleration: float, jerk: float) -> float:
    """Path length needed to go from rest to ``speed`` (zero final acceleration), or back.

    Uses ``speed²/(2a) + speed·a/(2j)``, exact when the acceleration limit is reached and an
    upper bound otherwise; the planner uses the same expression as a constraint.
    """
    return speed**2 / (2 * acceleration) + speed * acceleration / (2 * jerk)


class _Segment:
    """One 1-DOF Ruckig trajectory with vectorised sampling of its seven jerk phases."""

    def __init__(self, start: tuple[float, float], end: tuple[float, float], limits: PathLimits,
                 cruise_speed: float) -> None:
        inp = ruckig.InputParameter(1)
        inp.current_position, inp.current_velocity, inp.current_acceleration = [start[0]], [start[1]], [0.0]
        inp.target_position, inp.target_velocity, inp.target_acceleration = [end[0]], [end[1]], [0.0]
        # No faster than the release speed: extra path is covered cruising at it, as in the seed.
        inp.max_velocity = [cruise_speed * (1 + 1e-12)]
        inp.max_acceleration = [limits.acceleration]
        inp.max_jerk = [limits.jerk]
        self.trajectory = ruckig.Trajectory(1)
        try:
            result = ruckig.Ruckig(1).calculate(inp, self.trajectory)
        except RuntimeError as exc:  # RuckigError derives from RuntimeError
            raise PlanCheckFailed(f"Ruckig rejected the segment {start} -> {end}: {exc}") from exc
        if result != ruckig.Result.Working:
            raise PlanCheckFailed(f"Ruckig failed on the segment {start} -> {end}: {result}")
        profile = self.trajectory.profiles[0][0]
        if profile.brake.duration > 0:
            raise PlanCheckFailed("Ruckig needed a braking pre-profile: the segment starts beyond its limits")
        self.duration = float(self.trajectory.duration)
        self._t = np.concatenate([[0.0], np.cumsum(profile.t)])
        self._j = np.array(profile.j, dtype=float)
        self._a = np.array(profile.a, dtype=float)
        self._v = np.array(profile.v, dtype=float)
        self._p = np.array(profile.p, dtype=float)

    def sample(self, t: np.ndarray) -> tuple[np.ndarray, ...]:
        """(s, ṡ, s̈, s⃛) at times ``t`` in [0, duration]."""
        t = np.clip(t, 0.0, self.duration)
        k = np.clip(np.searchsorted(self._t, t, side="right") - 1, 0, 6)
        h = t - self._t[k]
        j, a, v, p = self._j[k], self._a[k], self._v[k], self._p[k]
        return (
            p + h * (v + h * (a / 2 + h * j / 6)),
            v + h * (a + h * j / 2),
            a + h * j,
            j,
        )


@dataclass(frozen=True, eq=False)
class ThrowTrajectory:
    """Joint motion of a throw: rest at ``q_pre``, release at ``release_time``, rest at ``q_post``.

    Attributes:
        q_pre, q_post: (7,) ends of the stroke [rad].
        release_fraction: λ, the release point's share of the stroke.
        throw_time: τ [s]: the release joint velocity is ``(q_post − q_pre)/τ``.
        release_time: [s] from the start. duration: [s].
    """

    q_pre: np.ndarray
    q_post: np.ndarray
    release_fraction: float
    throw_time: float
    path_limits: PathLimits
    segments: tuple[_Segment, _Segment]

    @classmethod
    def build(cls, q_pre: np.ndarray, q_post: np.ndarray, release_fraction: float, throw_time: float,
              limits: Limits) -> ThrowTrajectory:
        q_pre, q_post = np.array(q_pre, float), np.array(q_post, float)
        for a in (q_pre, q_post):
            a.setflags(write=False)
        path = PathLimits.from_joint_limits(limits, q_post - q_pre)
        speed = 1.0 / throw_time
        lam = float(release_fraction)
        ramp = _Segment((0.0, 0.0), (lam, speed), path, speed)
        stop = _Segment((lam, speed), (1.0, 0.0), path, speed)
        return cls(q_pre, q_post, lam, float(throw_time), path, (ramp, stop))

    @property
    def stroke(self) -> np.ndarray:
        return self.q_post - self.q_pre

    @property
    def release_time(self) -> float:
        return self.segments[0].duration

    @property
    def duration(self) -> float:
        return self.segments[0].duration + self.segments[1].duration

    def sample_path(self, times: np.ndarray) -> tuple[np.ndarray, ...]:
        """(s, ṡ, s̈, s⃛) at ``times`` [s] (any shape)."""
        times = np.asarray(times, dtype=float)
        first = times < self.release_time
        out = [np.empty_like(times) for _ in range(4)]
        for mask, segment, offset in ((first, self.segments[0], 0.0),
                                      (~first, self.segments[1], self.release_time)):
            for o, value in zip(out, segment.sample(times[mask] - offset)):
                o[mask] = value
        return tuple(out)

    def sample(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Joint (q, dq, ddq, dddq) at ``times`` [s]: arrays of shape ``times.shape + (7,)``."""
        s, ds, dds, ddds = (x[..., None] for x in self.sample_path(times))
        u = self.stroke
        return self.q_pre + s * u, ds * u, dds * u, ddds * u

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Joint position [rad], velocity [rad/s] and acceleration [rad/s²] at time ``t`` [s]."""
        if not 0.0 <= t <= self.duration + 1e-12:
            raise ValueError(f"t = {t} s is outside the trajectory [0, {self.duration:.4f}] s")
        q, dq, ddq, _ = self.sample(np.array([t]))
        return q[0], dq[0], ddq[0]

    def times(self, dt: float = 1e-3) -> np.ndarray:
        """Sample times every ``dt`` [s], with the release instant and the end included."""
        grid = np.arange(0.0, self.duration, dt)
        return np.unique(np.concatenate([grid, [self.release_time, self.duration]]))


def limit_violations(
    trajectory: ThrowTrajectory, limits: Limits, times: np.ndarray, tolerance: float = 1e-6
) -> list[str]:
    """Names of the joint limits exceeded at any of ``times``; empty when all hold."""
    q, dq, ddq, dddq = trajectory.sample(times)
    problems = []
    rel = 1 + tolerance
    checks = (
        ("position", np.any(q < limits.position_lower - tolerance, axis=0)
         | np.any(q > limits.position_upper + tolerance, axis=0)),
        ("velocity", np.any(np.abs(dq) > limits.velocity * rel, axis=0)),
        ("acceleration", np.any(np.abs(ddq) > limits.acceleration * rel, axis=0)),
        ("jerk", np.any(np.abs(dddq) > limits.jerk * rel, axis=0)),
    )
    for name, per_joint in checks:
        for joint in np.flatnonzero(per_joint):
            problems.append(f"{name} of A{joint + 1}")
    return problems
