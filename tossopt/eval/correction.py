"""Closing the loop once: throw, observe the miss, correct the release timing and the aim, throw again.

Under a :class:`~tossopt.sim.Perturbation` most of the miss is systematic: a gripper slower or
faster than the controller believes, another ball mass, an off-centre grasp and other friction
are the same on every throw of the same cell. :func:`correct_once` closes the loop on that: it
throws once, observes where the ball landed, puts as much of the miss as it can down to a
release-time error (:func:`timing_fit`) and opens that much earlier next time, re-plans for
the target shifted by minus the rest of the miss and throws again in the same cell (the sensor
noise, being random, gets a fresh stream). It reports the second throw's miss of the *original*
target.

The miss is a property of the first throw's arm motion: another motion meets the same cell
with another miss (on the reach grid, re-plans that moved a joint's release position by 1.4 to
3.5 rad landed up to 2.7 times as far off as the first throw). So the corrected throw must be the
first one's motion (:func:`motion_change` within :data:`SAME_MOTION`). The re-plan is
warm-started from the first plan, and planned afresh if that left the motion (a plan the planner
took as it stood, not polished by IPOPT, is polished away from its motion by a warm start). If
the motion does not reach the whole correction (the arm's reach, a joint at its limit), the
second throw corrects the largest share of the miss's radial and lateral parts it reaches
(:data:`SHARES`); if none, it is the first plan again.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InvalidRequest, TossoptError
from ..validation import finite_number

SAME_MOTION = 0.5
"""Largest change of any joint's release position [rad] and release velocity [share of its limit]
for which a re-planned throw is still the first throw's motion (:func:`motion_change`). In the
re-plans measured on the reach grid, those of the same motion changed them by 0.2 at most, those
that took another by 1.4 at least."""
SHARES = (1.0, 0.5, 0.0)
"""The shares of the miss's radial and lateral parts a correction tries, the pairs nearest the
whole miss first (:func:`correction_aims`)."""


@dataclass(frozen=True, eq=False)
class CorrectedThrow:
    """A throw, its observed miss, and the throw re-planned to cancel it.

    Attributes:
        target: (3,) the original target [m].
        first: the first (open-loop) :class:`~tossopt.sim.SimResult`.
        aim: (3,) the target the second throw was planned for [m]: ``target − miss`` (less of
            it: ``shares``), or NaN if the first throw did not land.
        second: the second throw's result, or ``None`` if there was none (the first throw did
            not land).
        refusal: the planner's message if it refused the whole correction's aim (the second
            throw then corrects less: ``shares``).
        timing_error: the release-time error the first miss was put down to [s] (0 without
            the timing correction): the second throw's controller opens that much earlier.
        shares: (2,) the shares of the miss's radial and lateral parts (from the base, at the
            target) the second throw was aimed off by: ``(1, 1)`` the whole miss, ``(0, 0)``
            none (no share of it is on the first throw's motion: the first plan thrown again).
        second_plan: the plan of the second throw (``None`` without one).
    """

    target: np.ndarray
    first: Any
    aim: np.ndarray
    second: Any | None
    refusal: str | None = None
    timing_error: float = 0.0
    shares: tuple[float, float] = (1.0, 1.0)
    second_plan: Any | None = None

    def __repr__(self) -> str:
        first = f"first throw {100 * float(self.first.xy_error):.2f} cm off" if self.first.landed else \
            "first throw did not land"
        second = "no second throw" if self.second is None else f"second throw {100 * self.xy_error:.2f} cm off"
        timing = f", timing {1e3 * self.timing_error:+.1f} ms" if self.timing_error else ""
        part = "" if self.second is None or self.shares == (1.0, 1.0) else \
            f", aimed off {self.shares[0]:g} of the miss radially, {self.shares[1]:g} laterally"
        return f"CorrectedThrow({first}, {second}{timing}{part})"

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


def motion_change(plan: Any, other: Any) -> float:
    """How far ``other`` is from ``plan``'s arm motion: the largest change of a joint's release
    position [rad] (the base joint's less the turn between their targets' headings) or release
    velocity [share of the joint's velocity limit]."""
    turn = math.remainder(math.atan2(other.target[1], other.target[0]) - math.atan2(plan.target[1], plan.target[0]),
                          2 * math.pi)
    q = np.array(other.release.q, dtype=float) - plan.release.q
    q[0] = math.remainder(q[0] - turn, 2 * math.pi)
    dq = (np.asarray(other.release.dq, dtype=float) - plan.release.dq) / plan.robot.limits.velocity
    return float(max(np.max(np.abs(q)), np.max(np.abs(dq))))


def correction_aims(target: np.ndarray, miss: np.ndarray) -> list[tuple[tuple[float, float], np.ndarray]]:
    """The aims a correction of ``miss`` (2,) [m] tries, as ``((radial share, lateral share), aim)``.

    The miss is split into its radial part (along the base's horizontal direction to ``target``,
    a longer or shorter throw) and its lateral part (a turn about the base); each pair of
    :data:`SHARES` but none at all aims off that much of each, the pairs whose aim leaves least of
    the miss first (the whole miss is first), an aim met before or at the target itself left out.
    """
    target = np.asarray(target, dtype=float)
    miss = np.asarray(miss, dtype=float)
    distance = math.hypot(target[0], target[1])
    radial = target[:2] / distance if distance > 1e-9 else np.array([1.0, 0.0])
    lateral = np.array([-radial[1], radial[0]])
    parts = (float(miss @ radial), float(miss @ lateral))
    pairs = sorted(((a, b) for a in SHARES for b in SHARES if (a, b) != (0.0, 0.0)),
                   key=lambda k: math.hypot((1 - k[0]) * parts[0], (1 - k[1]) * parts[1]))
    aims: list[tuple[tuple[float, float], np.ndarray]] = []
    for a, b in pairs:
        aim = target.copy()
        aim[:2] -= a * parts[0] * radial + b * parts[1] * lateral
        if all(np.linalg.norm(aim - seen) > 1e-9 for seen in (target, *(seen for _, seen in aims))):
            aims.append(((a, b), aim))
    return aims


def replan_on_motion(plan: Any, miss: np.ndarray, planner: Any) -> tuple[Any, tuple[float, float], np.ndarray,
                                                                          str | None]:
    """The throw that aims off as much of ``miss`` (2,) [m] as ``plan``'s arm motion reaches.

    Each aim of :func:`correction_aims` in turn is planned warm-started from ``plan`` and, if
    the warm start's own solution left the motion, afresh; the first plan within
    :data:`SAME_MOTION` of ``plan`` (:func:`motion_change`) is the throw. With none, ``plan``
    itself (shares ``(0, 0)``, aimed at its own target).

    Returns:
        ``(throw, (radial share, lateral share), aim, refusal)``: ``refusal`` is the planner's
        message if it refused the whole miss's aim, else None.
    """
    jitter = float(getattr(plan.checks, "release_jitter", 0.0))
    request = approach_request(plan)
    refusal = None
    for shares, aim in correction_aims(plan.target, miss):
        for warm_start in (plan, None):
            try:
                found = planner.plan(aim, request, warm_start=warm_start, diagnose=False, release_jitter=jitter)
            except TossoptError as exc:  # the same search without the warm start would refuse too
                if shares == (1.0, 1.0):
                    refusal = str(exc)
                break
            if motion_change(plan, found) <= SAME_MOTION:
                return found, shares, aim, refusal
            if warm_start is None or not found.solver.warm_started:
                break  # planned afresh, or the warm start failed: the fresh plan is this one again
    return plan, (0.0, 0.0), np.asarray(plan.target, dtype=float).copy(), refusal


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

    By default the whole miss is aimed off: the second throw is planned for ``target − miss``,
    on the first throw's arm motion (:func:`replan_on_motion`: if that motion does not reach the
    whole correction, the largest share of it that it reaches; the first plan again if none).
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
    planner = planner or get_planner(plan.robot.name, plan.robot.limits.name, getattr(plan, "stroke", "free"))
    corrected, shares, aim, refusal = replan_on_motion(plan, rest, planner)
    # The controller's delay measured for the first plan, plus the fitted release-time error.
    belief = float(first.opening_delay) + delta if delta else None
    second = simulate(corrected, release=release, perturbation=perturbation.with_seed(perturbation.seed + 1),
                      opening_delay_s=belief, engine=engine)
    return CorrectedThrow(target, first, aim, second, refusal=refusal, timing_error=delta,  # delta 0 without the fit
                          shares=shares, second_plan=corrected)
