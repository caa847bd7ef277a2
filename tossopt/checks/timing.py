"""How far the landing moves when the ball leaves a little early or late.

The fingers let go at an instant known only to within the gripper's jitter. A ball that leaves
``δ`` after the planned release flies from the hand's state at ``t_r + δ`` (Pinocchio's
kinematics of the Ruckig trajectory's samples), and lands where that state's free flight
crosses the target's height (the closed-form descending crossing). :func:`release_timing`
measures both what a user needs: the landing's speed along ``δ`` at the planned instant (its
sensitivity, in metres per second of release error, the same number as millimetres per
millisecond) and the farthest the landing moves over a window of release errors.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..ballistics import descending_crossing
from ..errors import PlanCheckFailed

if TYPE_CHECKING:
    from ..robot import Robot
    from ..trajectory import ThrowTrajectory

JITTER_TOLERANCE = 0.025
"""Largest horizontal landing shift [m] a plan asked to bear ``release_jitter`` may show over
that window of release errors. A robust plan's first-order shift is zero, so what is left grows
with the square of the release error: 2.5 cm at the window's ends is 0.6 cm at half of it."""
WINDOW_SAMPLES = 21
"""Release errors evaluated over a window (evenly spread, both ends included)."""
DERIVATIVE_STEP = 1e-4
"""Step [s] of the central difference of the landing along the release error."""


@dataclass(frozen=True)
class ReleaseTiming:
    """The landing against the release instant.

    Attributes:
        sensitivity: horizontal speed of the landing along the release error at the planned
            instant [m/s] (= mm per ms of release error).
        window: the window of release errors evaluated, ``±window`` [s].
        worst_shift: the largest horizontal landing shift over that window [m] (0 if window is 0).
    """

    sensitivity: float
    window: float
    worst_shift: float


def landing_at(robot: Robot, trajectory: ThrowTrajectory, times: np.ndarray, height: float) -> np.ndarray:
    """(len(times), 2) horizontal landing points [m] of a ball leaving the hand at each of
    ``times`` [s] (NaN where it never comes down through ``height``)."""
    q, dq, _, _ = trajectory.sample(np.asarray(times, float))
    out = np.full((len(times), 2), np.nan)
    for k in range(len(times)):
        position, velocity = robot.object_state(q[k], dq[k])
        crossing = descending_crossing(position, velocity, height)
        if crossing is not None:
            out[k] = crossing.position[:2]
    return out


def release_timing(robot: Robot, trajectory: ThrowTrajectory, height: float, window: float = 0.0) -> ReleaseTiming:
    """The landing's sensitivity to the release instant and its worst shift over ``±window`` [s]
    (clipped to the trajectory), for a target at ``height`` [m]."""
    t_r = trajectory.release_time
    h = min(DERIVATIVE_STEP, t_r, trajectory.duration - t_r)
    probes = landing_at(robot, trajectory, np.array([t_r - h, t_r, t_r + h]), height)
    sensitivity = float(np.linalg.norm(probes[2] - probes[0]) / (2 * h)) if h > 0 else float("nan")
    worst = 0.0
    if window > 0:
        times = np.clip(t_r + np.linspace(-window, window, WINDOW_SAMPLES), 0.0, trajectory.duration)
        shifts = np.linalg.norm(landing_at(robot, trajectory, times, height) - probes[1], axis=1)
        worst = float("inf") if np.any(np.isnan(shifts)) else float(np.max(shifts))
    return ReleaseTiming(sensitivity, float(window), worst)


def check_release_timing(robot: Robot, trajectory: ThrowTrajectory, height: float, jitter: float) -> ReleaseTiming:
    """:func:`release_timing` over ``±jitter``; raises :class:`PlanCheckFailed` if the landing
    shifts by more than :data:`JITTER_TOLERANCE` over it."""
    timing = release_timing(robot, trajectory, height, jitter)
    if jitter > 0 and not timing.worst_shift <= JITTER_TOLERANCE:
        raise PlanCheckFailed(f"the landing moves by {timing.worst_shift * 100:.1f} cm when the ball leaves up to "
                              f"{jitter * 1e3:.0f} ms early or late (at most {JITTER_TOLERANCE * 100:.0f} cm)")
    return timing
