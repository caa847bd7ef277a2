"""Safety of a throw's motion: no self-collision, no ball strike after release, nothing below z = 0.

Every distance is coal's, on the robot's collision geometry (:mod:`tossopt.checks.geometry`,
pairs as :mod:`tossopt.checks.pairs` documents):

* self: no two links (nor the grasped ball) come within :data:`SELF_MARGIN` of each other along
  the stroke; a pair that only one joint moves is judged from its sweep over that joint's range;
* floor: no moving link comes within :data:`FLOOR_MARGIN` of the base plane z = 0;
* ball: the flying ball keeps :data:`BALL_MARGIN` from every link, the palm and fingers only after
  :data:`GRIPPER_EXIT_WINDOW` (until then :func:`tossopt.checks.release.release_exit_margin` checks
  them with the fingers opening; this model's fingers stay closed on the released ball).

Continuity, not just samples (:func:`certify`): the stroke is the joint line
``q(s) = q_pre + s·u``, and a point of link b moves relative to link a by at most ``Σ |u_i| ρ_i``
per unit of ``s`` (joints between them; ``ρ_i`` bounds the distance of the distal geometry from
joint i, :func:`tossopt.checks.pairs.joint_reach`). A distance is Lipschitz with that rate, so an
interval between samples with distances ``d_a, d_b`` is safe when ``(d_a − m) + (d_b − m) >=
rate·Δs``; samples are placed by that rule (long steps where the robot is far from itself) and an
interval is split until it is certified or shorter than ``2·RESOLUTION/rate``. The ball's rate is
its speed plus the robot's fastest point, in time.

A checker may be used from many threads at once: each thread has its own Pinocchio and coal
workspaces.
"""

from __future__ import annotations

import bisect
import math
import threading
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..ballistics import GRAVITY
from ..errors import PlanCheckFailed
from ..robot import Robot
from ..trajectory import ThrowTrajectory
from .geometry import SELF_MARGIN, CollisionModel, PairGroup, Workspace
from .release import EXIT_WINDOW

FLOOR_MARGIN = 5e-3
"""Smallest height [m] required of every moving link above the base plane z = 0."""
BALL_MARGIN = 5e-3
"""Smallest gap [m] required between the flying ball and the robot."""
BALL_WINDOW = 0.5
"""How long after release [s] the ball is checked at most."""
BALL_FAR = 0.5
"""The ball check ends once the ball is this far [m] from every link it is checked against."""
RESOLUTION = 1e-3
"""Slack [m] of the continuous certificate: an interval is not split below ``2·RESOLUTION/rate``."""
GRIPPER_EXIT_WINDOW = EXIT_WINDOW
"""The palm and fingers are left to ``release_exit_margin`` for as long as it looks [s] (one constant)."""


@dataclass(frozen=True)
class SafetyReport:
    """Clearances of one plan's motion; every one must be positive for the plan to be safe.

    Attributes:
        self_distance: smallest sampled distance [m] between two links along the stroke (where
            the capsules holding the links certified the stroke, their lower bound of it), and
            ``self_pair`` (link names), at path fraction ``self_at`` of the stroke.
        ball_distance: smallest sampled gap [m] between the flying ball and the robot, against
            ``ball_link``, at ``ball_at`` [s] after release.
        floor_height: lowest sampled height [m] of any moving link above z = 0 (``floor_link``,
            at path fraction ``floor_at``).
        samples: configurations evaluated. problems: what failed, in words (empty when safe).
    """

    self_distance: float
    self_pair: tuple[str, str]
    self_at: float
    ball_distance: float
    ball_link: str
    ball_at: float
    floor_height: float
    floor_link: str
    floor_at: float
    samples: int
    problems: tuple[str, ...] = ()

    @property
    def safe(self) -> bool:
        return not self.problems

    def raise_if_unsafe(self) -> None:
        """Raise :class:`PlanCheckFailed` naming the links, if any check failed."""
        if self.problems:
            raise PlanCheckFailed("unsafe motion: " + "; ".join(self.problems))


class SafetyChecker(CollisionModel):
    """Collision and floor checks of a robot's throws; build with :func:`safety_checker` (cached).

    Immutable once built; the mutable workspaces are per thread.
    """

    def check(self, trajectory: ThrowTrajectory, release_position: np.ndarray,
              release_velocity: np.ndarray) -> SafetyReport:
        """Check a throw's whole stroke and the ball's flight after release.

        Args:
            trajectory: the throw (the joint line from ``q_pre`` to ``q_post``).
            release_position, release_velocity: (3,) the ball's state at release [m], [m/s].

        Returns:
            The clearances; ``report.raise_if_unsafe()`` raises if any is too small.
        """
        workspace, samples = self.workspace(), [0]
        u, q_pre = trajectory.stroke, trajectory.q_pre
        s_lo, s_hi = trajectory.path_extrema[0]
        s_lo, s_hi = min(0.0, s_lo), max(1.0, s_hi)
        abs_u = np.abs(u)

        def on_stroke(group: PairGroup, margin: float) -> tuple[float, int, float, bool]:
            rate = float(abs_u[group.joints] @ self.reach[group.joints])
            data, results = workspace.of(group)

            def evaluate(s: float) -> tuple[float, int, float]:
                samples[0] += 1
                k = pin.computeDistances(self.model, workspace.data, self.geometry, data, q_pre + s * u)
                return results[k].min_distance, k, rate  # type: ignore[index]

            d, k, s, ok, _ = certify(evaluate, s_lo, s_hi, margin)
            return d, k, s, ok

        problems = []
        worst_self = (math.inf, ("", ""), 0.0)
        for group in self.self_groups:
            d, k, s, ok = on_stroke(group, SELF_MARGIN)
            if d < worst_self[0] or not ok:
                worst_self = (d, self.pair_name(k), s)
            if not ok:
                problems.append(f"{' and '.join(worst_self[1])} come within {SELF_MARGIN * 1e3:.0f} mm "
                                f"(sampled {d * 1e3:.1f} mm) at {s:.0%} of the stroke")
        for table in self.tables:
            ends = sorted(float(q_pre[table.joint - 1] + x * u[table.joint - 1]) for x in (s_lo, s_hi))
            first, last = bisect.bisect_left(table.angles, ends[0]), bisect.bisect_right(table.angles, ends[1])
            d = min([*table.distances[max(first - 1, 0):last + 1]])
            if d < worst_self[0]:
                worst_self = (d, self.pair_name(table.pair), float("nan"))
            if any(a < ends[1] and b > ends[0] for a, b in table.unsafe):
                worst_self = (d, self.pair_name(table.pair), float("nan"))
                problems.append(f"{' and '.join(worst_self[1])} come within {SELF_MARGIN * 1e3:.0f} mm "
                                f"(about {d * 1e3:.1f} mm) with A{table.joint} between {math.degrees(ends[0]):.0f}° "
                                f"and {math.degrees(ends[1]):.0f}°")
        floor, k, s_floor, ok = on_stroke(self.floor_group, FLOOR_MARGIN)
        floor_link = self.pair_name(k)[0]
        if not ok:
            problems.append(f"{floor_link} comes within {FLOOR_MARGIN * 1e3:.0f} mm of the base plane z = 0 "
                            f"(sampled {floor * 1e3:.1f} mm) at {s_floor:.0%} of the stroke")
        ball, k, t_ball, ok = self._check_ball(workspace, trajectory, np.asarray(release_position, float),
                                               np.asarray(release_velocity, float), samples)
        ball_link = self.pair_name(k)[0]
        if not ok:
            problems.append(f"the released ball comes within {BALL_MARGIN * 1e3:.0f} mm of {ball_link} "
                            f"(sampled {ball * 1e3:.1f} mm) {t_ball * 1e3:.0f} ms after release")
        return SafetyReport(worst_self[0], worst_self[1], worst_self[2], ball, ball_link, t_ball, floor,
                            floor_link, s_floor, samples[0], tuple(problems))

    def _check_ball(self, workspace: Workspace, trajectory: ThrowTrajectory, p0: np.ndarray, v0: np.ndarray,
                    samples: list[int]) -> tuple[float, int, float, bool]:
        u, q_pre = trajectory.stroke, trajectory.q_pre
        path = trajectory.segments[1].trajectory  # release to rest; holds its end state past its duration
        gravity = np.array([0.0, 0.0, -GRAVITY])
        ball_speed = float(max(np.linalg.norm(v0), np.linalg.norm(v0 + gravity * BALL_WINDOW)))
        # After release the path speed ṡ never rises, so the robot's speed bound at t holds after t.
        robot_speed = float(np.abs(u) @ self.reach)
        best: tuple[float, int, float, bool] = (math.inf, 0, 0.0, True)
        for group, start, end in ((self.ball_arm, 0.0, GRIPPER_EXIT_WINDOW),
                                  (self.ball_all, GRIPPER_EXIT_WINDOW, BALL_WINDOW)):

            def evaluate(t: float, group: PairGroup = group) -> tuple[float, int, float]:
                s, ds, _ = path.at_time(t)
                samples[0] += 1
                pin.forwardKinematics(self.model, workspace.data, q_pre + s[0] * u)
                return (*self.ball_gap(workspace, group, p0 + t * (v0 + (0.5 * t) * gravity)),
                        ball_speed + abs(ds[0]) * robot_speed)

            d, k, t, ok, last = certify(evaluate, start, end, BALL_MARGIN, stop_at=BALL_FAR)
            if d < best[0] or not ok:
                best = (d, k, t, ok)
            if not ok or last < end:  # unsafe, or the ball is far from every link
                break
        return best


def certify(evaluate: Callable[[float], tuple[float, int, float]], x0: float, x1: float, margin: float,
            stop_at: float = math.inf) -> tuple[float, int, float, bool, float]:
    """Certify ``distance(x) > margin`` on ``[x0, x1]``.

    ``evaluate(x)`` gives the distance, its pair index and a rate bound on ``|d distance/dx|`` valid from
    ``x`` to ``x1``. An interval between samples ``a, b`` is certified when
    ``(d_a − m) + (d_b − m) >= rate_a·(b − a)``; the next sample is placed where that is expected to
    hold (the distance extrapolated from the last two samples), and pulled back until it does.

    Returns:
        The smallest sampled distance, its pair index, where, whether the interval was certified, and
        where the check ended: ``x1``, or earlier with ``stop_at`` at the first sample that far.
    """
    d, k, rate = evaluate(x0)
    best = (d, k, x0)
    if d <= margin:
        return d, k, x0, False, x0
    x, slope = x0, 0.0
    while x < x1 and d < stop_at:
        if rate <= 0.0:
            return best[0], best[1], best[2], True, x1
        shortest = 2.0 * RESOLUTION / rate
        # Covered if the next sample follows the last slope: (d − m) + (d + slope·step − m) = rate·step;
        # a rising distance is taken as flat (it usually levels off, and a step too long costs a sample).
        step = 2.0 * (d - margin) / max(rate - min(slope, 0.0), 1e-12)
        while True:
            if step < shortest:
                return best[0], best[1], best[2], False, x
            xn = min(x + step, x1)
            dn, kn, rate_n = evaluate(xn)
            if dn < best[0]:
                best = (dn, kn, xn)
            if dn > margin and (d - margin) + (dn - margin) >= rate * (xn - x):
                break
            step = min(step / 2, (d - margin + max(dn - margin, 0.0)) / rate)
        slope = (dn - d) / (xn - x)
        x, d, rate = xn, dn, rate_n
    return best[0], best[1], best[2], True, x if d >= stop_at else x1


_CHECKERS: dict[int, tuple[Robot, SafetyChecker]] = {}
_CHECKERS_LOCK = threading.Lock()


def safety_checker(robot: Robot) -> SafetyChecker:
    """The :class:`SafetyChecker` of ``robot``, built once (about 10 ms; once however many
    threads ask at once) and cached."""
    with _CHECKERS_LOCK:
        if id(robot) not in _CHECKERS:  # the robot is kept with it, so its id cannot be reused
            if len(_CHECKERS) >= 8:
                _CHECKERS.pop(next(iter(_CHECKERS)))
            _CHECKERS[id(robot)] = (robot, SafetyChecker(robot))
        return _CHECKERS[id(robot)][1]


def check_motion(robot: Robot, trajectory: ThrowTrajectory, release_position: np.ndarray,
                 release_velocity: np.ndarray) -> SafetyReport:
    """Check a throw's stroke and the ball's flight against the robot and the base plane.

    Args:
        robot: the robot the throw was planned for.
        trajectory: the throw. release_position, release_velocity: (3,) ball state at release [m], [m/s].

    Returns:
        A :class:`SafetyReport`; call ``raise_if_unsafe()`` to turn a failure into
        :class:`PlanCheckFailed`.
    """
    return safety_checker(robot).check(trajectory, release_position, release_velocity)
