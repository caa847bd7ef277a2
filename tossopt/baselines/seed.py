"""The seed's planner (its §III-B and §III-D, eqs. 10–20), rebuilt faithfully as a baseline.

The seed throws with a fixed joint-space stroke: joint A1 turns the arm to the target's heading
and joints A4 and A6 sweep from ``q_pre`` to ``q_post`` at constant speed over ``τ`` [s] (eq. 13),
a velocity step from rest. The ball is released at the fraction ``λ`` of the stroke (eq. 12).
SciPy's differential evolution (seed 43, default settings otherwise) picks ``(τ, λ)`` to minimise

    (Δz − Δẑ)² + max(φ̂ + 45°, 0)²                                         (eq. 15)

with ``Δẑ`` and ``φ̂`` predicted by eqs. 18–20, a penalty of 1000 when the release velocity points
away from the target, and, once the cost is below 1e-6, ``−τ²`` added so the slowest throw that
works wins. Joint limits play no part, as in the seed; :class:`SeedPlan` reports how far over
them the throw goes.

Choices the paper leaves open, and what this module does:

* **Angle units.** Eq. 15 writes 45° but ``φ̂`` (eq. 20) is an ``arctan``, in radians. The 45°
  term is taken in radians, ``max(φ̂ + π/4, 0)²``, so both terms of the cost use SI units; the
  bound it enforces (``φ̂ ≤ −45°``) is the same either way, only the weight of a violation differs.
* **Heading.** Eq. 9 from the robot base (the world origin) to the target; A1 is set to
  ``heading − π`` wrapped into ``(−π, π]``, as the seed's code did (the arm swings over its back).
* **Distance in eq. 18.** The horizontal distance from release to target (eq. 7), so the time
  ``t_land`` meets the target's distance by construction; only height and angle are matched.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np
from scipy.optimize import differential_evolution

from ..ballistics import descending_crossing, seed_prediction
from ..errors import InvalidRequest
from ..robot import Robot, load_robot

SEED_PRE = (0.0, 0.0, 0.0, 1.9, 0.0, -1.9, 0.0)
"""The seed's pre-throw configuration (eq. 10) [rad]; A1 is replaced by the heading."""
SEED_POST = (0.0, 0.0, 0.0, 0.4, 0.0, -0.4, 0.0)
"""The seed's post-throw configuration (eq. 11) [rad]; A1 is replaced by the heading."""
TAU_BOUNDS = (1e-3, 3.0)
"""Bounds of the stroke time τ [s] the seed's optimiser searched."""
LAMBDA_BOUNDS = (0.1, 0.9)
"""Bounds of the release fraction λ [-] the seed's optimiser searched."""
DE_SEED = 43
"""The seed's random seed for ``differential_evolution`` (legacy ``RandomState`` stream)."""
AWAY_PENALTY = 1000.0
"""The cost of a release velocity pointing away from the target."""
SLOWEST_THRESHOLD = 1e-6
"""Below this cost the seed subtracts ``τ²``, preferring the slowest working throw."""
MAX_APPROACH = -math.pi / 4
"""The steepest-allowed bound of eq. 15: the approach angle must be at most −45° [rad]."""


def _readonly(values: object, shape: tuple[int, ...]) -> np.ndarray:
    array = np.array(values, dtype=float)
    if array.shape != shape:
        raise InvalidRequest(f"expected an array of shape {shape}, got shape {array.shape}")
    array.setflags(write=False)
    return array


def _check_target(target: object) -> np.ndarray:
    point = np.asarray(target, dtype=float)
    if point.shape != (3,) or not np.all(np.isfinite(point)):
        raise InvalidRequest(f"target must be 3 finite numbers [m], got {target!r}")
    if math.hypot(point[0], point[1]) < 1e-9:
        raise InvalidRequest(
            f"target {tuple(point)} lies above the robot base, where the heading (eq. 9) is undefined;"
            " move it horizontally away from the base"
        )
    return point


def seed_stroke(
    target: np.ndarray,
    *,
    pre: tuple[float, ...] | np.ndarray = SEED_PRE,
    post: tuple[float, ...] | np.ndarray = SEED_POST,
) -> tuple[float, np.ndarray, np.ndarray]:
    """The seed's stroke towards ``target`` (eqs. 9–11).

    Args:
        target: (3,) [m] in the world frame, whose origin is the robot base.
        pre, post: (7,) [rad] the stroke's ends; their A1 entry is replaced by ``heading − π``.

    Returns:
        ``(heading, q_pre, q_post)``: the heading [rad] from the base to the target (eq. 9) and
        the two (7,) configurations [rad].

    Raises:
        InvalidRequest: for a malformed target or one straight above the base.
    """
    point = _check_target(target)
    heading = math.atan2(point[1], point[0])
    a1 = heading - math.pi
    if a1 <= -math.pi:
        a1 += 2 * math.pi
    q_pre, q_post = np.array(pre, dtype=float), np.array(post, dtype=float)
    if q_pre.shape != (7,) or q_post.shape != (7,):
        raise InvalidRequest(f"pre and post must be 7 joint angles [rad], got {q_pre} and {q_post}")
    q_pre[0] = q_post[0] = a1
    return heading, q_pre, q_post


def seed_cost(
    x: np.ndarray,
    robot: Robot,
    target: np.ndarray,
    q_pre: np.ndarray,
    q_post: np.ndarray,
    slowest_bonus: bool = True,
) -> float:
    """The seed's objective (eq. 15 with its penalty and bonus) at ``x = (τ, λ)``.

    Args:
        x: (2,) the stroke time τ [s] and the release fraction λ [-].
        robot: supplies the forward kinematics and Jacobian of the ball centre (eqs. 16–17).
        target: (3,) [m]. q_pre, q_post: (7,) [rad], e.g. from :func:`seed_stroke`.
        slowest_bonus: subtract τ² [s²] once the cost is below 1e-6, as the seed's optimiser
            did; pass ``False`` for the plain cost (e.g. to plot the landscape, Fig. 4).

    Returns:
        ``(Δz − Δẑ)² + max(φ̂ + π/4, 0)²`` in [m²] and [rad²] summed; ``1000`` if the release
        velocity's horizontal part points away from the target.
    """
    tau, lam = float(x[0]), float(x[1])
    target = np.asarray(target, dtype=float)
    stroke = np.asarray(q_post, dtype=float) - np.asarray(q_pre, dtype=float)
    release, velocity = robot.object_state(np.asarray(q_pre, dtype=float) + lam * stroke, stroke / tau)
    if float(np.dot(velocity[:2], target[:2] - release[:2])) < 0:
        return AWAY_PENALTY
    dz_hat, phi_hat = seed_prediction(release, velocity, target)
    dz = target[2] - release[2]
    cost = (dz - dz_hat) ** 2 + max(phi_hat - MAX_APPROACH, 0.0) ** 2
    if slowest_bonus and cost < SLOWEST_THRESHOLD:
        cost -= tau**2
    return float(cost)


@dataclass(frozen=True)
class SeedPlan:
    """The seed planner's throw for one target.

    Attributes:
        target: (3,) [m]. heading: eq. 9 from the base to the target [rad].
        tau: stroke time τ [s]. lam: release fraction λ [-].
        q_pre, q_post: (7,) the stroke's ends [rad].
        release_q: (7,) configuration at release [rad]. release_dq: (7,) joint velocity [rad/s].
        release_position: (3,) ball centre at release [m]. release_velocity: (3,) [m/s].
        cost: eq. 15 at the solution, without the τ² bonus [m² + rad²].
        objective: the value the optimiser minimised (cost − τ² when cost < 1e-6).
        evaluations: cost evaluations of differential evolution (its ``nfev``).
        planning_time: wall-clock time of the optimisation [s].
        predicted_landing: (3,) [m] where the ballistic path from the release state crosses the
            target's height on the way down (NaN if it never does).
        approach_angle: the angle of the velocity there [rad] (NaN if it never gets there).
        max_speed_ratio: the largest ``|dq_i| / v_i`` over the joints for the robot's velocity
            limits ``v`` [-]; the seed ignored limits, so this may exceed 1.
        within_limits: every joint speed within its velocity limit.
        within_position_limits: both ends of the stroke inside the joint ranges.
        limits: the name of the limits profile the ratios refer to.
    """

    target: np.ndarray
    heading: float
    tau: float
    lam: float
    q_pre: np.ndarray
    q_post: np.ndarray
    release_q: np.ndarray
    release_dq: np.ndarray
    release_position: np.ndarray
    release_velocity: np.ndarray
    cost: float
    objective: float
    evaluations: int
    planning_time: float
    predicted_landing: np.ndarray
    approach_angle: float
    max_speed_ratio: float
    within_limits: bool
    within_position_limits: bool
    limits: str

    def __post_init__(self) -> None:
        shapes = {
            "target": (3,),
            "q_pre": (7,),
            "q_post": (7,),
            "release_q": (7,),
            "release_dq": (7,),
            "release_position": (3,),
            "release_velocity": (3,),
            "predicted_landing": (3,),
        }
        for name, shape in shapes.items():
            object.__setattr__(self, name, _readonly(getattr(self, name), shape))
        if not self.tau > 0:
            raise InvalidRequest(f"tau must be positive [s], got {self.tau}")
        if not 0 <= self.lam <= 1:
            raise InvalidRequest(f"lam must lie in [0, 1], got {self.lam}")

    @property
    def reached_target(self) -> bool:
        """Whether the cost fell below the seed's own threshold of 1e-6."""
        return self.cost < SLOWEST_THRESHOLD

    def velocity_step(self, t: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The seed's commanded stroke (eq. 13) at time(s) ``t`` [s] from its start.

        ``q(t) = q_pre + (t/τ)(q_post − q_pre)`` with ``t`` clipped to ``[0, τ]``; the commanded
        velocity is ``(q_post − q_pre)/τ`` on ``[0, τ]`` and zero outside it (a step from rest).

        Returns:
            ``(q, dq)``: (7,) or (n, 7) [rad] and [rad/s] for scalar or (n,) ``t``.
        """
        times = np.asarray(t, dtype=float)
        s = np.clip(times, 0.0, self.tau)[..., None] / self.tau
        stroke = self.q_post - self.q_pre
        moving = ((times >= 0) & (times <= self.tau))[..., None]
        return self.q_pre + s * stroke, np.where(moving, stroke / self.tau, 0.0)

    def save(self, path: str | Path) -> None:
        """Write the plan to a JSON file, to replay or compare later."""
        data = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in asdict(self).items()}
        Path(path).write_text(json.dumps(data, indent=1, allow_nan=True))

    @classmethod
    def load(cls, path: str | Path) -> SeedPlan:
        """Read a plan written by :meth:`save`."""
        data = json.loads(Path(path).read_text())
        return cls(**{f.name: data[f.name] for f in fields(cls)})


def seed_plan(
    target: np.ndarray,
    robot: Robot | None = None,
    *,
    pre: tuple[float, ...] | np.ndarray = SEED_PRE,
    post: tuple[float, ...] | np.ndarray = SEED_POST,
) -> SeedPlan:
    """Plan a throw to ``target`` with the seed's method (§III-D).

    Args:
        target: (3,) [m] in the world frame (origin at the robot base).
        robot: the arm; default ``load_robot("iiwa7", "seed")``. Its limits are only reported.
        pre, post: (7,) [rad] the stroke's ends (the paper's three-pointer used
            q4 2.1→0.6, q6 −1.95→−0.3); A1 is replaced by ``heading − π``.

    Returns:
        The :class:`SeedPlan`. It is returned even when the optimiser found no throw (check
        ``reached_target`` or ``cost``), as the seed's planner did.

    Raises:
        InvalidRequest: for a malformed target or stroke.
    """
    robot = load_robot("iiwa7", "seed") if robot is None else robot
    point = _check_target(target)
    heading, q_pre, q_post = seed_stroke(point, pre=pre, post=post)
    start = time.perf_counter()
    result = differential_evolution(
        seed_cost, [TAU_BOUNDS, LAMBDA_BOUNDS], args=(robot, point, q_pre, q_post), seed=DE_SEED
    )
    planning_time = time.perf_counter() - start
    tau, lam = float(result.x[0]), float(result.x[1])
    stroke = q_post - q_pre
    release_q, release_dq = q_pre + lam * stroke, stroke / tau
    position, velocity = robot.object_state(release_q, release_dq)
    crossing = descending_crossing(position, velocity, float(point[2]))
    limits = robot.limits
    ratio = float(np.max(np.abs(release_dq) / limits.velocity))
    inside = all(
        bool(np.all((q >= limits.position_lower) & (q <= limits.position_upper))) for q in (q_pre, q_post)
    )
    return SeedPlan(
        target=point,
        heading=heading,
        tau=tau,
        lam=lam,
        q_pre=q_pre,
        q_post=q_post,
        release_q=release_q,
        release_dq=release_dq,
        release_position=position,
        release_velocity=velocity,
        cost=seed_cost(result.x, robot, point, q_pre, q_post, slowest_bonus=False),
        objective=float(result.fun),
        evaluations=int(result.nfev),
        planning_time=planning_time,
        predicted_landing=crossing.position if crossing else np.full(3, np.nan),
        approach_angle=crossing.approach_angle if crossing else math.nan,
        max_speed_ratio=ratio,
        within_limits=ratio <= 1.0,
        within_position_limits=inside,
        limits=limits.name,
    )
