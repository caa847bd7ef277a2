"""The seed's Fig. 4: its cost over the release fraction λ and throw time τ of its fixed stroke.

The numbers behind :func:`tossopt.viz.figures.cost_landscape` (no matplotlib here): the seed's
stroke toward a target, its cost at one ``(λ, τ)``, and the cost over a grid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..ballistics import seed_prediction
from ..errors import InvalidRequest
from ..robot import Robot, load_robot

SEED_TARGET = (-3.0, 3.0, 0.0)
"""The target [m] of the seed's Fig. 4."""

SEED_APPROACH_LIMIT = -math.pi / 4
"""The seed's cost penalises predicted approach angles above −45° [rad]."""


def _target(target: Any) -> np.ndarray:
    """A (3,) finite target [m], or :class:`InvalidRequest`."""
    try:
        point = np.asarray(target, dtype=float).reshape(3)
    except (TypeError, ValueError) as exc:
        raise InvalidRequest(f"target must be three numbers (x, y, z) [m], got {target!r}") from exc
    if not np.all(np.isfinite(point)):
        raise InvalidRequest(f"target must be finite, got {point.tolist()}")
    return point


def seed_stroke(target: Any) -> tuple[np.ndarray, np.ndarray]:
    """The seed's fixed throw stroke toward ``target`` [m]: ``(q_pre, q_post)`` [rad].

    ``q_pre = (φ', 0, 0, 1.9, 0, −1.9, 0)`` and ``q_post = (φ', 0, 0, 0.4, 0, −0.4, 0)`` with
    ``φ'`` the target's heading from the base minus π, wrapped to [−π, π).
    """
    target = _target(target)
    heading = math.atan2(target[1], target[0])
    base = (heading - math.pi + math.pi) % (2 * math.pi) - math.pi
    q_pre = np.array([base, 0.0, 0.0, 1.9, 0.0, -1.9, 0.0])
    q_post = np.array([base, 0.0, 0.0, 0.4, 0.0, -0.4, 0.0])
    return q_pre, q_post


def seed_cost(robot: Robot, target: Any, release_fraction: float, throw_time: float) -> float:
    """The seed's cost of releasing at ``(λ, τ)`` on its stroke toward ``target``.

    ``(Δz − Δẑ)² + max(φ̂ + π/4, 0)²`` with ``Δz`` the target's height below the release
    [m], ``Δẑ`` and ``φ̂`` [rad] the seed's predictions (``ballistics.seed_prediction``), the
    release state from ``robot.object_state`` at ``q_pre + λ (q_post − q_pre)`` moving at
    ``(q_post − q_pre)/τ``.

    Args:
        robot: the robot (its numeric kinematics).
        target: (3,) [m].
        release_fraction: λ. throw_time: τ [s].

    Returns:
        The cost [m² + rad²].
    """
    target = _target(target)
    if not (isinstance(throw_time, (int, float, np.floating, np.integer)) and 0 < throw_time < math.inf):
        raise InvalidRequest(f"throw_time must be a positive number of seconds, got {throw_time!r}")
    q_pre, q_post = seed_stroke(target)
    q = q_pre + release_fraction * (q_post - q_pre)
    position, velocity = robot.object_state(q, (q_post - q_pre) / throw_time)
    dz_hat, phi_hat = seed_prediction(position, velocity, target)
    return float((target[2] - position[2] - dz_hat) ** 2 + max(phi_hat - SEED_APPROACH_LIMIT, 0.0) ** 2)


def transformed_cost(cost: np.ndarray) -> np.ndarray:
    """The seed's display transform ``f(x) = 1 − min(6, log(1 + x))``: 1 at zero cost, −5 at worst."""
    return 1.0 - np.minimum(6.0, np.log1p(np.asarray(cost, dtype=float)))


@dataclass(frozen=True)
class CostGrid:
    """The seed's cost over a (λ, τ) grid.

    Attributes:
        release_fractions: (L,) λ values. throw_times: (T,) τ values [s].
        cost: (T, L) seed cost. target: (3,) [m].
    """

    release_fractions: np.ndarray
    throw_times: np.ndarray
    cost: np.ndarray
    target: np.ndarray

    def __repr__(self) -> str:
        lam, tau = self.minimum
        target = ", ".join(f"{round(float(v), 3) + 0.0:g}" for v in self.target)
        return (f"CostGrid(target ({target}) m, {len(self.release_fractions)} λ × {len(self.throw_times)} τ, "
                f"minimum {float(np.min(self.cost)):.3g} at λ = {lam:.3f}, τ = {tau:.3f} s)")

    @property
    def minimum(self) -> tuple[float, float]:
        """(λ, τ [s]) of the lowest grid cost."""
        i, j = np.unravel_index(int(np.argmin(self.cost)), self.cost.shape)
        return float(self.release_fractions[j]), float(self.throw_times[i])


def seed_cost_grid(target: Any = SEED_TARGET, *, robot: Robot | None = None,
                   release_fractions: np.ndarray | None = None,
                   throw_times: np.ndarray | None = None) -> CostGrid:
    """Evaluate the seed's cost over λ ∈ [0.1, 0.9] and τ ∈ [1e-3, 3] s (the seed's Fig. 4).

    The release position depends on λ only and the velocity is ``J(q) (q_post − q_pre) / τ``,
    so the kinematics run once per λ and the velocity scales with ``1/τ``.

    Args:
        target: (3,) [m]; the seed's (−3, 3, 0) by default.
        robot: defaults to ``load_robot("iiwa7")``.
        release_fractions: λ grid, default 161 values over [0.1, 0.9].
        throw_times: τ grid [s], default 300 values over [1e-3, 3].
    """
    robot = robot or load_robot("iiwa7")
    target = _target(target)
    lams = np.linspace(0.1, 0.9, 161) if release_fractions is None else np.asarray(release_fractions, float)
    taus = np.linspace(1e-3, 3.0, 300) if throw_times is None else np.asarray(throw_times, float)
    if lams.ndim != 1 or taus.ndim != 1 or not (lams.size and taus.size):
        raise InvalidRequest(f"release_fractions and throw_times must be non-empty 1-D grids, got shapes "
                             f"{lams.shape} and {taus.shape}")
    if not (np.all(np.isfinite(lams)) and np.all(np.isfinite(taus)) and np.all(taus > 0)):
        raise InvalidRequest("release_fractions must be finite and throw_times finite and positive [s]")
    q_pre, q_post = seed_stroke(target)
    stroke = q_post - q_pre
    cost = np.empty((len(taus), len(lams)))
    for j, lam in enumerate(lams):
        position, unit_velocity = robot.object_state(q_pre + lam * stroke, stroke)
        dz = target[2] - position[2]
        for i, tau in enumerate(taus):
            dz_hat, phi_hat = seed_prediction(position, unit_velocity / tau, target)
            cost[i, j] = (dz - dz_hat) ** 2 + max(phi_hat - SEED_APPROACH_LIMIT, 0.0) ** 2
    return CostGrid(lams, taus, cost, target)
