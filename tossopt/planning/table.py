"""Release configurations of one robot, scored in bulk for any target: the planner's global stage.

The base joint only turns a throw: a release configuration with the base joint at zero,
turned by ``θ``, throws to every target on a circle about the base axis. So the table holds
configurations with the base joint at zero (quasi-random, over the other joints' ranges) and,
for each, its ball position, gripper axes and the weighted pseudo-inverse of its Jacobian
(forward kinematics and Jacobian from CasADi, evaluated over the whole table at once).

For a target at horizontal distance ``D`` and height ``z`` and an exact approach angle ``α``,
each configuration's throw follows in closed form (see :meth:`ReleaseTable.score`):

* the launch direction lies in the plane between the finger pads (the clean-release cone's
  axis) and points at the target: its elevation is ``tan γ = tan|α| − 2 h / d`` (seed,
  Appendix A), with ``h`` the drop from release to target and ``d`` the horizontal distance,
  which fixes the launch heading up to two branches;
* the horizontal speed is ``v_h² = g d² / (2 (d tan|α| − h))``;
* the gentlest joint velocity for that ball velocity, ``dq = W (J W)⁺ v`` with ``W`` the
  joint-speed limits, and its peak ratio to the limits;
* the ramp from rest and the stop at the joints' acceleration and jerk limits, and whether
  both stroke ends stay inside the joint ranges (the base joint's turn included).

The best-scored configurations are the starts that the full problem polishes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np
from scipy.stats import qmc

from ..ballistics import GRAVITY
from ..kinematics import FrameKinematics
from ..robot import Limits
from .problem import ProblemSettings, Stroke

TABLE_SIZE = 2**13
"""Configurations in a free-stroke table: 8,192 quasi-random ones (built in about a second;
the coverage benchmark measures what a larger one would add)."""
LINE_SIZE = 512
"""Release points along a fixed stroke line."""
MIN_THROW = 0.1
"""Shortest horizontal throw [m] from the release point the closed form is used for (nearer, the
launch heading is ill-defined)."""


def _wrap(angle: np.ndarray) -> np.ndarray:
    return (angle + np.pi) % (2 * np.pi) - np.pi


@dataclass(frozen=True)
class Scored:
    """Throws of one request from table configurations, best first (arrays of equal length).

    Attributes:
        index: the configuration's row in the table. angle: the approach angle used [rad].
        q, dq: the release state, base joint turned to the target [rad, rad/s].
        wind, follow, flight, acc, jerk: the rest of a start vector (see :mod:`.problem`).
        peak: the largest joint speed / limit. violation: how far the closed-form throw is from
            every bound the table checks (0: none violated).
    """

    index: np.ndarray
    angle: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    wind: np.ndarray
    follow: np.ndarray
    flight: np.ndarray
    acc: np.ndarray
    jerk: np.ndarray
    peak: np.ndarray
    violation: np.ndarray

    def __len__(self) -> int:
        return int(self.index.size)

    @property
    def feasible(self) -> np.ndarray:
        return self.violation <= 0.0


class ReleaseTable:
    """The table of one robot's kinematics, limits and stroke (see the module's docstring)."""

    def __init__(self, kinematics: FrameKinematics, limits: Limits, settings: ProblemSettings,
                 stroke: Stroke, *, size: int | None = None, seed: int = 0) -> None:
        self.limits, self.settings, self.stroke = limits, settings, stroke
        n = kinematics.nq
        low = limits.position_lower + settings.position_margin
        high = limits.position_upper - settings.position_margin
        self.low, self.high = low, high
        if stroke.kind == "free":
            sample = qmc.Sobol(n - 1, scramble=True, seed=seed).random(size or TABLE_SIZE)
            q = np.zeros((sample.shape[0], n))
            q[:, 1:] = low[1:] + sample * (high[1:] - low[1:])
            self.direction: np.ndarray | None = None
        else:
            assert stroke.pre is not None and stroke.post is not None
            fractions = np.linspace(0.02, 0.98, size or LINE_SIZE)
            q = stroke.pre + fractions[:, None] * (stroke.post - stroke.pre)
            q[:, 0] = 0.0
            self.direction = np.array(stroke.post - stroke.pre, float)
            self.direction[0] = 0.0
        qs = ca.SX.sym("q", n)
        rows = ca.vertcat(kinematics.position(qs), ca.vec(kinematics.rotation(qs)),
                          ca.vec(kinematics.jacobian(qs)))
        out = np.array(ca.Function("table", [qs], [rows]).map(q.shape[0])(q.T)).T
        self.q = q
        self.position = out[:, :3]
        rotation = out[:, 3:12].reshape(-1, 3, 3).transpose(0, 2, 1)  # column-major
        self.finger_normal, self.palm_axis = rotation[:, :, 0], rotation[:, :, 1]
        jacobian = out[:, 12:].reshape(-1, n, 3).transpose(0, 2, 1)  # (N, 3, n)
        weighted = jacobian * limits.velocity  # J W
        gram = weighted @ weighted.transpose(0, 2, 1) + 1e-12 * np.eye(3)
        # (J W)⁺ = (J W)ᵀ (J W (J W)ᵀ)⁻¹: joint-speed ratios for a ball velocity, (N, n, 3).
        self.pinv = np.linalg.solve(gram, weighted).transpose(0, 2, 1)
        self.jacobian = jacobian
        keep = self.position[:, 2] >= settings.min_height
        for name in ("q", "position", "finger_normal", "palm_axis", "pinv", "jacobian"):
            setattr(self, name, getattr(self, name)[keep])

    def __len__(self) -> int:
        return int(self.q.shape[0])

    # -- scoring ----------------------------------------------------------------------------------
    def score(self, distance: float, height: float, heading: float, angles: np.ndarray) -> Scored:
        """Every configuration's throw to the target at ``distance`` [m] from the base axis,
        ``height`` [m] and ``heading`` [rad], at each of ``angles`` [rad] (negative), best first."""
        if self.direction is not None:
            return self._score_line(distance, height, heading, angles)
        N = len(self)
        tan_a = np.tan(np.abs(np.asarray(angles, float)))
        # Rows: configuration × angle × launch branch.
        rows = np.arange(N).repeat(tan_a.size * 2)
        tan_a = np.tile(tan_a.repeat(2), N)
        branch = np.tile([1.0, -1.0], N * (tan_a.size // (2 * N)))
        p, normal = self.position[rows], self.finger_normal[rows]
        drop = p[:, 2] - height
        rho = np.hypot(normal[:, 0], normal[:, 1]) + 1e-12
        phi_n = np.arctan2(normal[:, 1], normal[:, 0])
        p_xy2 = p[:, 0] ** 2 + p[:, 1] ** 2
        d = np.full(rows.size, max(distance, 0.1))
        ok = np.ones(rows.size, bool)
        for _ in range(6):  # the launch elevation depends on d, and d on the launch heading
            tan_g = tan_a - 2 * drop / np.maximum(d, 1e-3)
            c = -tan_g * normal[:, 2] / rho
            ok = np.abs(c) <= 1.0
            phi = phi_n + branch * np.arccos(np.clip(c, -1.0, 1.0))
            ex, ey = np.cos(phi), np.sin(phi)
            pe = p[:, 0] * ex + p[:, 1] * ey
            disc = pe**2 - p_xy2 + distance**2
            ok &= disc >= 0
            d = np.maximum(-pe + np.sqrt(np.maximum(disc, 0.0)), 1e-3)
        rise = d * tan_a - drop
        ok &= (rise > 1e-6) & (d >= MIN_THROW)
        v_h = np.sqrt(GRAVITY * d**2 / (2 * np.maximum(rise, 1e-6)))
        tan_g = tan_a - 2 * drop / d
        ok &= d / v_h >= self.settings.min_flight_time
        velocity = np.stack([v_h * ex, v_h * ey, v_h * tan_g], axis=1)
        speed = np.linalg.norm(velocity, axis=1)
        palm = np.einsum("ij,ij->i", self.palm_axis[rows], velocity) / np.maximum(speed, 1e-9)
        violation = np.maximum(-math.sin(self.settings.palm_angle) - palm, 0.0)
        # The fixed point above converges to the plane between the pads; where it has not yet,
        # the launch must at least lie inside the clean-release cone about it.
        off_plane = np.abs(np.einsum("ij,ij->i", normal, velocity)) / np.maximum(speed, 1e-9)
        violation = violation + np.maximum(off_plane - math.sin(self.settings.clean_release_angle), 0.0)
        ratios = np.einsum("ijk,ik->ij", self.pinv[rows], velocity)
        # Where the closed form has no throw (no launch heading in the finger plane, or none
        # that rises enough), the row is kept as a rough start, ranked after all others.
        violation = violation + np.where(ok, 0.0, 10.0)
        target_xy = p[:, :2] + d[:, None] * np.stack([ex, ey], axis=1)
        turn = _wrap(heading - np.arctan2(target_xy[:, 1], target_xy[:, 0]))
        return self._finish(rows, -np.arctan(tan_a), ratios, turn, d, v_h, violation)

    def _score_line(self, distance: float, height: float, heading: float, angles: np.ndarray) -> Scored:
        """:meth:`score` for a fixed stroke line: the launch direction is the line's own, so only
        its speed is free; the approach angle it gives is compared with the requested ones."""
        assert self.direction is not None
        N = len(self)
        angles = np.asarray(angles, float)
        rows = np.arange(N).repeat(angles.size)
        wanted = np.tile(angles, N)
        p = self.position[rows]
        v_dir = np.einsum("ijk,k->ij", self.jacobian[rows], self.direction)
        horizontal = np.hypot(v_dir[:, 0], v_dir[:, 1]) + 1e-12
        e = v_dir[:, :2] / horizontal[:, None]
        tan_g = v_dir[:, 2] / horizontal
        pe = p[:, 0] * e[:, 0] + p[:, 1] * e[:, 1]
        disc = pe**2 - (p[:, 0] ** 2 + p[:, 1] ** 2) + distance**2
        ok = disc >= 0
        d = np.maximum(-pe + np.sqrt(np.maximum(disc, 0.0)), 1e-3)
        drop = p[:, 2] - height
        rise = d * tan_g + drop
        ok &= (rise > 1e-6) & (d >= MIN_THROW)
        v_h = np.sqrt(GRAVITY * d**2 / (2 * np.maximum(rise, 1e-6)))
        ok &= d / v_h >= self.settings.min_flight_time
        tan_land = -tan_g - 2 * drop / d  # the approach angle this throw arrives at
        scale = v_h / horizontal  # joint speed = scale · direction
        ratios = scale[:, None] * (self.direction / self.limits.velocity)[None, :]
        violation = np.abs(np.arctan(tan_land) - wanted) + np.where(ok, 0.0, 10.0)
        target_xy = p[:, :2] + d[:, None] * e
        turn = _wrap(heading - np.arctan2(target_xy[:, 1], target_xy[:, 0]))
        return self._finish(rows, wanted, ratios, turn, d, v_h, violation)

    def _finish(self, rows: np.ndarray, angle: np.ndarray, ratios: np.ndarray, turn: np.ndarray,
                d: np.ndarray, v_h: np.ndarray, violation: np.ndarray) -> Scored:
        lim, st = self.limits, self.settings
        dq = ratios * lim.velocity
        peak = np.max(np.abs(ratios), axis=1)
        violation = violation + np.maximum(peak - 1.0, 0.0)
        share = np.maximum(np.abs(dq), 1e-9)
        acc = np.min(lim.acceleration / share, axis=1)
        jerk = np.min(lim.jerk / share, axis=1)
        ramp = (1 / (2 * acc) + acc / (2 * jerk)) * (1 + 3 * st.stroke_margin) + 1e-3
        q = self.q[rows].copy()
        # The base joint turns the throw to its heading; a full turn either way where that fits better.
        base_low, base_high = self.low[0], self.high[0]
        best = None
        for shift in (0.0, 2 * np.pi, -2 * np.pi):
            q0 = turn + shift
            ends = np.stack([q0 - ramp * dq[:, 0], q0 + ramp * dq[:, 0], q0], axis=1)
            over = np.maximum(base_low - ends.min(axis=1), 0.0) + np.maximum(ends.max(axis=1) - base_high, 0.0)
            if best is None:
                best, base = over, q0
            else:
                better = over < best
                best, base = np.where(better, over, best), np.where(better, q0, base)
        assert best is not None
        q[:, 0] = base
        q_pre, q_post = q - ramp[:, None] * dq, q + ramp[:, None] * dq
        outside = (np.maximum(self.low - q_pre, 0.0) + np.maximum(q_pre - self.high, 0.0)
                   + np.maximum(self.low - q_post, 0.0) + np.maximum(q_post - self.high, 0.0))
        violation = violation + outside[:, 1:].sum(axis=1) + best
        order = np.lexsort((peak, violation))
        return Scored(index=rows[order], angle=angle[order], q=q[order], dq=dq[order],
                      wind=ramp[order], follow=ramp[order], flight=(d / v_h)[order], acc=acc[order],
                      jerk=jerk[order], peak=peak[order], violation=violation[order])
