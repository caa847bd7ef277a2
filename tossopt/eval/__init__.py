"""Evaluation in simulation: target grids, the seed's error metrics, robustness, the paper's scenarios.

``tossopt eval`` (:func:`tossopt.eval.command.main`) plans and simulates every target of a grid
and reports the seed's Fig. 5 table, for tossopt and the seed's method:

* :mod:`~tossopt.eval.grids`: the targets (``seed``: the seed's 175; ``reach``: 168 the real
  iiwa 7 can reach), each with a ``small`` subset for CI;
* :mod:`~tossopt.eval.run`: one target planned and simulated (:func:`evaluate_target`), and a grid
  of them (:func:`run_grid`) on :mod:`~tossopt.eval.executors`' local process pool or on Ray
  (:mod:`~tossopt.eval.cluster`, ``executor="ray"``);
* :mod:`~tossopt.eval.metrics`: one record per throw and the table's rows (RMS XY, angle and φ
  errors, over all targets and those within 3 m); :mod:`~tossopt.eval.report`: the Markdown
  table, the JSON of every throw, the error maps;
* :mod:`~tossopt.eval.robustness`: the same grid under perturbations, open loop and corrected
  once (:mod:`~tossopt.eval.correction`);
* :mod:`~tossopt.eval.scenarios`: the seed paper's bins, goals and three-pointer.

Two lists are called ``SCENARIOS``, so neither is exported here: the perturbations of
:data:`tossopt.eval.robustness.SCENARIOS` and the paper's throws of
:data:`tossopt.eval.scenarios.SCENARIOS`.

The planner and MuJoCo load only when a target is planned or thrown.
"""

from __future__ import annotations

from .command import main, perturbed_main
from .correction import CorrectedThrow, correct_once, timing_fit
from .executors import EXECUTORS, check_executor, check_workers, max_workers, run_pool
from .grids import GRIDS, REACH_APPROACH, SEED_APPROACH, check_targets, grid_targets, reach_grid, seed_grid
from .metrics import NEAR_DISTANCE, RECONTACT, Row, ThrowRecord, summarize
from .report import JSON_UNITS, markdown_report, markdown_table, report
from .robustness import (
    CONTROLLERS,
    RobustRecord,
    RobustRow,
    evaluate_robustness,
    robustness_table,
    run_robustness,
    scenario_perturbation,
    summarize_robustness,
)
from .run import (
    FAST_GRIPPER_PERIOD,
    METHODS,
    SEED_THRESHOLDS_DEG,
    evaluate_target,
    make_throw,
    run_grid,
    simulate_throw,
)
from .scenarios import Scenario, ScenarioOutcome, outcome_table, run_scenario, run_scenarios, scenario

__all__ = [
    "CONTROLLERS",
    "EXECUTORS",
    "FAST_GRIPPER_PERIOD",
    "GRIDS",
    "JSON_UNITS",
    "METHODS",
    "NEAR_DISTANCE",
    "REACH_APPROACH",
    "RECONTACT",
    "SEED_APPROACH",
    "SEED_THRESHOLDS_DEG",
    "CorrectedThrow",
    "RobustRecord",
    "RobustRow",
    "Row",
    "Scenario",
    "ScenarioOutcome",
    "ThrowRecord",
    "check_executor",
    "check_targets",
    "check_workers",
    "correct_once",
    "evaluate_robustness",
    "evaluate_target",
    "grid_targets",
    "main",
    "make_throw",
    "markdown_report",
    "markdown_table",
    "max_workers",
    "outcome_table",
    "perturbed_main",
    "reach_grid",
    "report",
    "robustness_table",
    "run_grid",
    "run_pool",
    "run_robustness",
    "run_scenario",
    "run_scenarios",
    "scenario",
    "scenario_perturbation",
    "seed_grid",
    "simulate_throw",
    "summarize",
    "summarize_robustness",
    "timing_fit",
]
