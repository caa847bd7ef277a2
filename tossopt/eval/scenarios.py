"""The seed paper's scenarios: bins, a high goal, a low goal and a three-pointer.

The seed threw at bins 1.41, 4.24 and 7.07 m away at floor height, a high goal (−1, 1, 4) m,
a low goal (−3, −3, −4) m and a basketball three-pointer 7.25 m out and 3 m up, with its joint
limits switched off. :func:`run_scenario` plans each request with tossopt under a limits
profile and, when the planner finds a throw, simulates it; when it does not, the outcome keeps
the planner's :class:`~tossopt.errors.InfeasibleThrow`, whose message says why (how far the arm
can throw at that heading and height, which limits bind). Optionally the seed's own method
(its planner, velocity-step stroke and launch-angle release at 0°) is simulated alongside.

The bins lie along the seed grid's heading of 135° (``(−1, 1, 0)``, ``(−3, 3, 0)``,
``(−5, 5, 0)``), as does the three-pointer. Every request asks for the seed's approach bound,
an angle of at most −45° at the target.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InfeasibleThrow, InvalidRequest, UnknownScenario
from ..robot import LIMIT_PROFILES
from .grids import SEED_APPROACH

_DIAGONAL = math.sqrt(0.5)


@dataclass(frozen=True)
class Scenario:
    """One of the paper's throws.

    Attributes:
        name: short label. target: (x, y, z) [m] in the base frame.
        approach: the approach-angle request [rad] (see :func:`tossopt.plan`).
        seed_pre, seed_post: the stroke ends [rad] the seed's own method used (its A1 is
            replaced by the heading); the three-pointer had its own.
    """

    name: str
    target: tuple[float, float, float]
    approach: float | tuple[float, float] | None = SEED_APPROACH
    seed_pre: tuple[float, ...] = (0.0, 0.0, 0.0, 1.9, 0.0, -1.9, 0.0)
    seed_post: tuple[float, ...] = (0.0, 0.0, 0.0, 0.4, 0.0, -0.4, 0.0)

    @property
    def distance(self) -> float:
        """Horizontal distance of the target from the base [m]."""
        return math.hypot(self.target[0], self.target[1])

    def __repr__(self) -> str:
        return f"Scenario({self.name!r}, target {_point(self.target)} m, {_approach(self.approach)})"


def _point(values: tuple[float, ...]) -> str:
    return "(" + ", ".join(f"{round(v, 2) + 0.0:.2f}" for v in values) + ")"


def _approach(request: float | tuple[float, float] | None) -> str:
    if request is None:
        return "any descending approach"
    if isinstance(request, tuple):
        return f"approach {math.degrees(request[0]):.1f}° to {math.degrees(request[1]):.1f}°"
    return f"approach {math.degrees(request):.1f}°"


SCENARIOS: tuple[Scenario, ...] = (
    Scenario("bin at 1.41 m", (-1.0, 1.0, 0.0)),
    Scenario("bin at 4.24 m", (-3.0, 3.0, 0.0)),
    Scenario("bin at 7.07 m", (-5.0, 5.0, 0.0)),
    Scenario("high goal", (-1.0, 1.0, 4.0)),
    Scenario("low goal", (-3.0, -3.0, -4.0)),
    Scenario("three-pointer", (-7.25 * _DIAGONAL, 7.25 * _DIAGONAL, 3.0),
             seed_pre=(0.0, 0.0, 0.0, 2.1, 0.0, -1.95, 0.0), seed_post=(0.0, 0.0, 0.0, 0.6, 0.0, -0.3, 0.0)),
)
"""The paper's six scenarios, in its order."""


def scenario(name: str) -> Scenario:
    """The scenario called ``name`` (see :data:`SCENARIOS`).

    Raises:
        UnknownScenario: (an ``InvalidRequest`` and a ``KeyError``) no scenario of that name.
    """
    for s in SCENARIOS:
        if s.name == name:
            return s
    raise UnknownScenario(f"no scenario {name!r}; the scenarios are {', '.join(repr(s.name) for s in SCENARIOS)}")


@dataclass(frozen=True, eq=False)
class ScenarioOutcome:
    """What tossopt (and optionally the seed's method) did with one scenario under one limits profile.

    Attributes:
        scenario: the request. limits: ``"seed"`` or ``"datasheet"``.
        plan: tossopt's plan, or None if it refused. refusal: the planner's InfeasibleThrow, or None.
        result: the simulated plan (a SimResult), or None.
        seed_result: the seed method's simulated throw (launch-angle release at 0°), if asked for.
        plan_time: planning wall time [s], including the diagnosis of a refusal.
    """

    scenario: Scenario
    limits: str
    plan: Any
    refusal: InfeasibleThrow | None
    result: Any
    seed_result: Any
    plan_time: float

    def __repr__(self) -> str:
        return f"ScenarioOutcome({self.scenario.name!r}, {self.limits} limits: {self.summary()})"

    def summary(self) -> str:
        """:meth:`describe`, the refusal cut to its first sentence."""
        if self.refusal is not None:
            return f"refused: {self.refusal.reason or str(self.refusal).split('. ')[0]}"
        return self.describe()

    @property
    def feasible(self) -> bool:
        """Whether tossopt planned the throw."""
        return self.plan is not None

    def describe(self) -> str:
        """One line: the plan's simulated errors, or the planner's reason for refusing."""
        if self.refusal is not None:
            return f"refused: {self.refusal}"
        if self.result is None:
            return f"planned: release {self.plan.release.speed:.2f} m/s, approach " \
                   f"{math.degrees(self.plan.approach_angle):.1f}°"
        return f"planned, release {self.plan.release.speed:.2f} m/s; simulated {self.result.summary()}"


def run_scenario(item: Scenario, limits: str = "seed", *, robot: str = "iiwa7", simulate: bool = True,
                 seed_baseline: bool = False) -> ScenarioOutcome:
    """Plan a scenario with tossopt under ``limits`` and simulate what it planned.

    Args:
        item: the scenario. limits: ``"seed"`` (the seed's relaxed limits) or ``"datasheet"``.
        robot: the arm's name.
        simulate: simulate a planned throw (compensated release).
        seed_baseline: also plan and simulate the seed's own method under the same limits.

    Returns:
        The :class:`ScenarioOutcome`; a refusal is kept in it, never raised.

    Raises:
        InvalidRequest: ``item`` is not a :class:`Scenario`, or an unknown limits profile.
    """
    if not isinstance(item, Scenario):
        raise InvalidRequest(f"run_scenario() takes a Scenario (scenario(name) or one of SCENARIOS), got "
                             f"{type(item).__name__}")
    if limits not in LIMIT_PROFILES:
        raise InvalidRequest(f"limits must be one of {', '.join(repr(n) for n in LIMIT_PROFILES)}, got {limits!r}")
    from ..planning.planner import get_planner

    started = time.perf_counter()
    plan: Any = None
    refusal: InfeasibleThrow | None = None
    try:
        # Offline, like an evaluation: no iteration budget (see tossopt.eval.make_throw).
        plan = get_planner(robot, limits).plan(item.target, item.approach, budget=None)
    except InfeasibleThrow as exc:
        refusal = exc
    plan_time = time.perf_counter() - started
    result = seed_result = None
    if simulate or seed_baseline:
        from ..sim import simulate as run

        if simulate and plan is not None:
            result = run(plan)
        if seed_baseline:
            from ..baselines.seed import seed_plan
            from ..baselines.seed_sim import SeedThrow
            from ..robot import load_robot

            arm = load_robot(robot, limits)
            throw = SeedThrow.from_seed_plan(
                seed_plan(np.array(item.target), arm, pre=item.seed_pre, post=item.seed_post), arm)
            seed_result = run(throw, release="seed", threshold_deg=0.0)  # type: ignore[arg-type]
    return ScenarioOutcome(item, limits, plan, refusal, result, seed_result, plan_time)


def run_scenarios(limits: str = "seed", **options: Any) -> list[ScenarioOutcome]:
    """:func:`run_scenario` for every one of :data:`SCENARIOS`; ``options`` are passed on."""
    return [run_scenario(s, limits, **options) for s in SCENARIOS]


def _errors(result: Any) -> str:
    if result is None:
        return "— | —"
    if not result.landed:
        return "no landing | —"
    return f"{100 * result.xy_error:.1f} | {math.degrees(result.angle_error):+.1f}"


def outcome_table(outcomes: list[ScenarioOutcome]) -> str:
    """A Markdown table of outcomes: planned or why not, release speed, simulated errors.

    XY error in cm, angle error (simulated minus planned approach angle) in degrees; the seed
    columns hold its own method simulated with its 0° launch-angle release, when run.
    """
    lines = [
        "| scenario | target [m] | limits | tossopt | release [m/s] | approach [°] | sim XY [cm] "
        "| sim angle [°] | seed method XY [cm] | seed angle [°] |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for o in outcomes:
        target = "(" + ", ".join(f"{x:.2f}" for x in o.scenario.target) + ")"
        if o.plan is None:
            verdict = f"refused: {o.refusal.reason if o.refusal is not None else 'not planned'}"
            speed = approach = "—"
        else:
            verdict = "planned"
            speed = f"{o.plan.release.speed:.2f}"
            approach = f"{math.degrees(o.plan.approach_angle):.1f}"
        lines.append(f"| {o.scenario.name} | {target} | {o.limits} | {verdict} | {speed} | {approach} "
                     f"| {_errors(o.result)} | {_errors(o.seed_result)} |")
    return "\n".join(lines)
