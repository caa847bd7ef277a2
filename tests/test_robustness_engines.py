"""Tests of the robustness evaluation in Drake (tossopt.eval.robustness with engines=("drake",)).

They need pydrake (``pip install 'tossopt[drake]'``) and skip cleanly without it.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from tossopt.errors import InvalidRequest
from tossopt.eval.robustness import (
    DRAKE_SCENARIOS,
    SCENARIOS,
    engine_scenarios,
    evaluate_robustness,
    scenario_perturbation,
)


@pytest.fixture(scope="module")
def pydrake():
    return pytest.importorskip("pydrake")


def test_the_drake_scenarios_are_exactly_those_the_drake_cell_models(pydrake) -> None:
    from tossopt.drake.engine import check_options

    for k, scenario in enumerate(SCENARIOS):
        settings = SimpleNamespace(perturbation=scenario_perturbation(scenario, np.random.default_rng([0, 0, k])))
        if scenario in DRAKE_SCENARIOS:
            check_options(None, settings)
        else:
            with pytest.raises(InvalidRequest, match="Drake cell models"):
                check_options(None, settings)
    assert engine_scenarios("mujoco", SCENARIOS) == SCENARIOS
    assert engine_scenarios("drake", SCENARIOS) == tuple(s for s in SCENARIOS if s in DRAKE_SCENARIOS)


def test_a_robust_plan_thrown_late_lands_alike_in_both_engines_and_the_closed_loop_runs_in_drake(pydrake) -> None:
    job = (0, (1.2, 0.0, 0.0), math.radians(-45.0), "iiwa7", "datasheet", ("delay +20 ms", "mass x2"),
           ("compensated", "closed loop"), 0, (0.02,), ("mujoco", "drake"))
    records = {(r.engine, r.scenario, r.controller): r for r in evaluate_robustness(job)}
    # Drake has no other ball mass: that scenario is thrown in MuJoCo only.
    assert sorted(records) == [("drake", "delay +20 ms", "closed loop"), ("drake", "delay +20 ms", "compensated"),
                               ("mujoco", "delay +20 ms", "closed loop"), ("mujoco", "delay +20 ms", "compensated"),
                               ("mujoco", "mass x2", "closed loop"), ("mujoco", "mass x2", "compensated")]
    assert all(r.planned and r.landed and r.error is None and r.release_jitter == 0.02 for r in records.values())
    late = [records[(engine, "delay +20 ms", "compensated")] for engine in ("mujoco", "drake")]
    # 20 ms late moves a plain throw of this target by 7 cm; the robust plan stays within a centimetre in both.
    assert all(r.xy_error < 0.01 for r in late)
    closed = records[("drake", "delay +20 ms", "closed loop")]
    assert closed.first_xy_error == pytest.approx(late[1].xy_error, abs=1e-4)  # its first throw is that throw
    assert closed.xy_error < 0.01
