"""Release configurations of one robot, scored in bulk for any target: the planner's global stage.

The base joint only turns a throw: a release configuration with the base joint at zero,
turned by ``θ``, throws to every target on a circle about the base axis. So the table holds
configurations with the base joint at zero (quasi-random over the other joints' ranges, and
any given: a complete reach map's throws') and, for each, what the score needs: the ball's
position, the gripper's axes, the weighted pseudo-inverse of the Jacobian and the hand's
centripetal acceleration as a quadratic form of the ball's velocity (CasADi's kinematics,
evaluated over the whole table at once).

For a target at horizontal distance ``D`` and height ``z`` and an exact approach angle ``α``,
each configuration's throw follows in closed form (:meth:`ReleaseTable.score`):

* the launch lies in the plane between the finger pads (the clean-release cone's axis) and
  points at the target; its elevation is ``tan γ = tan|α| − 2 h / d`` (seed, Appendix A), with
  ``h`` the drop from release to target and ``d`` the horizontal distance, which fixes the
  launch heading up to two branches (a fixed point in ``d``);
* the horizontal speed is ``v_h² = g d² / (2 (d tan|α| − h))``;
* the gentlest joint velocity for that ball velocity, ``dq = W (J W)⁺ v`` (``W``: the joint
  speed limits), its peak ratio to the limits, and the hand's acceleration at release;
* the ramp from rest and the stop at the joints' acceleration and jerk limits, whether both
  stroke ends stay inside the joint ranges (the base joint's turn included) and the ball above
  the floor along them (to second order).

A throw the score finds inside every one of these bounds often satisfies the full problem
outright; the best-scored ones (the gentlest, and the least sensitive to the release instant:
:data:`TIMING_WEIGHT`) are what the search tries.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass

import casadi as ca
import numpy as np
from scipy.stats import qmc

from ..ballistics import GRAVITY
from ..kinematics import FrameKinematics
from ..robot import Limits
from . import timing
from .loads import TORQUE_SHARE
from .problem import SMOOTH_NORM, Stroke
from .settings import ProblemSettings

TABLE_SIZE = 2**12
"""Configurations drawn for a free-stroke table: 4,096 quasi-random ones, of which those with the
ball above the lowest height are kept (about 3,400 for an iiwa). ``benchmarks/planner_constants.py``
measured 64 of 90 requests planned with this size, 63 with 8,192 and with 16,384."""
LINE_SIZE = 512
"""Release points along a fixed stroke line."""
LINE_HEIGHTS = 257
"""Points along a fixed stroke line at which the ball's height is kept (interpolated between)."""
MIN_THROW = 0.1
"""Shortest horizontal throw [m] from the release point the closed form is used for (nearer, the
launch heading is ill-defined)."""
ROUGH_SELECT = 4096
"""Throws (configuration, angle, branch) whose fixed point is run to the end, chosen after its
first step by their peak joint speed."""
PRESELECT = 512
"""Throws of a request scored in full (the clean-release bounds, the stroke's ranges and
heights), chosen by what is cheap to score for every row: whether the closed form has a
throw, and its peak joint speed ratio."""
TIMING_WEIGHT = 0.02
"""Weight [s/m] of the landing's speed with the release instant (mm per ms, :mod:`.timing`) beside
the peak joint speed ratio (or the violation) in a throw's score: ``benchmarks/table_timing.py``
(96 domain requests, 50 planned at every weight 0–0.16) halved the plans' median sensitivity."""
FIXED_POINT_STEPS = 6
"""Steps of the fixed point between the launch heading and the throw's length (converged to
well inside the clean-release cone; rows that are not count as violating it)."""


@dataclass(frozen=True)
class Scored:
    """The best throws of one request from table configurations, best first.

    Attributes:
        index: the configuration's row in the table. angle: the approach angle [rad].
        q, dq: the release state, base joint turned to the target [rad, rad/s].
        wind, follow, flight, push: the rest of a start vector (see :mod:`.problem`; push: 0
            but for throws robust to the release instant).
        peak: the largest joint speed / limit. violation: how far the closed-form throw is from
            the bounds the score checks (0: inside all of them).
    """

    index: np.ndarray
    angle: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    wind: np.ndarray
    follow: np.ndarray
    flight: np.ndarray
    peak: np.ndarray
    violation: np.ndarray
    push: np.ndarray | None = None

    def __len__(self) -> int:
        return int(self.index.size)

    @property
    def feasible(self) -> np.ndarray:
        return self.violation <= 0.0


class ReleaseTable:
    """The table of one robot's kinematics, limits and stroke (see the module's docstring)."""

    def __init__(self, kinematics: FrameKinematics, limits: Limits, settings: ProblemSettings,
                 stroke: Stroke, *, size: int | None = None, seed: int = 0,
                 torques: ca.Function | None = None, extra: np.ndarray | None = None) -> None:
        self.limits, self.settings, self.stroke = limits, settings, stroke
        n = kinematics.nq
        self.low = limits.position_lower + settings.position_margin
        self.high = limits.position_upper - settings.position_margin
        self.direction: np.ndarray | None = None
        fractions = np.zeros(0)
        if stroke.kind == "free":
            sample = qmc.Sobol(n - 1, scramble=True, seed=seed).random(size or TABLE_SIZE)
            q = np.zeros((sample.shape[0], n))
            q[:, 1:] = self.low[1:] + sample * (self.high[1:] - self.low[1:])
            if extra is not None:  # configurations known to throw (the base joint turns them: at 0 here)
                q = np.vstack([q, np.asarray(extra, float).reshape(-1, n) * np.r_[0.0, np.ones(n - 1)]])
        else:
            assert stroke.pre is not None and stroke.post is not None
            fractions = np.linspace(0.02, 0.98, size or LINE_SIZE)
            q = stroke.pre + fractions[:, None] * (stroke.post - stroke.pre)
            q[:, 0] = 0.0
            self.direction = np.array(stroke.post - stroke.pre, float)
            self.direction[0] = 0.0
        qs, dqs = ca.SX.sym("q", n), ca.SX.sym("dq", n)
        centripetal = kinematics.centripetal(qs, dqs)  # quadratic in dq: ½ its Hessian is the form
        forms = [0.5 * ca.hessian(centripetal[i], dqs)[0] for i in range(3)]
        rows = ca.vertcat(kinematics.position(qs), ca.vec(kinematics.rotation(qs)), ca.vec(kinematics.jacobian(qs)),
                          *[ca.vec(f) for f in forms])
        out = np.array(ca.Function("table", [qs], [ca.substitute(rows, dqs, ca.DM.zeros(n))]).map(q.shape[0])(q.T)).T
        keep = out[:, 2] >= settings.min_height
        q, out = q[keep], out[keep]
        self.q = q
        if self.direction is not None:
            assert stroke.pre is not None and stroke.post is not None
            # Each row's place along the line (0 to 1) and the ball's height along it (for the stroke's).
            self.fraction = fractions[keep]
            along = np.linspace(0.0, 1.0, LINE_HEIGHTS)
            ends = stroke.pre + along[:, None] * (stroke.post - stroke.pre)
            ends[:, 0] = 0.0
            self._line_height = (along, np.array(ca.Function("heights", [qs], [kinematics.position(qs)[2]])
                                                 .map(along.size)(ends.T)).ravel())
        self.position = out[:, :3]
        rotation = out[:, 3:12].reshape(-1, 3, 3).transpose(0, 2, 1)  # column-major
        self.finger_normal, self.palm_axis = rotation[:, :, 0].copy(), rotation[:, :, 1].copy()
        jacobian = out[:, 12:12 + 3 * n].reshape(-1, n, 3).transpose(0, 2, 1)  # (N, 3, n)
        self.jacobian = jacobian
        weighted = jacobian * limits.velocity  # J W
        gram = weighted @ weighted.transpose(0, 2, 1) + 1e-12 * np.eye(3)
        # (J W)⁺ = (J W)ᵀ (J W (J W)ᵀ)⁻¹, as (N, 3, n): a ball velocity times it gives the ratios.
        self.pinv_t = np.linalg.solve(gram, weighted)
        hessians = out[:, 12 + 3 * n:].reshape(-1, 3, n, n)  # symmetric: layout does not matter
        # The centripetal acceleration as a quadratic form of the ball velocity v (through
        # dq = W (J W)⁺ v): a_i = vᵀ Q_i v, (N, 3, 3, 3).
        m = self.pinv_t * limits.velocity  # (N, 3, n): dq = v @ m
        self.forms = np.einsum("naj,nijk,nbk->niab", m, hessians, m)
        self.hessians = hessians
        # The launch heading's fixed point needs, per row: the finger normal's heading, its
        # slope (−n_z / |n_xy|) and the release point's squared distance from the base axis.
        normal = self.finger_normal
        self._normal_heading = np.arctan2(normal[:, 1], normal[:, 0])
        self._normal_slope = -normal[:, 2] / (np.hypot(normal[:, 0], normal[:, 1]) + 1e-12)
        self._radius2 = self.position[:, 0] ** 2 + self.position[:, 1] ** 2
        self.gravity: np.ndarray | None = None
        if torques is not None:
            # The release torque g(q) + dqᵀ C(q) dq at rest acceleration (quadratic in dq).
            tau = torques(qs, dqs, ca.SX.zeros(n))
            coriolis = [0.5 * ca.hessian(tau[i], dqs)[0] for i in range(n)]
            rows = ca.vertcat(ca.substitute(tau, dqs, ca.DM.zeros(n)), *[ca.vec(c) for c in coriolis])
            loads = np.array(ca.Function("table_loads", [qs], [ca.substitute(rows, dqs, ca.DM.zeros(n))])
                             .map(self.q.shape[0])(self.q.T)).T
            self.gravity = loads[:, :n] / limits.effort
            self.coriolis = loads[:, n:].reshape(-1, n, n, n) / limits.effort[None, :, None, None]

    def __len__(self) -> int:
        return int(self.q.shape[0])

    @property
    def fingerprint(self) -> str:
        """A hash of the table's configurations (what its rows are)."""
        return hashlib.sha256(np.ascontiguousarray(self.q).tobytes()).hexdigest()[:16]

    # -- scoring ----------------------------------------------------------------------------------
    def score(self, distance: float, height: float, heading: float, angles: np.ndarray, *,
              count: int | None = None, robust: bool = False, rows: np.ndarray | None = None,
              timing_weight: float | None = None) -> Scored:
        """Throws of the table's configurations to the target at ``distance`` [m] from the base
        axis, ``height`` [m] and ``heading`` [rad], at each of ``angles`` [rad] (negative): the
        best ``count`` (default all), best first. ``robust``: throws whose landing does not move
        with the release instant (:func:`.timing.robust_release`). ``rows``: score only these
        of the table's configurations (default all). ``timing_weight``: default :data:`TIMING_WEIGHT`."""
        timing_weight = TIMING_WEIGHT if timing_weight is None else timing_weight
        if self.direction is not None:
            return self._score_line(distance, height, heading, np.asarray(angles, float), count, robust, timing_weight)
        tan_a = np.tan(np.abs(np.asarray(angles, float))).repeat(2)[None, :]  # (1, B)
        branch = np.tile([1.0, -1.0], tan_a.size // 2)[None, :]
        # One step of the fixed point for every row, angle and branch; the rest for the most
        # promising of these throws only, each on its own from there on (arrays of shape (M, 1)).
        rows = np.arange(len(self)) if rows is None else np.asarray(rows, int)
        velocity, d, flight, ex, ey, ok = self._launch(rows, distance, height, tan_a, branch, 1, None)
        pinv_t = self.pinv_t if rows.size == len(self) else self.pinv_t[rows]
        peak = np.max(np.abs(velocity @ pinv_t), axis=-1)
        key = np.where(ok, peak, 10.0 + peak).ravel()
        best = np.argpartition(key, ROUGH_SELECT)[:ROUGH_SELECT] if key.size > ROUGH_SELECT else np.arange(key.size)
        local, column = np.divmod(best, tan_a.size)
        rows, tan_a, branch = rows[local], tan_a[0, column][:, None], branch[0, column][:, None]
        velocity, d, flight, ex, ey, ok = self._launch(rows, distance, height, tan_a, branch,
                                                       FIXED_POINT_STEPS - 1, d[local, column][:, None])
        velocity, d, flight, ex, ey, ok = (a[:, 0] for a in (velocity, d, flight, ex, ey, ok))
        ratios = np.einsum("mj,mjn->mn", velocity, self.pinv_t[rows])
        extra: np.ndarray | float = 0.0
        if robust:  # the joint velocity and push robust to the release instant, for the gentlest throws
            gentle = np.where(ok, np.max(np.abs(ratios), axis=-1), np.inf)
            pick = np.argsort(gentle, kind="stable")[: timing.ROBUST_SELECT]
            velocity, d, flight, ex, ey, ok, rows, tan_a, ratios = (
                a[pick] for a in (velocity, d, flight, ex, ey, ok, rows, tan_a, ratios))
            ratios, acceleration, push, extra = timing.robust_release(
                velocity, ratios, flight, self.jacobian[rows], self.pinv_t[rows], self.hessians[rows], self.limits)
        peak = np.max(np.abs(ratios), axis=-1)
        # What is cheap for every throw first; the rest for the most promising ones only.
        rough = np.where(ok, np.maximum(peak - 1.0, 0.0) + extra, 10.0)
        key = np.where(rough <= 0.0, peak, 10.0 + rough)
        keep = np.argpartition(key, PRESELECT)[:PRESELECT] if key.size > PRESELECT else np.arange(key.size)
        velocity, d, chosen = velocity[keep], d[keep], rows[keep]
        target_xy = self.position[chosen, :2] + d[:, None] * np.stack([ex[keep], ey[keep]], axis=-1)
        turn = np.remainder(heading - np.arctan2(target_xy[:, 1], target_xy[:, 0]) + np.pi, 2 * np.pi) - np.pi
        ratios = ratios[keep]
        if robust:
            acceleration = acceleration[keep]
        else:
            acceleration = np.einsum("nj,nijk,nk->ni", velocity, self.forms[chosen], velocity)
        violation = self._release_violation(chosen, velocity, acceleration) + rough[keep] \
            + self._torque_violation(chosen, ratios * self.limits.velocity)
        return self._finish(chosen, -np.arctan(tan_a[keep, 0]), ratios, velocity, acceleration,
                            turn, flight[keep], violation, count, push[keep] if robust else None,
                            timing_weight=timing_weight)

    def _launch(self, rows: np.ndarray, distance: float, height: float, tan_a: np.ndarray, branch: np.ndarray,
                steps: int, d: np.ndarray | None) -> tuple[np.ndarray, ...]:
        """The launch of each of the table's ``rows`` at each angle and branch (``tan_a`` and
        ``branch`` of shape (1, B), or (rows, 1): one each), after ``steps`` of the fixed point
        from ``d`` (default: the target's distance): ball velocity (rows, B, 3), throw length d,
        flight time, launch heading (cos, sin), and whether the closed form holds."""
        p = self.position[rows][:, None, :]
        drop = p[..., 2] - height
        slope, heading = self._normal_slope[rows][:, None], self._normal_heading[rows][:, None]
        radius2 = self._radius2[rows][:, None]
        if d is None:
            d = np.full((rows.size, tan_a.size), max(distance, MIN_THROW))
        for _ in range(steps):  # the launch elevation depends on d, and d on the launch heading
            c = (tan_a - 2 * drop / d) * slope
            phi = heading + branch * np.arccos(np.clip(c, -1.0, 1.0))
            ex, ey = np.cos(phi), np.sin(phi)
            pe = p[..., 0] * ex + p[..., 1] * ey
            disc = pe * pe - radius2 + distance**2
            d = np.maximum(np.sqrt(np.maximum(disc, 0.0)) - pe, 1e-3)
        ok = (np.abs(c) <= 1.0) & (disc >= 0) & (d >= MIN_THROW)
        rise = d * tan_a - drop
        ok &= rise > 1e-6
        v_h = np.sqrt(GRAVITY * d * d / (2 * np.maximum(rise, 1e-6)))
        velocity = np.stack([v_h * ex, v_h * ey, v_h * (tan_a - 2 * drop / d)], axis=-1)
        flight = d / v_h
        ok &= flight >= self.settings.min_flight_time
        return velocity, d, flight, ex, ey, ok

    def _release_violation(self, rows: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray) -> np.ndarray:
        """How far each throw (of the table's ``rows``) is outside the clean-release bounds (see
        :mod:`.problem`)."""
        st = self.settings
        normal, palm = self.finger_normal[rows], self.palm_axis[rows]
        speed = np.linalg.norm(velocity, axis=-1) + 1e-9
        sin_cone, sin_palm = math.sin(st.clean_release_angle), math.sin(st.palm_angle)
        violation = np.maximum(np.abs(np.sum(normal * velocity, axis=-1)) / speed - sin_cone, 0.0)
        violation += np.maximum(-sin_palm - np.sum(palm * velocity, axis=-1) / speed, 0.0)
        relative = np.array([0.0, 0.0, -GRAVITY]) - acceleration  # the ball's, relative to the hand
        size = np.linalg.norm(relative, axis=-1) + 1e-9
        side = np.abs(np.sum(normal * relative, axis=-1))
        violation += np.maximum(side / size - sin_cone, 0.0) + np.maximum(side - st.max_finger_drift, 0.0) / GRAVITY
        violation += np.maximum(-sin_palm - np.sum(palm * relative, axis=-1) / size, 0.0)
        return violation

    def _torque_violation(self, rows: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """How far each throw's release torques (at constant speed) exceed :data:`.loads.TORQUE_SHARE`."""
        if self.gravity is None:
            return np.zeros(rows.size)
        tau = self.gravity[rows] + np.einsum("nj,nijk,nk->ni", dq, self.coriolis[rows], dq)
        return np.sum(np.maximum(np.abs(tau) - TORQUE_SHARE, 0.0), axis=-1)

    def _score_line(self, distance: float, height: float, heading: float, angles: np.ndarray,
                    count: int | None, robust: bool, timing_weight: float) -> Scored:
        """:meth:`score` for a fixed stroke line: only its speed is free (the launch direction is the
        line's own); the approach angle it gives is compared with the requested one (a range's span)."""
        assert self.direction is not None
        N = len(self)
        p = self.position
        v_dir = self.jacobian @ self.direction  # (N, 3)
        horizontal = np.hypot(v_dir[:, 0], v_dir[:, 1]) + 1e-12
        e = v_dir[:, :2] / horizontal[:, None]
        tan_g = v_dir[:, 2] / horizontal
        pe = p[:, 0] * e[:, 0] + p[:, 1] * e[:, 1]
        disc = pe**2 - (p[:, 0] ** 2 + p[:, 1] ** 2) + distance**2
        d = np.maximum(-pe + np.sqrt(np.maximum(disc, 0.0)), 1e-3)
        drop = p[:, 2] - height
        rise = d * tan_g + drop
        ok = (disc >= 0) & (rise > 1e-6) & (d >= MIN_THROW)
        v_h = np.sqrt(GRAVITY * d**2 / (2 * np.maximum(rise, 1e-6)))
        flight = d / v_h
        ok &= flight >= self.settings.min_flight_time
        arrives = np.arctan(-tan_g - 2 * drop / d)  # the approach angle this throw arrives at
        scale = v_h / horizontal  # joint velocity = scale · direction
        velocity = scale[:, None] * v_dir
        dq = scale[:, None] * self.direction
        acceleration = np.einsum("nj,nijk,nk->ni", dq, self.hessians, dq)
        push: np.ndarray | None = None
        timing_violation = np.zeros(N)
        if robust:  # the line fixes the joint velocity: only the push is free
            push, acceleration, timing_violation = timing.line_push(velocity, dq, acceleration, flight, self.limits)
            timing_violation = np.where(ok, timing_violation, 0.0)
        release = (self._release_violation(np.arange(N), velocity, acceleration)
                   + self._torque_violation(np.arange(N), dq) + timing_violation)
        if angles.size > 1:  # a range, scored over the span of its angles: a throw inside it meets it
            low, high = float(angles.min()), float(angles.max())
            mismatch = (np.maximum(low - arrives, 0.0) + np.maximum(arrives - high, 0.0))[:, None]
            angles = np.clip(arrives, low, high)[:, None]
        else:
            mismatch = np.abs(arrives[:, None] - angles[None, :])  # (N, 1)
            angles = np.broadcast_to(angles[None, :], mismatch.shape)
        violation = mismatch + (release + np.where(ok, 0.0, 10.0))[:, None]
        target_xy = p[:, :2] + d[:, None] * e
        turn = np.remainder(heading - np.arctan2(target_xy[:, 1], target_xy[:, 0]) + np.pi, 2 * np.pi) - np.pi
        A = mismatch.shape[1]
        rows = np.arange(N).repeat(A)
        ends = (self.fraction / scale, (1.0 - self.fraction) / scale)  # the stroke runs the whole line
        return self._finish(rows, angles.ravel(), (dq / self.limits.velocity)[rows], velocity[rows],
                            acceleration[rows], turn[rows], flight[rows], violation.ravel(), count,
                            None if push is None else push[rows], line=ends, timing_weight=timing_weight)

    def _finish(self, rows: np.ndarray, angle: np.ndarray, ratios: np.ndarray, velocity: np.ndarray,
                acceleration: np.ndarray, turn: np.ndarray, flight: np.ndarray, violation: np.ndarray,
                count: int | None, push: np.ndarray | None = None,
                line: tuple[np.ndarray, np.ndarray] | None = None, timing_weight: float = 0.0) -> Scored:
        """The stroke of each throw (ramps, ends, heights), the violations, the best ``count``;
        ``line``: each row's wind and follow times on a fixed stroke line (start to end)."""
        lim, st = self.limits, self.settings
        dq = ratios * lim.velocity
        peak = np.max(np.abs(ratios), axis=1)
        violation = violation + np.maximum(peak - 1.0, 0.0)
        # The ramp the problem allows (its smooth path limits, see .problem), with a little to spare.
        by_acceleration, by_jerk = ((np.sum((dq / a) ** SMOOTH_NORM, axis=-1) + 1e-30) ** (1.0 / SMOOTH_NORM)
                                    for a in (lim.acceleration, lim.jerk))  # as the problem's (1e-30 too)
        if push is None:
            push = np.zeros(rows.size)
            ramp = 0.5 * by_acceleration + 0.5 * by_jerk / by_acceleration
        else:
            ramp = timing.pushed_ramp(push, by_acceleration, by_jerk)
        if line is not None:  # the line's own ramps: each must be as long as the problem's (see .problem)
            wind, follow = line[0][rows], line[1][rows]
            spare = st.stroke_margin * (wind + follow) + 1e-6
            violation = violation + np.maximum(ramp + spare - wind, 0.0) + np.maximum(ramp + spare - follow, 0.0)
        else:
            wind = follow = ramp = ramp * (1 + 3 * st.stroke_margin) + 1e-3
        q = self.q[rows]
        # The base joint turns the throw to its heading; a full turn either way where that fits better.
        over = np.full(rows.size, np.inf)
        base = turn
        for shift in (0.0, 2 * np.pi, -2 * np.pi):
            q0 = turn + shift
            reach = wind * np.abs(dq[:, 0])  # (a line's base joint does not move: 0)
            out = np.maximum(self.low[0] - (q0 - reach), 0.0) + np.maximum(q0 + reach - self.high[0], 0.0)
            better = out < over
            over, base = np.where(better, out, over), np.where(better, q0, base)
        q[:, 0] = base
        start, end = q - wind[:, None] * dq, q + follow[:, None] * dq
        outside = (np.maximum(self.low - start, 0.0) + np.maximum(start - self.high, 0.0)
                   + np.maximum(self.low - end, 0.0) + np.maximum(end - self.high, 0.0))
        violation = violation + outside[:, 1:].sum(axis=1) + over
        if line is not None:  # the ball's height along the line at the points the problem bounds
            f = self.fraction[rows]
            along, height = self._line_height
            for point in (0.0, 0.5 * f, 0.5 * (1.0 + f), 1.0):
                violation += np.maximum(st.min_height - np.interp(point, along, height), 0.0)
        else:  # the ball's height along the stroke, to second order in the path (the problem checks five points)
            z, vz, az = self.position[rows, 2], velocity[:, 2], acceleration[:, 2]
            for s in (-1.0, -0.5, 0.5, 1.0):
                violation += np.maximum(st.min_height - (z + s * ramp * vz + 0.5 * (s * ramp) ** 2 * az), 0.0)
        rate = timing_weight * timing.landing_rate(velocity, acceleration, flight) if timing_weight else 0.0
        key = np.where(violation <= 0.0, peak + rate, 10.0 + violation + rate)
        pick = np.argpartition(key, count)[:count] if count is not None and count < key.size else np.arange(key.size)
        order = pick[np.argsort(key[pick], kind="stable")]
        return Scored(index=rows[order], angle=angle[order], q=q[order], dq=dq[order], wind=wind[order],
                      follow=follow[order], flight=flight[order], peak=peak[order], violation=violation[order],
                      push=push[order])
