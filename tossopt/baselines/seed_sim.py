"""The seed's whole method in tossopt's simulator: its planner, its stroke and its release.

* **Planner**: :func:`tossopt.baselines.seed_plan` (differential evolution over ``(τ, λ)``).
* **Stroke**: the seed's constant-velocity stroke, a velocity step from rest
  (``q(t) = q_pre + (t/τ)(q_post − q_pre)``, ``dq = (q_post − q_pre)/τ`` on ``[0, τ]``, no
  ramp), fed as the reference to the same computed-torque arm controller tossopt's plans use.
  The reference acceleration is zero: the step's impulses at ``0`` and ``τ`` are left to the
  feedback, as a piecewise-linear trajectory into Drake's inverse-dynamics controller did.
* **Release**: the seed's launch-angle threshold controller (``simulate(..., release="seed")``,
  gripper commands at 20 Hz) with the thresholds it tried: −3°, 0°, +3°, +6°.

:func:`tossopt.simulate` duck-types its plan (``target``, ``approach_angle``, ``release``,
``trajectory``, ``robot``), so :class:`SeedThrow` wraps a :class:`SeedPlan` in those names and
needs no hook in the simulator. MuJoCo is imported only when :func:`simulate_seed` runs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..arrays import readonly as _readonly
from ..ballistics import descending_crossing
from ..robot import Robot, load_robot
from .seed import SeedPlan, seed_plan

if TYPE_CHECKING:
    from ..sim.result import SimResult

SEED_THRESHOLDS_DEG = (-3.0, 0.0, 3.0, 6.0)
"""The launch-angle thresholds [deg] the seed's release controller was run with."""


@dataclass(frozen=True, eq=False)
class SeedStroke:
    """The seed's velocity-step stroke as a trajectory :func:`tossopt.simulate` can track.

    Attributes:
        q_pre, q_post: (7,) ends of the stroke [rad].
        throw_time: τ [s], the whole stroke's duration (constant joint velocity over it).
        release_fraction: λ, the planned release point's share of the stroke.
    """

    q_pre: np.ndarray
    q_post: np.ndarray
    throw_time: float
    release_fraction: float

    def __post_init__(self) -> None:
        for name in ("q_pre", "q_post"):
            value = _readonly(getattr(self, name))
            if value.shape != (7,):
                raise ValueError(f"SeedStroke.{name} must have shape (7,), got {value.shape}")
            object.__setattr__(self, name, value)
        if not self.throw_time > 0:
            raise ValueError(f"throw_time must be positive [s], got {self.throw_time}")
        if not 0.0 <= self.release_fraction <= 1.0:
            raise ValueError(f"release_fraction must lie in [0, 1], got {self.release_fraction}")

    @property
    def stroke(self) -> np.ndarray:
        """(7,) ``q_post − q_pre`` [rad]."""
        return self.q_post - self.q_pre

    @property
    def duration(self) -> float:
        """τ [s]: the stroke ends at full speed (the simulator then holds ``q_post``)."""
        return self.throw_time

    @property
    def release_time(self) -> float:
        """λτ [s] from the start of the stroke."""
        return self.release_fraction * self.throw_time

    def sample(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Joint (q, dq, ddq, dddq) at ``times`` [s]: arrays of shape ``times.shape + (7,)``.

        ``dq`` is the constant stroke velocity on ``[0, τ]`` and zero outside; ``ddq`` and
        ``dddq`` are zero (the step's impulses are not representable).
        """
        t = np.asarray(times, dtype=float)
        s = (np.clip(t, 0.0, self.throw_time) / self.throw_time)[..., None]
        moving = ((t >= 0.0) & (t <= self.throw_time))[..., None]
        q = self.q_pre + s * self.stroke
        dq = np.where(moving, self.stroke / self.throw_time, 0.0)
        zeros = np.zeros_like(q)
        return q, dq, zeros, zeros.copy()

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Joint position [rad], velocity [rad/s] and acceleration [rad/s²] at ``t`` [s]."""
        if not 0.0 <= t <= self.duration + 1e-12:
            raise ValueError(f"t = {t} s is outside the stroke [0, {self.duration:.4f}] s")
        q, dq, ddq, _ = self.sample(np.array([t]))
        return q[0], dq[0], ddq[0]


@dataclass(frozen=True)
class SeedRelease:
    """The seed plan's release state, in the names of :class:`tossopt.Release`.

    Attributes:
        q, dq: (7,) [rad], [rad/s]. position: (3,) [m]. velocity: (3,) [m/s].
        time: λτ [s]. fraction: λ. throw_time: τ [s].
    """

    q: np.ndarray
    dq: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    time: float
    fraction: float
    throw_time: float

    @property
    def speed(self) -> float:
        """Ball speed at release [m/s]."""
        return float(np.linalg.norm(self.velocity))


@dataclass(frozen=True, eq=False)
class SeedThrow:
    """A :class:`SeedPlan` in the shape of a :class:`tossopt.Plan`, for simulation and figures.

    Attributes:
        target: (3,) [m]. approach_angle: the seed plan's predicted approach angle [rad] (the
            seed only bounded it at ≤ −45°; errors are measured against this, as the seed did).
        release: the planned release state. trajectory: the :class:`SeedStroke`.
        robot: the arm it was planned for. flight_time: predicted release-to-target time [s]
            (NaN if the predicted path never comes down through the target height).
        landing: (3,) predicted crossing of the target height [m]. seed: the underlying plan.
    """

    target: np.ndarray
    approach_angle: float
    release: SeedRelease
    trajectory: SeedStroke
    robot: Robot
    flight_time: float
    landing: np.ndarray
    seed: SeedPlan

    @classmethod
    def from_seed_plan(cls, plan: SeedPlan, robot: Robot) -> SeedThrow:
        """Wrap ``plan`` (made for ``robot``) for :func:`tossopt.simulate`."""
        stroke = SeedStroke(plan.q_pre, plan.q_post, plan.tau, plan.lam)
        release = SeedRelease(
            q=plan.release_q, dq=plan.release_dq, position=plan.release_position,
            velocity=plan.release_velocity, time=stroke.release_time, fraction=plan.lam, throw_time=plan.tau,
        )
        crossing = descending_crossing(plan.release_position, plan.release_velocity, float(plan.target[2]))
        return cls(
            target=plan.target, approach_angle=float(plan.approach_angle), release=release, trajectory=stroke,
            robot=robot, flight_time=crossing.time if crossing is not None else math.nan,
            landing=plan.predicted_landing, seed=plan,
        )

    @property
    def heading(self) -> float:
        """Heading of the target from the robot base [rad]."""
        return math.atan2(float(self.target[1]), float(self.target[0]))


def plan_seed_throw(target: np.ndarray, robot: Robot | None = None) -> SeedThrow:
    """Plan a throw with the seed's planner and wrap it for simulation.

    Args:
        target: (3,) [m] in the base frame.
        robot: default ``load_robot("iiwa7", "seed")``; its limits decide whether the simulated
            arm's torques are clipped (``"datasheet"``) or not (``"seed"``, as in the seed's Drake).

    Raises:
        InvalidRequest: for a malformed target.
    """
    robot = load_robot("iiwa7", "seed") if robot is None else robot
    return SeedThrow.from_seed_plan(seed_plan(target, robot), robot)


def simulate_seed(throw: SeedThrow, threshold_deg: float = 0.0, **options: object) -> SimResult:
    """Simulate a seed throw with the seed's launch-angle release at ``threshold_deg`` [deg].

    Args:
        throw: from :func:`plan_seed_throw` or :meth:`SeedThrow.from_seed_plan`.
        threshold_deg: one of the seed's −3, 0, +3, +6 (any value is accepted).
        **options: passed on to :func:`tossopt.simulate` (``dt``, ``gains``, ...).

    Returns:
        The :class:`tossopt.sim.SimResult`.
    """
    from ..sim import simulate

    return simulate(throw, release="seed", threshold_deg=threshold_deg, **options)  # type: ignore[arg-type]
