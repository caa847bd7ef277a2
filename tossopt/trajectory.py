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

import functools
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
        # The phases' start times and their jerk, acceleration, velocity and position at each start
        # (one conversion: the last three have an entry for the end too).
        times = [0.0]
        for t in profile.t:
            times.append(times[-1] + t)
        table = np.array([times, [*profile.j, 0.0], profile.a, profile.v, profile.p], dtype=float)
        self._t, self._j, self._a, self._v, self._p = table
        self._j = self._j[:7]

    @functools.cached_property
    def phase_table(self) -> np.ndarray:
        """(36,) the 8 phase start times, then the jerk, acceleration, velocity and position at
        the start of each of the 7 phases: what compiled code evaluates the segment from (as
        :meth:`sample` does)."""
        return np.concatenate([self._t, self._j[:7], self._a[:7], self._v[:7], self._p[:7]])

    @functools.cached_property
    def phase_address(self) -> int:
        """Where :attr:`phase_table` is in memory, for compiled code (it lives as long as the segment)."""
        return int(self.phase_table.ctypes.data)

    def end_state(self) -> tuple[float, float]:
        """(s, ṡ) at the end: the last jerk phase's polynomials at ``duration`` (as :meth:`sample`)."""
        h = self.duration - float(self._t[6])
        j, a, v, p = (float(x[6]) for x in (self._j, self._a, self._v, self._p))
        return p + h * (v + h * (a / 2 + h * j / 6)), v + h * (a + h * j / 2)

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

    @functools.cached_property
    def stroke(self) -> np.ndarray:
        """(7,) ``q_post − q_pre`` [rad] (read-only)."""
        u = self.q_post - self.q_pre
        u.setflags(write=False)
        return u

    @property
    def release_time(self) -> float:
        return self.segments[0].duration

    @property
    def duration(self) -> float:
        return self.segments[0].duration + self.segments[1].duration

    @functools.cached_property
    def _phases(self) -> tuple[np.ndarray, ...]:
        """Both segments' jerk phases on one clock: start times (15,) and (j, a, v, p) at each start."""
        ramp, stop = self.segments
        return (np.concatenate([ramp._t[:-1], self.release_time + stop._t]),
                *(np.concatenate([getattr(ramp, k)[:7], getattr(stop, k)[:7]]) for k in ("_j", "_a", "_v", "_p")))

    @functools.cached_property
    def phase_table(self) -> np.ndarray:
        """(70,) :attr:`_phases` in one array for compiled code: the 14 phases' start times, then
        their jerk, acceleration, velocity and position at the start."""
        starts, jerk, acc, vel, pos = self._phases
        return np.concatenate([starts[:jerk.size], jerk, acc, vel, pos])

    @functools.cached_property
    def phase_address(self) -> int:
        """Where :attr:`phase_table` is in memory (it lives as long as the trajectory)."""
        return int(self.phase_table.ctypes.data)

    def sample_path(self, times: np.ndarray) -> tuple[np.ndarray, ...]:
        """(s, ṡ, s̈, s⃛) at ``times`` [s] (any shape; clipped to the trajectory)."""
        starts, jerk, acc, vel, pos = self._phases
        t = np.clip(np.asarray(times, dtype=float), 0.0, self.duration)
        k = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, jerk.size - 1)
        h = t - starts[k]
        j, a, v, p = jerk[k], acc[k], vel[k], pos[k]
        return (p + h * (v + h * (a / 2 + h * j / 6)), v + h * (a + h * j / 2), a + h * j, j)

    def sample(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Joint (q, dq, ddq, dddq) at ``times`` [s]: arrays of shape ``times.shape + (7,)``."""
        return self.joint_state(self.sample_path(times))

    def joint_state(self, path: tuple[np.ndarray, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Joint (q, dq, ddq, dddq) from path samples (s, ṡ, s̈, s⃛) of :meth:`sample_path`."""
        u = self.stroke
        s, ds, dds, ddds = (x[..., None] for x in path)
        return self.q_pre + s * u, ds * u, dds * u, ddds * u

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Joint position [rad], velocity [rad/s] and acceleration [rad/s²] at time ``t`` [s]."""
        if not 0.0 <= t <= self.duration + 1e-12:
            raise ValueError(f"t = {t} s is outside the trajectory [0, {self.duration:.4f}] s")
        q, dq, ddq, _ = self.sample(np.array([t]))
        return q[0], dq[0], ddq[0]

    def release_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint position [rad] and velocity [rad/s] where the ramp ends (the release), read off Ruckig's ramp."""
        s, ds = self.segments[0].end_state()
        return self.q_pre + s * self.stroke, ds * self.stroke

    def times(self, dt: float = 1e-3) -> np.ndarray:
        """Sample times every ``dt`` [s], with the release instant and the end included."""
        grid = np.arange(0.0, self.duration, dt)  # all below the duration, which comes last
        k = int(np.searchsorted(grid, self.release_time))
        if (k < grid.size and grid[k] == self.release_time) or self.release_time >= self.duration:
            return np.append(grid, self.duration)
        return np.concatenate([grid[:k], [self.release_time], grid[k:], [self.duration]])


@dataclass(frozen=True)
class LimitRatios:
    """Per joint, the largest |value| / limit over a set of samples (1 = at the limit).

    ``position`` is the largest excursion beyond the middle of the range relative to the half
    range (1 = at a stop)."""

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray


def limit_ratios(trajectory: ThrowTrajectory, limits: Limits, times: np.ndarray | None = None, *,
                 path: tuple[np.ndarray, ...] | None = None) -> LimitRatios:
    """The limit ratios of every joint over the samples at ``times`` (or the path samples ``path``
    of :meth:`ThrowTrajectory.sample_path`, if already taken).

    On the straight line every joint's velocity, acceleration and jerk are the path's own times
    the joint's share of the stroke, so the maxima over the samples are the path's maxima times
    each share: the same numbers as sampling the seven joints, for a fraction of the work.
    """
    if path is None:
        if times is None:
            raise ValueError("limit_ratios needs times or path samples")
        path = trajectory.sample_path(times)
    s, ds, dds, ddds = path
    return limit_ratios_of(trajectory, limits, (float(np.min(s)), float(np.max(s))),
                           tuple(float(np.max(np.abs(x))) for x in (ds, dds, ddds)))


def limit_ratios_of(trajectory: ThrowTrajectory, limits: Limits, path_range: tuple[float, float] | np.ndarray,
                    path_peaks: tuple[float, ...] | np.ndarray) -> LimitRatios:
    """:func:`limit_ratios` from the samples' smallest and largest ``s`` and largest ``|ṡ|``,
    ``|s̈|``, ``|s⃛|`` (what a pass over the samples keeps: :class:`tossopt.dynamics.LineSamples`)."""
    u = np.abs(trajectory.stroke)
    middle = 0.5 * (limits.position_upper + limits.position_lower)
    half = 0.5 * (limits.position_upper - limits.position_lower)
    ends = trajectory.q_pre + np.array([[path_range[0]], [path_range[1]]]) * trajectory.stroke  # q is linear in s
    speed, acceleration, jerk = (float(x) for x in path_peaks)
    return LimitRatios(
        position=np.max(np.abs(ends - middle), axis=0) / half,
        velocity=speed * u / limits.velocity,
        acceleration=acceleration * u / limits.acceleration,
        jerk=jerk * u / limits.jerk,
    )


def limit_violations(
    trajectory: ThrowTrajectory, limits: Limits, times: np.ndarray | None, tolerance: float = 1e-6,
    ratios: LimitRatios | None = None,
) -> list[str]:
    """Names of the joint limits exceeded at any of ``times`` (or as ``ratios`` already found);
    empty when all hold.

    ``tolerance`` is absolute for positions [rad] and relative for the rest."""
    r = ratios or limit_ratios(trajectory, limits, times)
    half = 0.5 * (limits.position_upper - limits.position_lower)
    checks = (
        ("position", r.position > 1 + tolerance / half),
        ("velocity", r.velocity > 1 + tolerance),
        ("acceleration", r.acceleration > 1 + tolerance),
        ("jerk", r.jerk > 1 + tolerance),
    )
    return [f"{name} of A{joint + 1}" for name, per_joint in checks for joint in np.flatnonzero(per_joint)]
