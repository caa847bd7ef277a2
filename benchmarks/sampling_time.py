"""Sampling a throw at 1 ms: Ruckig's ``at_time`` one sample per call, against the trajectory's
one vectorised evaluation of the same jerk phases (``ThrowTrajectory.sample_path``).

Builds iiwa 7 strokes that last about 1 s and about 2 s, samples each at its 1 ms check times
both ways (best of 20), and prints the times and the largest difference between the two.

    python benchmarks/sampling_time.py
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, os.environ.get("CHECK_TIME_SOURCE", str(Path(__file__).resolve().parents[1])))


def best_of(runs: int, function) -> float:  # noqa: ANN001
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)


def with_at_time(trajectory, times: np.ndarray) -> np.ndarray:  # noqa: ANN001
    """(N, 3) path samples (s, ṡ, s̈), one ``at_time`` call each, on the segment holding each time."""
    ramp, stop = (segment.trajectory.at_time for segment in trajectory.segments)
    k = int(np.searchsorted(times, trajectory.release_time, side="right"))
    rows = [ramp(t) for t in times[:k].tolist()] + [stop(t) for t in (times[k:] - trajectory.release_time).tolist()]
    return np.array(rows)[:, :, 0]


def main() -> None:
    from tossopt.robot import load_robot
    from tossopt.trajectory import ThrowTrajectory

    limits = load_robot().limits
    q_pre = np.array([0.2, 0.9, -0.3, -1.4, 0.3, 0.8, 0.0])
    q_post = np.array([0.6, -0.2, 0.1, -0.4, -0.2, -0.3, 0.4])
    for throw_time in (0.6, 1.8):  # strokes of about 1 s and 2 s
        trajectory = ThrowTrajectory.build(q_pre, q_post, 0.5, throw_time, limits)
        times = trajectory.times(1e-3)
        ruckig = best_of(20, lambda t=trajectory, x=times: with_at_time(t, x))
        vectorised = best_of(20, lambda t=trajectory, x=times: t.sample_path(x))
        difference = np.max(np.abs(with_at_time(trajectory, times) - np.stack(trajectory.sample_path(times)[:3], 1)))
        print(f"{trajectory.duration:.2f} s throw, {times.size} samples: at_time {ruckig * 1e3:.3f} ms "
              f"({ruckig / times.size * 1e6:.2f} us a sample), vectorised {vectorised * 1e3:.3f} ms; "
              f"largest difference {difference:.1e}")


if __name__ == "__main__":
    main()
