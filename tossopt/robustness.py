"""Robustness in simulation: perturbed throws, open loop and with a one-shot correction.

Under a :class:`~tossopt.sim.Perturbation` most of the miss is systematic: a gripper slower or
faster than the controller believes, another ball mass, an off-centre grasp and other friction
are the same on every throw of the same cell. :func:`correct_once` closes the loop on that: it
throws once, observes where the ball landed, puts as much of the miss as it can down to a
release-time error (:func:`timing_fit`) and opens that much earlier next time, re-plans for
the target shifted by minus the rest of the miss (warm-started from the first plan) and throws
again in the same cell (the sensor noise, being random, gets a fresh stream). It reports the
second throw's miss of the *original* target.

:func:`evaluate_robustness` runs one target under named scenarios (``none``, ``random`` or one
kind of :data:`~tossopt.sim.PERTURBATION_KINDS` at an end of the studied range) with the default
compensated release, the seed's launch-angle release (``release="seed"``, 20 Hz gripper,
threshold 0°) and, if asked, the corrected compensated throw. ``tossopt eval --perturb`` and
``benchmarks/robustness.py`` are built on it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import InvalidRequest, TossoptError
from .validation import finite_number

SCENARIOS = ("none", "random", "delay -20 ms", "delay +20 ms", "mass x0.5", "mass x2", "offset 1 cm",
             "friction 0.3", "friction 1.0", "sensor noise")
CONTROLLERS = ("compensated", "seed", "closed loop", "closed loop, timing fit")
"""Open loop: tossopt's compensated release, the seed's launch-angle release. Closed loop
(compensated, corrected once, :func:`correct_once`): aim only (the default), or the timing fit
first and the aim for the rest (an experiment: its sharp-release model misreads some late releases)."""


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


def _request(plan: Any) -> float | tuple[float, float]:
    request = getattr(plan, "requested_angle", None)
    if request is None:
        return float(plan.approach_angle)
    return float(request.low) if request.exact else (float(request.low), float(request.high))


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

    from .ballistics import descending_crossing

    _check_plan(plan, "timing_fit")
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


def _check_plan(plan: Any, caller: str) -> None:
    missing = [name for name in ("robot", "target", "trajectory", "release") if not hasattr(plan, name)]
    if missing:
        raise InvalidRequest(f"{caller}() takes a plan from tossopt.plan(...), got {type(plan).__name__} without "
                             f"{', '.join(missing)}")


def correct_once(plan: Any, perturbation: Any = None, *, release: str = "compensated",
                 planner: Any = None, timing: bool = False) -> CorrectedThrow:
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

    Returns:
        The :class:`CorrectedThrow`.

    Raises:
        InvalidRequest: ``plan`` is not a tossopt plan, ``perturbation`` not a Perturbation, or
            ``timing`` with another release than ``"compensated"``.
    """
    from .planning.planner import get_planner
    from .sim import Perturbation, simulate

    _check_plan(plan, "correct_once")
    if perturbation is not None and not isinstance(perturbation, Perturbation):
        raise InvalidRequest(f"perturbation must be a tossopt.sim.Perturbation or None, got "
                             f"{type(perturbation).__name__}")
    if timing and release != "compensated":
        raise InvalidRequest(f"the timing fit corrects the compensated controller's delay; release={release!r} "
                             f"has none: use timing=False")
    perturbation = perturbation or Perturbation()
    target = np.asarray(plan.target, dtype=float)
    first = simulate(plan, release=release, perturbation=perturbation)
    nan3 = np.full(3, math.nan)
    if not first.landed:
        return CorrectedThrow(target, first, nan3, None)
    miss = first.landing[:2] - target[:2]
    delta, rest = timing_fit(plan, miss) if timing and release == "compensated" else (0.0, miss)
    aim = target.copy()
    aim[:2] -= rest
    planner = planner or get_planner(plan.robot.name, plan.robot.limits.name, getattr(plan, "stroke", "free"))
    try:
        corrected = planner.plan(aim, _request(plan), warm_start=plan, diagnose=False)
    except TossoptError as exc:
        return CorrectedThrow(target, first, aim, None, refusal=str(exc))
    # The controller's delay measured for the first plan, plus the fitted release-time error.
    belief = float(first.opening_delay) + delta if delta else None
    second = simulate(corrected, release=release, perturbation=perturbation.with_seed(perturbation.seed + 1),
                      opening_delay_s=belief)
    return CorrectedThrow(target, first, aim, second, timing_error=delta)  # delta 0 without the fit


def scenario_perturbation(scenario: str, rng: np.random.Generator) -> Any:
    """The perturbation of a named scenario (:data:`SCENARIOS`), its random parts drawn from ``rng``.

    Raises:
        InvalidRequest: an unknown scenario.
    """
    from .sim.perturb import Perturbation, extreme

    if not isinstance(rng, np.random.Generator):
        raise InvalidRequest(f"rng must be a numpy Generator (np.random.default_rng(seed)), got {type(rng).__name__}")

    if scenario == "none":
        return Perturbation()
    if scenario == "random":
        return Perturbation.random(rng)
    if scenario not in SCENARIOS:
        raise InvalidRequest(f"perturbation scenario must be one of {_names(SCENARIOS)}, got {scenario!r}")
    return extreme(scenario, rng)


def _names(values: tuple[str, ...]) -> str:
    return ", ".join(repr(v) for v in values)


@dataclass
class RobustRecord:
    """One throw of one target under one scenario with one controller (SI units).

    ``controller``: one of :data:`CONTROLLERS`. ``xy_error`` is to the original target;
    ``first_xy_error`` for the closed loop is its first throw's. ``refusal``: the planner's
    message; ``error``: an unexpected exception's text; ``timing_error``: the fitted release-time
    error of the closed loop [s].
    """

    index: int
    target: list[float]
    distance: float
    scenario: str
    perturbation: str
    controller: str
    planned: bool
    landed: bool = False
    xy_error: float = math.nan
    range_error: float = math.nan
    release_time_error: float = math.nan
    first_xy_error: float = math.nan
    refusal: str | None = None
    error: str | None = None
    wall_time: float = math.nan
    aim: list[float] = field(default_factory=list)
    timing_error: float = math.nan

    def __repr__(self) -> str:
        return f"RobustRecord(#{self.index} {_target(self.target)} m, {self.scenario}, {self.controller}: " \
               f"{self.summary()})"

    def summary(self) -> str:
        """The outcome in a few words: the XY error in cm, or why there is none."""
        if self.error is not None:
            return f"error: {self.error}"
        if self.refusal is not None:
            return f"refused: {self.refusal.split('. ')[0]}"
        if not self.landed:
            return "no landing"
        first = f" (first throw {100 * self.first_xy_error:.2f} cm)" if math.isfinite(self.first_xy_error) else ""
        return f"xy {100 * self.xy_error:.2f} cm{first}"


def _target(values: list[float]) -> str:
    return "(" + ", ".join(f"{round(v, 2) + 0.0:.2f}" for v in values) + ")"


def evaluate_robustness(job: tuple[int, tuple[float, ...], Any, str, str, tuple[str, ...], tuple[str, ...], int]
                        ) -> list[RobustRecord]:
    """Plan one target and throw it under each scenario with each controller.

    Args:
        job: ``(index, target, approach, robot, limits, scenarios, controllers, seed)`` (controllers
            from :data:`CONTROLLERS`); the
            scenarios' random parts come from ``default_rng([seed, index, k])`` for the k-th
            scenario of :data:`SCENARIOS`, so a target's perturbations do not depend on which
            others run or in which order.

    Returns:
        One record per scenario and controller (one per scenario if the target is refused).
    """
    from .planning.planner import get_planner
    from .sim import simulate

    index, target_t, approach, robot, limits, scenarios, controllers, seed = job
    target = np.asarray(target_t, dtype=float)
    distance = math.hypot(target[0], target[1])
    planner = get_planner(robot, limits)
    try:
        # The grid's own plan offline, as in tossopt.evaluate (no iteration budget); the
        # correction's re-plan keeps the interactive budget.
        plan: Any = planner.plan(target, approach, diagnose=False, budget=None)
    except TossoptError as exc:
        return [RobustRecord(index, target.tolist(), distance, s, "", c, False, refusal=str(exc))
                for s in scenarios for c in controllers]
    records = []
    for scenario in scenarios:
        perturbation = scenario_perturbation(scenario, np.random.default_rng([seed, index, SCENARIOS.index(scenario)]))
        label = perturbation.describe()
        for controller in controllers:
            record = RobustRecord(index, target.tolist(), distance, scenario, label, controller, True)
            started = time.perf_counter()
            try:
                if controller.startswith("closed loop"):
                    corrected = correct_once(plan, perturbation, planner=planner,
                                             timing=controller.endswith("timing fit"))
                    record.first_xy_error = float(corrected.first.xy_error)
                    record.aim = corrected.aim.tolist()
                    record.timing_error = corrected.timing_error
                    record.refusal = corrected.refusal
                    record.landed = corrected.second is not None and bool(corrected.second.landed)
                    record.xy_error = corrected.xy_error
                    if corrected.second is not None:
                        record.release_time_error = float(corrected.second.release_time_error)
                else:
                    result = simulate(plan, release=controller, perturbation=perturbation)
                    record.landed, record.xy_error = bool(result.landed), float(result.xy_error)
                    record.range_error = float(result.range_error)
                    record.release_time_error = float(result.release_time_error)
            except Exception as exc:  # noqa: BLE001 - one broken throw must not lose the grid; it is counted
                record.error = f"{type(exc).__name__}: {exc}"
            record.wall_time = time.perf_counter() - started
            records.append(record)
    return records


@dataclass(frozen=True)
class RobustRow:
    """RMS, median and worst XY error [cm] of one scenario and controller over the planned targets."""

    scenario: str
    controller: str
    planned: int
    landed: int
    rms_xy_cm: float
    median_xy_cm: float
    worst_xy_cm: float
    refused: int
    errors: int

    def __repr__(self) -> str:
        refused = f", {self.refused} refused" if self.refused else ""
        errors = f", {self.errors} errors" if self.errors else ""
        return (f"RobustRow({self.scenario}, {self.controller}: {self.landed}/{self.planned} landed, RMS XY "
                f"{_f(self.rms_xy_cm, 2)} cm, median {_f(self.median_xy_cm, 2)} cm, worst {_f(self.worst_xy_cm, 1)} "
                f"cm{refused}{errors})")


def summarize_robustness(records: list[RobustRecord]) -> list[RobustRow]:
    """One row per scenario and controller, in the order they first appear."""
    rows = []
    for scenario, controller in dict.fromkeys((r.scenario, r.controller) for r in records):
        mine = [r for r in records if r.scenario == scenario and r.controller == controller and r.planned]
        xy = [r.xy_error for r in mine if r.landed and math.isfinite(r.xy_error)]
        rows.append(RobustRow(
            scenario, controller, len(mine), len(xy),
            100 * float(np.sqrt(np.mean(np.square(xy)))) if xy else math.nan,
            100 * float(np.median(xy)) if xy else math.nan,
            100 * max(xy, default=math.nan),
            sum(r.refusal is not None for r in mine), sum(r.error is not None for r in mine)))
    return rows


def robustness_table(rows: list[RobustRow]) -> str:
    """The rows as a Markdown table: one line per scenario, RMS XY [cm] per controller side by side."""
    controllers = list(dict.fromkeys(r.controller for r in rows))
    by = {(r.scenario, r.controller): r for r in rows}
    head = "| perturbation | planned | " + " | ".join(f"{c}: RMS XY [cm] | median | worst | landed"
                                                   for c in controllers)
    lines = [head + " |", "|" + "---|" * (2 + 4 * len(controllers))]
    for scenario in dict.fromkeys(r.scenario for r in rows):
        cells = [scenario, str(by[(scenario, controllers[0])].planned)]
        for c in controllers:
            r = by.get((scenario, c))
            if r is None:
                cells += ["—"] * 4
                continue
            cells += [_f(r.rms_xy_cm, 2), _f(r.median_xy_cm, 2), _f(r.worst_xy_cm, 1),
                      f"{r.landed}{f' ({r.refused} refused)' if r.refused else ''}"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def run_robustness(targets: np.ndarray, approach: float | tuple[float, float], scenarios: tuple[str, ...], *,
                   robot: str = "iiwa7", limits: str = "datasheet", closed_loop: bool = True, seed: int = 0,
                   workers: int = 2, progress: bool = True) -> list[RobustRecord]:
    """:func:`evaluate_robustness` over every target, in a pool of ``workers`` processes.

    Raises:
        InvalidRequest: an unknown scenario, targets that are not (N, 3), a negative or fractional
            seed, or fewer than one worker.
    """
    from .evaluate import check_targets, check_workers, run_pool

    if isinstance(scenarios, str):
        raise InvalidRequest(f"scenarios must be a tuple of names, e.g. ({scenarios!r},), got the string "
                             f"{scenarios!r}")
    for scenario in scenarios:
        if scenario not in SCENARIOS:
            raise InvalidRequest(f"perturbation scenario must be one of {_names(SCENARIOS)}, got {scenario!r}")
    targets = check_targets(targets)
    workers = check_workers(workers)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InvalidRequest(f"seed must be a whole number >= 0, got {seed!r}")
    controllers = CONTROLLERS[:3] if closed_loop else CONTROLLERS[:2]
    jobs = [(i, tuple(map(float, t)), approach, robot, limits, tuple(scenarios), controllers, seed)
            for i, t in enumerate(targets)]
    return run_pool(evaluate_robustness, jobs, workers=workers, label="robustness", progress=progress)


def _f(value: float, digits: int) -> str:
    return "—" if not math.isfinite(value) else f"{value:.{digits}f}"
