"""The throw stroke in time: jerk-limited Ruckig segments along a straight joint-space line.

A throw is the line ``q(s) = q_pre + s (q_post − q_pre)`` for ``0 <= s <= 1``. The path
parameter ``s`` is moved by two Ruckig state-to-state segments: from rest at ``s = 0`` to the
release state ``(λ, 1/τ)`` with zero acceleration, then on to rest at ``s = 1``. Moving ``s``
(one degree of freedom) rather than every joint keeps the motion exactly on the line,
so the joint ranges hold along the whole motion whenever both ends are inside them (Ruckig's
community edition ignores position limits; the line makes it not matter). The path limits are
the tightest joint limits divided by each joint's share of the stroke.

Ruckig's own numbers are the truth here: the release state is read with its ``at_time`` and the
limit checks use its extrema (``position_extrema``, the profile's phase ends); many samples at
once come from one vectorised evaluation of its jerk phases (:meth:`ThrowTrajectory.sample_path`),
which the tests hold to ``at_time``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import NamedTuple, overload

import numpy as np
import ruckig

from .errors import InvalidRequest, PlanCheckFailed
from .robot import Limits
from .validation import finite_number

MAX_RATE_HZ = 100_000.0
"""Fastest sampling rate :meth:`ThrowTrajectory.sample` takes [Hz] (controllers run at 0.1–10 kHz)."""


class JointSamples(NamedTuple):
    """Joint states at given times, each of shape ``times.shape + (nq,)``: position ``q`` [rad],
    velocity ``dq`` [rad/s], acceleration ``ddq`` [rad/s²] and jerk ``dddq`` [rad/s³]."""

    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    dddq: np.ndarray


class RateSamples(NamedTuple):
    """Joint states at a controller's rate: the four fields of :class:`JointSamples` (N, nq), in
    the same order, then their ``times`` (N,) [s], ``k / rate_hz`` for ``k = 0 … N−1``."""

    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    dddq: np.ndarray
    times: np.ndarray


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


class Segment:
    """One 1-DOF Ruckig trajectory of the path parameter, and its extrema from Ruckig's profile."""

    def __init__(self, start: tuple[float, ...], end: tuple[float, ...], limits: PathLimits,
                 cruise_speed: float) -> None:
        """``start``, ``end``: ``(s, ṡ)`` or ``(s, ṡ, s̈)`` (zero acceleration if not given)."""
        inp = ruckig.InputParameter(1)
        inp.current_position, inp.current_velocity = [start[0]], [start[1]]
        inp.current_acceleration = [start[2] if len(start) > 2 else 0.0]
        inp.target_position, inp.target_velocity = [end[0]], [end[1]]
        inp.target_acceleration = [end[2] if len(end) > 2 else 0.0]
        # No faster than the release speed (or, where the path accelerates through the release,
        # than its overshoot): extra path is covered cruising at it, as in the seed.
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
        self.profile = self.trajectory.profiles[0][0]
        if self.profile.brake.duration > 0:
            raise PlanCheckFailed("Ruckig needed a braking pre-profile: the segment starts beyond its limits")
        self.duration = float(self.trajectory.duration)
        self.phase_starts = np.concatenate([[0.0], np.cumsum(self.profile.t)])
        """(8,) the start of each of Ruckig's seven jerk phases, and the end [s]."""

    def extrema(self) -> tuple[float, float, float, float, float]:
        """The smallest and largest ``s`` and the largest ``|ṡ|``, ``|s̈|``, ``|s⃛|`` over the whole
        segment, from Ruckig's profile: the jerk is constant in each phase and the acceleration
        linear, so both peak at a phase's ends (``profile.a``); the speed peaks at a phase's ends
        (``profile.v``) or where the acceleration crosses zero inside one, and ``s`` at
        Ruckig's ``position_extrema`` or where the speed crosses zero inside a phase of constant
        acceleration, which ``position_extrema`` (Ruckig 0.19) skips; both crossings are
        evaluated with ``at_time``."""
        profile, starts, at_time = self.profile, self.phase_starts, self.trajectory.at_time
        position = self.trajectory.position_extrema[0]
        positions, speeds = [position.min, position.max], [abs(v) for v in profile.v]
        for k, (a0, a1, v0, v1, jerk) in enumerate(zip(profile.a[:-1], profile.a[1:], profile.v[:-1],
                                                      profile.v[1:], profile.j)):
            if profile.t[k] <= 0:
                continue
            if a0 * a1 < 0:
                speeds.append(abs(at_time(float(starts[k]) - a0 / jerk)[1][0]))
            if jerk == 0 and v0 * v1 < 0:
                positions.append(at_time(float(starts[k]) - v0 / a0)[0][0])
        return (float(min(positions)), float(max(positions)), max(speeds), max(abs(a) for a in profile.a),
                max((abs(j) for j, t in zip(profile.j, profile.t) if t > 0), default=0.0))


@dataclass(frozen=True, eq=False)
class ThrowTrajectory:
    """Joint motion of a throw: rest at ``q_pre``, release at ``release_time``, rest at ``q_post``.

    Attributes:
        q_pre, q_post: (nq,) ends of the stroke [rad].
        release_fraction: λ, the release point's share of the stroke.
        throw_time: τ [s]: the release joint velocity is ``(q_post − q_pre)/τ``.
        release_time: [s] from the start. duration: [s].
        path_limits: the limits on ``s``. segments: the ramp to release and the stop after it.
    """

    q_pre: np.ndarray
    q_post: np.ndarray
    release_fraction: float
    throw_time: float
    path_limits: PathLimits
    segments: tuple[Segment, Segment]

    def __repr__(self) -> str:
        return (f"ThrowTrajectory({self.q_pre.size} joints, {self.duration:.3f} s, release at "
                f"{self.release_time:.3f} s, {self.release_fraction:.0%} of the stroke)")

    @classmethod
    def build(cls, q_pre: np.ndarray, q_post: np.ndarray, release_fraction: float, throw_time: float,
              limits: Limits, release_acceleration: float = 0.0) -> ThrowTrajectory:
        """The throw through the release at ``release_fraction`` of the stroke, at speed
        ``1/throw_time`` and path acceleration ``release_acceleration`` [1/s²] (a throw robust to
        the release instant accelerates through it; see :mod:`tossopt.planning.timing`)."""
        q_pre, q_post = np.array(q_pre, float), np.array(q_post, float)
        for a in (q_pre, q_post):
            a.setflags(write=False)
        path = PathLimits.from_joint_limits(limits, q_post - q_pre)
        speed = 1.0 / throw_time
        lam, push = float(release_fraction), float(release_acceleration)
        cruise = speed + push**2 / (2 * path.jerk) * (1 + 1e-3) if push else speed
        ramp = Segment((0.0, 0.0), (lam, speed, push), path, cruise)
        stop = Segment((lam, speed, push), (1.0, 0.0), path, cruise)
        return cls(q_pre, q_post, lam, float(throw_time), path, (ramp, stop))

    @functools.cached_property
    def stroke(self) -> np.ndarray:
        """(nq,) ``q_post − q_pre`` [rad] (read-only)."""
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
        """Both segments' 14 jerk phases on one clock, from Ruckig's profiles: their start times
        and the jerk, acceleration, velocity and position at each start (read-only)."""
        ramp, stop = self.segments
        phases = (np.concatenate([ramp.phase_starts[:7], self.release_time + stop.phase_starts[:7]]),
                  *(np.concatenate([getattr(ramp.profile, k)[:7], getattr(stop.profile, k)[:7]])
                    for k in ("j", "a", "v", "p")))
        for array in phases:
            array.setflags(write=False)
        return phases

    def sample_path(self, times: np.ndarray) -> tuple[np.ndarray, ...]:
        """(s, ṡ, s̈, s⃛) at ``times`` [s] (any shape; clipped to the trajectory).

        The one evaluation of the jerk phases' polynomials, for many samples at once (Ruckig's
        ``at_time`` takes a sample per call, several times longer for the checks' 1 ms samples);
        the tests hold it to ``at_time``."""
        starts, jerk, acc, vel, pos = self._phases
        t = np.clip(np.asarray(times, dtype=float), 0.0, self.duration)
        k = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, jerk.size - 1)
        h = t - starts[k]
        j, a, v, p = jerk[k], acc[k], vel[k], pos[k]
        return (p + h * (v + h * (a / 2 + h * j / 6)), v + h * (a + h * j / 2), a + h * j, j)

    @overload
    def sample(self, times: np.ndarray) -> JointSamples: ...

    @overload
    def sample(self, times: None = None, *, rate_hz: float) -> RateSamples: ...

    def sample(self, times: np.ndarray | None = None, *, rate_hz: float | None = None) -> JointSamples | RateSamples:
        """Joint (q, dq, ddq, dddq) at ``times`` [s], or at a controller's rate.

        Args:
            times: sample times [s], any shape (clipped to the trajectory).
            rate_hz: instead of ``times``: sample every ``1/rate_hz`` seconds from 0 (at rest at
                ``q_pre``) to the first tick at or after the end (:meth:`rate_times`); the arm has
                stopped by then, so that point is at rest at the end of the stroke, its velocity,
                acceleration and jerk exactly zero. A fixed-rate controller (the iiwa's FRI and
                libfranka at 1 kHz, UR's RTDE at 500 Hz) takes one point per tick.

        Returns:
            :class:`JointSamples` for ``times`` (arrays of shape ``times.shape + (nq,)``; a
            4-tuple, as before), :class:`RateSamples` (the same four, then the times) for ``rate_hz``.

        Raises:
            InvalidRequest: both or neither given, or a rate that is not a number in
                ``(0, MAX_RATE_HZ]`` Hz.
        """
        if times is not None and rate_hz is None:
            return JointSamples(*self.joint_state(self.sample_path(times)))
        if times is not None or rate_hz is None:
            raise InvalidRequest("sample() takes either times [s] or rate_hz [Hz], not both and not neither")
        grid = self.rate_times(rate_hz)
        s, ds, dds, ddds = (np.array(x) for x in self.sample_path(grid))
        stopped = grid >= self.duration
        s[stopped], ds[stopped], dds[stopped], ddds[stopped] = 1.0, 0.0, 0.0, 0.0
        return RateSamples(*self.joint_state((s, ds, dds, ddds)), grid)

    def rate_times(self, rate_hz: float) -> np.ndarray:
        """(N,) times ``k / rate_hz`` [s] for ``k = 0 … N−1``, the last the first at or after the
        end of the motion (less than one period after it).

        Raises:
            InvalidRequest: a rate that is not a number in ``(0, MAX_RATE_HZ]`` Hz.
        """
        rate = finite_number(rate_hz, "rate_hz", expected="a sampling rate [Hz]")
        if not 0 < rate <= MAX_RATE_HZ:
            raise InvalidRequest(f"rate_hz must be above 0 and at most {MAX_RATE_HZ:g} Hz, got {rate:g}")
        ticks = math.ceil(self.duration * rate)
        if ticks / rate < self.duration:  # duration * rate rounded down
            ticks += 1
        return np.arange(ticks + 1) / rate

    def joint_state(self, path: tuple[np.ndarray, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Joint (q, dq, ddq, dddq) from path samples (s, ṡ, s̈, s⃛) of :meth:`sample_path`."""
        u = self.stroke
        s, ds, dds, ddds = (x[..., None] for x in path)
        return self.q_pre + s * u, ds * u, dds * u, ddds * u

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Joint position [rad], velocity [rad/s] and acceleration [rad/s²] at time ``t`` [s]."""
        t = finite_number(t, "t", expected="a time in seconds")
        if not 0.0 <= t <= self.duration + 1e-12:
            raise InvalidRequest(f"t = {t:.6g} s is outside the trajectory [0, {self.duration:.4f}] s")
        q, dq, ddq, _ = self.sample(np.array([t]))
        return q[0], dq[0], ddq[0]

    def release_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint position [rad] and velocity [rad/s] where the ramp ends (the release), read off
        Ruckig's ramp with its own ``at_time``."""
        s, ds, _ = self.segments[0].trajectory.at_time(self.release_time)
        return self.q_pre + s[0] * self.stroke, ds[0] * self.stroke

    @functools.cached_property
    def path_extrema(self) -> tuple[tuple[float, float], tuple[float, float, float]]:
        """The smallest and largest ``s``, and the largest ``|ṡ|``, ``|s̈|``, ``|s⃛|`` over the whole
        motion, from Ruckig's extrema (:meth:`Segment.extrema`), not from samples."""
        ramp, stop = (segment.extrema() for segment in self.segments)
        return ((min(ramp[0], stop[0]), max(ramp[1], stop[1])),
                (max(ramp[2], stop[2]), max(ramp[3], stop[3]), max(ramp[4], stop[4])))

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
    """The limit ratios of every joint over the whole motion (from Ruckig's extrema,
    :attr:`ThrowTrajectory.path_extrema`), or over the samples at ``times`` (or the path samples
    ``path`` of :meth:`ThrowTrajectory.sample_path`, if already taken).

    On the straight line every joint's velocity, acceleration and jerk are the path's own times
    the joint's share of the stroke, so their peaks are the path's peaks times each share.
    """
    if path is None and times is None:
        return limit_ratios_of(trajectory, limits, *trajectory.path_extrema)
    if path is None:
        path = trajectory.sample_path(np.asarray(times))
    s, ds, dds, ddds = path
    return limit_ratios_of(trajectory, limits, (float(np.min(s)), float(np.max(s))),
                           tuple(float(np.max(np.abs(x))) for x in (ds, dds, ddds)))


def limit_ratios_of(trajectory: ThrowTrajectory, limits: Limits, path_range: tuple[float, float] | np.ndarray,
                    path_peaks: tuple[float, ...] | np.ndarray) -> LimitRatios:
    """:func:`limit_ratios` from the smallest and largest ``s`` and the largest ``|ṡ|``, ``|s̈|``,
    ``|s⃛|`` (of the whole motion, or of some samples)."""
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
    trajectory: ThrowTrajectory, limits: Limits, times: np.ndarray | None = None, tolerance: float = 1e-6,
    ratios: LimitRatios | None = None,
) -> list[str]:
    """Names of the joint limits exceeded anywhere on the motion (or at any of ``times``, or as
    ``ratios`` already found); empty when all hold.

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
