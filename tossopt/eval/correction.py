"""Closing the loop once: throw, observe the miss, correct the release timing and the aim, throw again.

Under a :class:`~tossopt.sim.Perturbation` most of the miss is systematic: a gripper slower or
faster than the controller believes, another ball mass, an off-centre grasp and other friction
are the same on every throw of the same cell. :func:`correct_once` closes the loop on that: it
throws once, observes where the ball landed, puts as much of the miss as it can down to a
release-time error (:func:`timing_fit`) and opens that much earlier next time, re-plans for
the target shifted by minus the rest of the miss (warm-started from the first plan) and throws
again in the same cell (the sensor noise, being random, gets a fresh stream). It reports the
second throw's miss of the *original* target.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InvalidRequest, TossoptError
from ..validation import finite_number


@dataclass(frozen=True, eq=False)
class CorrectedThrow:
    """A throw, its observed miss, and the throw re-planned to cancel it.

    Attributes:
        target: (3,) the original target [m].
        first: the first (open-loop) :class:`~tossopt.sim.SimResult`.
        aim: (3,) the target the second throw was planned for: ``target − miss`` [m], or NaN.
        second: the second throw's result, or ``None`` if there was none (no landing, or the
            shifted target was refused: ``refusal``).
        refusal: the planner's message if it refused the shifted target.
        timing_error: the release-time error the first miss was put down to [s] (0 without
            the timing correction): the second throw's controller opens that much earlier.
    """

    target: np.ndarray
    first: Any
    aim: np.ndarray
    second: Any | None
    refusal: str | None = None
    timing_error: float = 0.0

    def __repr__(self) -> str:
        first = f"first throw {100 * float(self.first.xy_error):.2f} cm off" if self.first.landed else \
            "first throw did not land"
        if self.second is None:
            second = f"refused: {self.refusal}" if self.refusal else "no second throw"
        else:
            second = f"second throw {100 * self.xy_error:.2f} cm off"
        timing = f", timing {1e3 * self.timing_error:+.1f} ms" if self.timing_error else ""
        return f"CorrectedThrow({first}, {second}{timing})"

    @property
    def miss(self) -> np.ndarray:
        """(2,) the first throw's horizontal landing minus the target [m]."""
        return np.asarray(self.first.landing[:2] - self.target[:2])

    @property
    def xy_error(self) -> float:
        """The second throw's horizontal distance to the original target [m] (NaN without one)."""
        if self.second is None or not self.second.landed:
            return math.nan
        return float(np.linalg.norm(self.second.landing[:2] - self.target[:2]))


def approach_request(plan: Any) -> float | tuple[float, float]:
    """The approach-angle request [rad] a plan was made for (its own angle if it does not say)."""
    request = getattr(plan, "requested_angle", None)
    if request is None:
        return float(plan.approach_angle)
    return float(request.low) if request.exact else (float(request.low), float(request.high))


def check_plan(plan: Any, caller: str) -> None:
    """Raise :class:`InvalidRequest` unless ``plan`` has what a tossopt plan has (``caller`` names the function)."""
    missing = [name for name in ("robot", "target", "trajectory", "release") if not hasattr(plan, name)]
    if missing:
        raise InvalidRequest(f"{caller}() takes a plan from tossopt.plan(...), got {type(plan).__name__} without "
                             f"{', '.join(missing)}")


def timing_fit(plan: Any, miss: np.ndarray, *, bound: float = 0.06) -> tuple[float, np.ndarray]:
    """The release-time error that best explains a miss, and what it leaves unexplained.

    The planned motion released sharply ``delta`` late lands ``landing(delta) − landing(0)`` off
    (closed-form ballistics from the planned grasp-frame state); ``delta`` is the one nearest
    the observed ``miss`` (2,) [m], within ``±bound`` [s].

    Returns:
        ``delta`` [s] and the (2,) residual miss it does not explain [m].

    Raises:
        InvalidRequest: ``plan`` is not a plan, ``miss`` not 2 finite numbers, ``bound`` not positive.
    """
    from scipy.optimize import minimize_scalar

    from ..ballistics import descending_crossing

    check_plan(plan, "timing_fit")
    try:
        miss = np.asarray(miss, dtype=float).reshape(2)
    except (TypeError, ValueError) as exc:
        raise InvalidRequest(f"miss must be the (2,) horizontal miss [m], got {miss!r}") from exc
    if not np.all(np.isfinite(miss)):
        raise InvalidRequest(f"miss must be finite, got {miss.tolist()}")
    bound = finite_number(bound, "bound", expected="a number [s]")
    if not 0 < bound <= 1.0:
        raise InvalidRequest(f"bound must lie in (0, 1] s, got {bound:g}")
    trajectory, robot = plan.trajectory, plan.robot
    height, t_release = float(plan.target[2]), float(plan.release.time)

    def landing(delta: float) -> np.ndarray:
        q, dq, _ = trajectory.at(min(max(t_release + delta, 0.0), trajectory.duration))
        position, velocity = robot.object_state(q, dq)
        crossing = descending_crossing(position, velocity, height)
        return np.full(2, np.nan) if crossing is None else np.asarray(crossing.position[:2])

    base = landing(0.0)

    def cost(delta: float) -> float:
        gap = landing(delta) - base - miss
        return float(gap @ gap) if np.all(np.isfinite(gap)) else math.inf

    grid = np.linspace(-bound, bound, 25)
    start = float(grid[int(np.argmin([cost(d) for d in grid]))])
    step = grid[1] - grid[0]
    fit = minimize_scalar(cost, bounds=(max(start - step, -bound), min(start + step, bound)), method="bounded",
                          options={"xatol": 1e-5})
    delta = float(fit.x)
    return delta, np.asarray(miss - (landing(delta) - base))


def correct_once(plan: Any, perturbation: Any = None, *, release: str = "compensated",
                 planner: Any = None, timing: bool = False, engine: str = "mujoco") -> CorrectedThrow:
    """Throw, observe the miss, correct the release timing and the aim, and throw again in the same cell.

    By default the whole miss is aimed off: the second throw is planned for ``target − miss``.
    With ``timing`` (compensated release only; an experiment), the part of the miss a release-time
    error explains (:func:`timing_fit`) is corrected by opening that much earlier, and only the
    rest by aiming off (``target − residual``). It removes a timing miss almost entirely when the
    release is early, but its sharp-release model misreads some late ones (the ball rides the
    opening fingers while the arm brakes) and then does worse than aiming off. Aiming off leaves
    a few per cent of a large timing miss (the shifted plan releases faster and is hurt more by
    the same delay).

    Args:
        plan: a :class:`tossopt.Plan`.
        perturbation: the cell's :class:`~tossopt.sim.Perturbation` (the same on both throws but
            for the sensor noise's stream); ``None`` for none.
        release: the release controller of both throws.
        planner: the :class:`~tossopt.planner.Planner` to re-plan with; default the shared one
            for the plan's robot, limits and stroke.
        engine: the simulator of both throws, ``"mujoco"`` or ``"drake"`` (:func:`tossopt.simulate`).

    Returns:
        The :class:`CorrectedThrow`.

    Raises:
        InvalidRequest: ``plan`` is not a tossopt plan, ``perturbation`` not a Perturbation, or
            ``timing`` with another release than ``"compensated"``.
    """
    from ..planning.planner import get_planner
    from ..sim import Perturbation, simulate

    check_plan(plan, "correct_once")
    if perturbation is not None and not isinstance(perturbation, Perturbation):
        raise InvalidRequest(f"perturbation must be a tossopt.sim.Perturbation or None, got "
                             f"{type(perturbation).__name__}")
    if timing and release != "compensated":
        raise InvalidRequest(f"the timing fit corrects the compensated controller's delay; release={release!r} "
                             f"has none: use timing=False")
    perturbation = perturbation or Perturbation()
    target = np.asarray(plan.target, dtype=float)
    first = simulate(plan, release=release, perturbation=perturbation, engine=engine)
    nan3 = np.full(3, math.nan)
    if not first.landed:
        return CorrectedThrow(target, first, nan3, None)
    miss = first.landing[:2] - target[:2]
    delta, rest = timing_fit(plan, miss) if timing and release == "compensated" else (0.0, miss)
    aim = target.copy()
    aim[:2] -= rest
    planner = planner or get_planner(plan.robot.name, plan.robot.limits.name, getattr(plan, "stroke", "free"))
    try:
        corrected = planner.plan(aim, approach_request(plan), warm_start=plan, diagnose=False,
                                 release_jitter=float(getattr(plan.checks, "release_jitter", 0.0)))
    except TossoptError as exc:
        return CorrectedThrow(target, first, aim, None, refusal=str(exc))
    # The controller's delay measured for the first plan, plus the fitted release-time error.
    belief = float(first.opening_delay) + delta if delta else None
    second = simulate(corrected, release=release, perturbation=perturbation.with_seed(perturbation.seed + 1),
                      opening_delay_s=belief, engine=engine)
    return CorrectedThrow(target, first, aim, second, timing_error=delta)  # delta 0 without the fit
