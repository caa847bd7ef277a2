"""Robustness in simulation: each target thrown under named perturbations, open loop and corrected once.

:func:`evaluate_robustness` plans one target (plainly and, if asked, robust to a release jitter)
and throws each plan under named scenarios (``none``, ``random``, one kind of
:data:`~tossopt.sim.PERTURBATION_KINDS` at an end of the studied range, or the gripper 10 ms off)
with the default compensated release, the seed's launch-angle release (``release="seed"``, 20 Hz
gripper, threshold 0°) and, if asked, the corrected compensated throw
(:func:`~tossopt.eval.correct_once`), in MuJoCo and, if asked, in Drake (the scenarios of
:data:`DRAKE_SCENARIOS`). ``tossopt eval --perturb``, ``benchmarks/robustness.py`` and
``benchmarks/robust_plans.py`` are built on it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import InvalidRequest, TossoptError
from .correction import correct_once
from .executors import check_executor, check_workers, run_pool
from .grids import check_targets
from .metrics import number_text, point_text
from .run import ENGINES, check_engine

SCENARIOS = ("none", "random", "delay -20 ms", "delay +20 ms", "mass x0.5", "mass x2", "offset 1 cm",
             "friction 0.3", "friction 1.0", "sensor noise", "delay -10 ms", "delay +10 ms")
"""The named perturbations; a scenario's random parts are drawn from its place in this tuple, so new
ones go at its end."""
HALF_DELAYS = {"delay -10 ms": -0.01, "delay +10 ms": 0.01}
"""Extra gripper opening delays [s] within the studied range, the scenarios a robust plan is asked to bear."""
DRAKE_SCENARIOS = ("none", "delay -20 ms", "delay +20 ms", "sensor noise", "delay -10 ms", "delay +10 ms")
"""The scenarios the Drake cell models (a gripper delay, noisy joint sensors): it has no other ball
mass, off-centre grasp or friction (:func:`tossopt.drake.engine.check_options`)."""
ENGINE_NAMES = {"mujoco": "MuJoCo", "drake": "Drake"}
"""How tables name the engines of :data:`~tossopt.eval.run.ENGINES`."""
CONTROLLERS = ("compensated", "seed", "closed loop", "closed loop, timing fit")
"""Open loop: tossopt's compensated release, the seed's launch-angle release. Closed loop
(compensated, corrected once, :func:`correct_once`): aim only (the default), or the timing fit
first and the aim for the rest (an experiment: its sharp-release model misreads some late releases)."""


def scenario_perturbation(scenario: str, rng: np.random.Generator) -> Any:
    """The perturbation of a named scenario (:data:`SCENARIOS`), its random parts drawn from ``rng``.

    Raises:
        InvalidRequest: an unknown scenario.
    """
    from ..sim.perturb import Perturbation, extreme

    if not isinstance(rng, np.random.Generator):
        raise InvalidRequest(f"rng must be a numpy Generator (np.random.default_rng(seed)), got {type(rng).__name__}")

    if scenario == "none":
        return Perturbation()
    if scenario == "random":
        return Perturbation.random(rng)
    if scenario in HALF_DELAYS:
        return Perturbation(opening_delay=HALF_DELAYS[scenario])
    if scenario not in SCENARIOS:
        raise InvalidRequest(f"perturbation scenario must be one of {_names(SCENARIOS)}, got {scenario!r}")
    return extreme(scenario, rng)


def _names(values: tuple[str, ...]) -> str:
    return ", ".join(repr(v) for v in values)


def engine_scenarios(engine: str, scenarios: tuple[str, ...]) -> tuple[str, ...]:
    """Those of ``scenarios`` that ``engine`` models: all in MuJoCo, :data:`DRAKE_SCENARIOS` in Drake."""
    return scenarios if engine == "mujoco" else tuple(s for s in scenarios if s in DRAKE_SCENARIOS)


def plans_label(release_jitter: float) -> str:
    """How a table names plans made to bear ``release_jitter`` [s]: ``plain`` or ``robust ±20 ms``."""
    return "plain" if release_jitter == 0 else f"robust ±{release_jitter * 1e3:g} ms"


@dataclass
class RobustRecord:
    """One throw of one target under one scenario with one controller (SI units).

    ``controller``: one of :data:`CONTROLLERS`. ``xy_error`` is to the original target;
    ``first_xy_error`` for the closed loop is its first throw's; ``aim`` the target its second
    throw was planned for, ``correction_shares`` the shares of the first miss's radial and lateral
    parts it was aimed off by (``[1, 1]``: all of it; less where the first throw's arm motion does
    not reach that aim, :func:`~tossopt.eval.correction.replan_on_motion`). ``refusal``: the
    planner's message (a plan it refused); ``error``: an unexpected exception's text;
    ``timing_error``: the fitted release-time error of the closed loop [s]. ``engine``: the
    simulator, one of :data:`~tossopt.eval.run.ENGINES`; ``release_jitter``: the release error the
    plan was made to bear [s] (0: a plain plan); ``plan_time``: the plan's wall time [s];
    ``release_sensitivity``: its landing's shift per second of release error [m/s].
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
    engine: str = "mujoco"
    release_jitter: float = 0.0
    plan_time: float = math.nan
    release_sensitivity: float = math.nan
    correction_shares: list[float] = field(default_factory=list)

    def __repr__(self) -> str:
        where = "" if self.engine == "mujoco" and self.release_jitter == 0 else \
            f"{plans_label(self.release_jitter)} in {self.engine}, "
        return f"RobustRecord(#{self.index} {point_text(self.target)} m, {where}{self.scenario}, " \
               f"{self.controller}: {self.summary()})"

    def summary(self) -> str:
        """The outcome in a few words: the XY error in cm, or why there is none."""
        if self.error is not None:
            return f"error: {self.error}"
        if self.refusal is not None:
            return f"refused: {self.refusal.split('. ')[0]}"
        if not self.landed:
            return "no landing"
        first = f" (first throw {100 * self.first_xy_error:.2f} cm)" if math.isfinite(self.first_xy_error) else ""
        part = "" if self.correction_shares in ([], [1.0, 1.0]) else \
            f", aimed off {self.correction_shares[0]:g} of the miss radially, {self.correction_shares[1]:g} laterally"
        return f"xy {100 * self.xy_error:.2f} cm{first}{part}"


def evaluate_robustness(job: tuple[Any, ...]) -> list[RobustRecord]:
    """Plan one target and throw it under each scenario with each controller, in each engine.

    Args:
        job: ``(index, target, approach, robot, limits, scenarios, controllers, seed[, release_jitters[,
            engines]])``: controllers from :data:`CONTROLLERS`; ``release_jitters`` [s] (default
            ``(0.0,)``): the target is planned once for each, plainly for 0 and robust to the others,
            one after the other in this process; ``engines`` (default ``("mujoco",)``): each plan is
            thrown in each, under the scenarios it models (:func:`engine_scenarios`). The scenarios'
            random parts come from ``default_rng([seed, index, k])`` for the k-th scenario of
            :data:`SCENARIOS`, so a target's perturbations do not depend on which others run or in
            which order, and are the same for every plan and engine.

    Returns:
        One record per plan, scenario, engine and controller; a refused plan's one record (its first
        scenario, engine and controller) is unplanned and carries the refusal.
    """
    from ..planning.planner import get_planner

    index, target_t, approach, robot, limits, scenarios, controllers, seed = job[:8]
    jitters = tuple(job[8]) if len(job) > 8 else (0.0,)
    engines = tuple(job[9]) if len(job) > 9 else ("mujoco",)
    target = np.asarray(target_t, dtype=float)
    perturbations = {s: scenario_perturbation(s, np.random.default_rng([seed, index, SCENARIOS.index(s)]))
                     for s in scenarios}
    records = []
    for jitter in map(float, jitters):
        planner = get_planner(robot, limits, robust=jitter > 0)
        refusal: str | None = None
        started = time.perf_counter()
        try:
            # The grid's own plan offline, as in tossopt.eval.run (no iteration budget); the
            # correction's re-plan keeps the interactive budget.
            plan: Any = planner.plan(target, approach, diagnose=False, budget=None, release_jitter=jitter)
        except TossoptError as exc:
            plan, refusal = None, str(exc)
        plan_time = time.perf_counter() - started
        if plan is None:
            records.append(RobustRecord(index, target.tolist(), math.hypot(target[0], target[1]), scenarios[0], "",
                                        controllers[0], False, refusal=refusal, engine=engines[0],
                                        release_jitter=jitter, plan_time=plan_time))
            continue
        for scenario in scenarios:
            for engine in engines:
                if scenario not in engine_scenarios(engine, scenarios):
                    continue
                for controller in controllers:
                    record = RobustRecord(index, target.tolist(), math.hypot(target[0], target[1]), scenario,
                                          perturbations[scenario].describe(), controller, True, engine=engine,
                                          release_jitter=jitter, plan_time=plan_time,
                                          release_sensitivity=float(plan.checks.release_sensitivity))
                    _throw(record, plan, perturbations[scenario], planner)
                    records.append(record)
    return records


def _throw(record: RobustRecord, plan: Any, perturbation: Any, planner: Any) -> None:
    """Throw ``plan`` with ``record``'s controller in its engine and fill in what it measures."""
    from ..sim import simulate

    started = time.perf_counter()
    try:
        if record.controller.startswith("closed loop"):
            corrected = correct_once(plan, perturbation, planner=planner, engine=record.engine,
                                     timing=record.controller.endswith("timing fit"))
            record.first_xy_error = float(corrected.first.xy_error)
            record.aim = corrected.aim.tolist()
            record.timing_error = corrected.timing_error
            record.correction_shares = list(corrected.shares)
            record.landed = corrected.second is not None and bool(corrected.second.landed)
            record.xy_error = corrected.xy_error
            if corrected.second is not None:
                record.release_time_error = float(corrected.second.release_time_error)
        else:
            result = simulate(plan, release=record.controller, perturbation=perturbation, engine=record.engine)
            record.landed, record.xy_error = bool(result.landed), float(result.xy_error)
            record.range_error = float(result.range_error)
            record.release_time_error = float(result.release_time_error)
    except Exception as exc:  # noqa: BLE001 - one broken throw must not lose the grid; it is counted
        record.error = f"{type(exc).__name__}: {exc}"
    record.wall_time = time.perf_counter() - started


@dataclass(frozen=True)
class RobustRow:
    """RMS, median and worst XY error [cm] of one scenario and controller over the planned targets.

    ``engine``: the simulator; ``release_jitter``: the release error the plans were made to bear [s]
    (0: plain plans).
    """

    scenario: str
    controller: str
    planned: int
    landed: int
    rms_xy_cm: float
    median_xy_cm: float
    worst_xy_cm: float
    refused: int
    errors: int
    engine: str = "mujoco"
    release_jitter: float = 0.0

    def __repr__(self) -> str:
        num = number_text
        where = "" if self.engine == "mujoco" and self.release_jitter == 0 else \
            f"{plans_label(self.release_jitter)} in {self.engine}, "
        refused = f", {self.refused} refused" if self.refused else ""
        errors = f", {self.errors} errors" if self.errors else ""
        return (f"RobustRow({where}{self.scenario}, {self.controller}: {self.landed}/{self.planned} landed, RMS XY "
                f"{num(self.rms_xy_cm, 2)} cm, median {num(self.median_xy_cm, 2)} cm, worst {num(self.worst_xy_cm, 1)} "
                f"cm{refused}{errors})")


def _key(r: RobustRecord | RobustRow) -> tuple[str, float, str, str]:
    return r.engine, r.release_jitter, r.scenario, r.controller


def summarize_robustness(records: list[RobustRecord], targets: Any = None) -> list[RobustRow]:
    """One row per engine, kind of plan, scenario and controller, in the order they first appear.

    ``targets``: if given, the target indices to summarise (e.g. those every kind of plan planned,
    to compare plain and robust plans on the same throws); default all.
    """
    groups: dict[tuple[str, float, str, str], list[RobustRecord]] = {}
    for r in records:
        if targets is None or r.index in targets:
            groups.setdefault(_key(r), []).append(r)
    rows = []
    for (engine, jitter, scenario, controller), group in groups.items():
        mine = [r for r in group if r.planned]
        xy = [r.xy_error for r in mine if r.landed and math.isfinite(r.xy_error)]
        rows.append(RobustRow(
            scenario, controller, len(mine), len(xy),
            100 * float(np.sqrt(np.mean(np.square(xy)))) if xy else math.nan,
            100 * float(np.median(xy)) if xy else math.nan,
            100 * max(xy, default=math.nan),
            sum(r.refusal is not None for r in mine), sum(r.error is not None for r in mine), engine, jitter))
    return rows


def planned_by_all(records: list[RobustRecord]) -> set[int]:
    """The indices of the targets that every kind of plan among ``records`` planned."""
    kinds = {r.release_jitter for r in records}
    planned: dict[int, set[float]] = {}
    for r in records:
        planned.setdefault(r.index, set())
        if r.planned:
            planned[r.index].add(r.release_jitter)
    return {index for index, made in planned.items() if made == kinds}


def robustness_table(rows: list[RobustRow]) -> str:
    """The rows as a Markdown table: one line per scenario, kind of plan and engine (plain plans first,
    MuJoCo first), RMS XY [cm] per controller side by side."""
    num = number_text
    controllers = list(dict.fromkeys(r.controller for r in rows))
    by = {_key(r): r for r in rows}
    head = "| perturbation | plans | engine | planned | " + " | ".join(
        f"{c}: RMS XY [cm] | median | worst | landed" for c in controllers)
    lines = [head + " |", "|" + "---|" * (4 + 4 * len(controllers))]
    kinds = sorted({(r.release_jitter, ENGINES.index(r.engine), r.engine) for r in rows})
    for scenario in dict.fromkeys(r.scenario for r in rows):
        for jitter, _, engine in kinds:
            mine = [by.get((engine, jitter, scenario, c)) for c in controllers]
            if not any(mine):
                continue
            cells = [scenario, plans_label(jitter), ENGINE_NAMES[engine], str(next(r for r in mine if r).planned)]
            for r in mine:
                cells += ["—"] * 4 if r is None else [
                    num(r.rms_xy_cm, 2), num(r.median_xy_cm, 2), num(r.worst_xy_cm, 1),
                    f"{r.landed}{f' ({r.refused} refused)' if r.refused else ''}"]
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def run_robustness(targets: np.ndarray, approach: float | tuple[float, float], scenarios: tuple[str, ...], *,
                   robot: str = "iiwa7", limits: str = "datasheet", closed_loop: bool = True, seed: int = 0,
                   release_jitters: tuple[float, ...] = (0.0,), engines: tuple[str, ...] = ("mujoco",),
                   workers: int = 2, progress: bool = True, executor: str = "local",
                   address: str | None = None) -> list[RobustRecord]:
    """:func:`evaluate_robustness` over every target, on ``workers`` workers of ``executor``.

    ``release_jitters`` [s]: each target is planned for each (0: plainly); ``engines``: each plan is
    thrown in each, under the scenarios it models (:func:`engine_scenarios`). ``executor``,
    ``address``: where the targets run (:func:`~tossopt.eval.executors.run_pool`): local processes
    (the default) or a Ray cluster; the records are the same.

    Raises:
        InvalidRequest: an unknown scenario, engine or executor, an engine that models none of the
            scenarios, a release jitter outside ``[0, MAX_JITTER]``, targets that are not (N, 3), a
            negative or fractional seed, or fewer than one worker.
        ExecutorUnavailable: ``executor="ray"`` without Ray installed, or no cluster at ``address``.
    """
    from ..validation import check_jitter

    for name, value in (("scenarios", scenarios), ("release_jitters", release_jitters), ("engines", engines)):
        if isinstance(value, str):
            raise InvalidRequest(f"{name} must be a tuple of names, e.g. ({value!r},), got the string {value!r}")
        if not isinstance(value, (tuple, list)) or not value:
            raise InvalidRequest(f"{name} must be a non-empty tuple, got {value!r}")
    for scenario in scenarios:
        if scenario not in SCENARIOS:
            raise InvalidRequest(f"perturbation scenario must be one of {_names(SCENARIOS)}, got {scenario!r}")
    for engine in engines:
        check_engine(engine)
        if not engine_scenarios(engine, tuple(scenarios)):
            raise InvalidRequest(f"the {engine} cell models none of the scenarios {_names(tuple(scenarios))}: "
                                 f"it models {_names(DRAKE_SCENARIOS)}")
    jitters = tuple(check_jitter(j) for j in release_jitters)
    targets = check_targets(targets)
    workers = check_workers(workers, check_executor(executor, address), address)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InvalidRequest(f"seed must be a whole number >= 0, got {seed!r}")
    controllers = CONTROLLERS[:3] if closed_loop else CONTROLLERS[:2]
    jobs = [(i, tuple(map(float, t)), approach, robot, limits, tuple(scenarios), controllers, seed, jitters,
             tuple(engines)) for i, t in enumerate(targets)]
    return run_pool(evaluate_robustness, jobs, workers=workers, label="robustness", progress=progress,
                    executor=executor, address=address)
