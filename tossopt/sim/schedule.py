"""The simulation's clock: step times, fine in the release window, and the arm's reference at them.

The step is ``dt`` except around the release, where it is ``release_dt`` from
``release_window[0]`` before the open command to ``release_window[1]`` after it. For the
compensated release the open instant is known in advance and the window is placed at once; for
the seed's launch-angle release the clock is refined once, when the controller commands.
"""

from __future__ import annotations

import math

import numpy as np

from .settings import SimSettings, TrajectoryLike


def step_times(t0: float, t_end: float, dt: float, window: tuple[float, float] | None, h: float) -> np.ndarray:
    """Sample times from ``t0`` to at least ``t_end``: steps of ``dt``, of ``h`` inside ``window``.

    The fine steps lie on the grid ``window[0] + j h`` (so a window placed ``N h`` before an
    instant hits it exactly); a coarse step shortens to land on ``window[0]``.
    """
    if window is None or window[1] <= t0:
        n = max(1, math.ceil((t_end - t0) / dt - 1e-9))
        return t0 + dt * np.arange(n + 1)
    start, stop = window
    parts = []
    if start > t0 + 1e-12:
        n = math.ceil((start - t0) / dt - 1e-9)
        parts.append(t0 + dt * np.arange(n))  # the last coarse step lands on ``start``
        first = 0
    else:
        parts.append(np.array([t0]))
        first = math.floor((t0 - start) / h + 1e-6) + 1
    last = math.ceil((stop - start) / h - 1e-6)
    parts.append(start + h * np.arange(first, last + 1))
    end = parts[-1][-1] if parts[-1].size else t0
    if end < t_end:
        n = math.ceil((t_end - end) / dt - 1e-9)
        parts.append(end + dt * np.arange(1, n + 1))
    return np.concatenate(parts)


def joint_reference(trajectory: TrajectoryLike, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Joint reference at ``times``: ``q_pre`` at rest before 0, the plan, ``q_post`` at rest after."""
    duration = trajectory.duration
    q, dq, ddq = (np.asarray(a) for a in trajectory.sample(np.clip(times, 0.0, duration))[:3])
    resting = (times < 0.0) | (times > duration)
    dq, ddq = dq.copy(), ddq.copy()
    dq[resting] = 0.0
    ddq[resting] = 0.0
    return q, dq, ddq


class StepClock:
    """The step times of one simulation and the arm's reference at them.

    Attributes:
        times: (N,) step times [s], from ``-settle`` (rounded to ``dt``) to at least the end of
            the motion plus ``max_hold``.
        q_ref, dq_ref: (N, nq) the reference at ``times`` [rad], [rad/s].
        dq_mid: (N − 1, nq) the reference velocity at the middle of each step [rad/s].
        refined: whether the release window has been placed.

    Args:
        trajectory: the plan's trajectory.
        settings: the simulation's settings (``dt``, ``release_dt``, ``release_window``,
            ``settle``, ``max_hold``).
        open_time: the open command's instant [s] if known in advance (then the window is
            placed around it at once), else None (:meth:`refine` places it).
    """

    def __init__(self, trajectory: TrajectoryLike, settings: SimSettings, open_time: float | None) -> None:
        self.trajectory = trajectory
        self.dt, self.fine = settings.dt, settings.release_dt
        self.pre, self.post = settings.release_window
        self.t_end = trajectory.duration + settings.max_hold
        t_start = -round(settings.settle / settings.dt) * settings.dt
        self.times = step_times(t_start, self.t_end, self.dt,
                                self.window_at(open_time) if open_time is not None else None, self.fine)
        self.q_ref, self.dq_ref, _ = joint_reference(trajectory, self.times)
        self.dq_mid = joint_reference(trajectory, 0.5 * (self.times[:-1] + self.times[1:]))[1]
        self.refined = open_time is not None

    def window_at(self, anchor: float) -> tuple[float, float]:
        """The release window around an open command at ``anchor`` [s], its start on the fine grid before it."""
        n_pre = math.ceil(self.pre / self.fine - 1e-9)
        return anchor - n_pre * self.fine, anchor + self.post

    def refine(self, k: int, anchor: float) -> None:
        """From step ``k`` on, place the release window around the open command at ``anchor`` [s]."""
        self.refined = True
        rest = step_times(float(self.times[k]), self.t_end, self.dt, self.window_at(anchor), self.fine)
        self.times = np.concatenate([self.times[:k], rest])
        self.q_ref, self.dq_ref = (np.concatenate([a[:k], b]) for a, b in
                                   zip((self.q_ref, self.dq_ref), joint_reference(self.trajectory, rest)[:2]))
        self.dq_mid = np.concatenate([self.dq_mid[:k],
                                      joint_reference(self.trajectory, 0.5 * (rest[:-1] + rest[1:]))[1]])
