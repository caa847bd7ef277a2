"""Robustness in simulation: each target thrown under named perturbations, open loop and corrected once.

:func:`evaluate_robustness` runs one target under named scenarios (``none``, ``random`` or one
kind of :data:`~tossopt.sim.PERTURBATION_KINDS` at an end of the studied range) with the default
compensated release, the seed's launch-angle release (``release="seed"``, 20 Hz gripper,
threshold 0°) and, if asked, the corrected compensated throw (:func:`~tossopt.eval.correct_once`).
``tossopt eval --perturb`` and ``benchmarks/robustness.py`` are built on it.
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

SCENARIOS = ("none", "random", "delay -20 ms", "delay +20 ms", "mass x0.5", "mass x2", "offset 1 cm",
             "friction 0.3", "friction 1.0", "sensor noise")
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
        return f"RobustRecord(#{self.index} {point_text(self.target)} m, {self.scenario}, {self.controller}: " \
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


def evaluate_robustness(job: tuple[Any, ...]) -> list[RobustRecord]:
    """Plan one target and throw it under each scenario with each controller.

    Args:
        job: ``(index, target, approach, robot, limits, scenarios, controllers, seed[, release_jitter])``
            (controllers from :data:`CONTROLLERS`; plans robust to ``release_jitter`` [s] if given); the
            scenarios' random parts come from ``default_rng([seed, index, k])`` for the k-th
            scenario of :data:`SCENARIOS`, so a target's perturbations do not depend on which
            others run or in which order.

    Returns:
        One record per scenario and controller (one per scenario if the target is refused).
    """
    from ..planning.planner import get_planner
    from ..sim import simulate

    index, target_t, approach, robot, limits, scenarios, controllers, seed = job[:8]
    jitter = float(job[8]) if len(job) > 8 else 0.0
    target = np.asarray(target_t, dtype=float)
    distance = math.hypot(target[0], target[1])
    planner = get_planner(robot, limits, robust=jitter > 0)
    try:
        # The grid's own plan offline, as in tossopt.eval.run (no iteration budget); the
        # correction's re-plan keeps the interactive budget.
        plan: Any = planner.plan(target, approach, diagnose=False, budget=None, release_jitter=jitter)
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
        num = number_text
        refused = f", {self.refused} refused" if self.refused else ""
        errors = f", {self.errors} errors" if self.errors else ""
        return (f"RobustRow({self.scenario}, {self.controller}: {self.landed}/{self.planned} landed, RMS XY "
                f"{num(self.rms_xy_cm, 2)} cm, median {num(self.median_xy_cm, 2)} cm, worst {num(self.worst_xy_cm, 1)} "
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
    num = number_text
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
            cells += [num(r.rms_xy_cm, 2), num(r.median_xy_cm, 2), num(r.worst_xy_cm, 1),
                      f"{r.landed}{f' ({r.refused} refused)' if r.refused else ''}"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def run_robustness(targets: np.ndarray, approach: float | tuple[float, float], scenarios: tuple[str, ...], *,
                   robot: str = "iiwa7", limits: str = "datasheet", closed_loop: bool = True, seed: int = 0,
                   workers: int = 2, progress: bool = True, executor: str = "local",
                   address: str | None = None) -> list[RobustRecord]:
    """:func:`evaluate_robustness` over every target, on ``workers`` workers of ``executor``.

    ``executor``, ``address``: where the targets run (:func:`~tossopt.eval.executors.run_pool`):
    local processes (the default) or a Ray cluster; the records are the same.

    Raises:
        InvalidRequest: an unknown scenario or executor, targets that are not (N, 3), a negative or
            fractional seed, or fewer than one worker.
        ExecutorUnavailable: ``executor="ray"`` without Ray installed, or no cluster at ``address``.
    """
    if isinstance(scenarios, str):
        raise InvalidRequest(f"scenarios must be a tuple of names, e.g. ({scenarios!r},), got the string "
                             f"{scenarios!r}")
    for scenario in scenarios:
        if scenario not in SCENARIOS:
            raise InvalidRequest(f"perturbation scenario must be one of {_names(SCENARIOS)}, got {scenario!r}")
    targets = check_targets(targets)
    workers = check_workers(workers, check_executor(executor, address), address)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InvalidRequest(f"seed must be a whole number >= 0, got {seed!r}")
    controllers = CONTROLLERS[:3] if closed_loop else CONTROLLERS[:2]
    jobs = [(i, tuple(map(float, t)), approach, robot, limits, tuple(scenarios), controllers, seed)
            for i, t in enumerate(targets)]
    return run_pool(evaluate_robustness, jobs, workers=workers, label="robustness", progress=progress,
                    executor=executor, address=address)
