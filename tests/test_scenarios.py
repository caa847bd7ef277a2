"""Tests of the paper's scenarios (tossopt.eval.scenarios): seed-limit plans fly, datasheet refusals explain."""

from __future__ import annotations

import math

import pytest

from tossopt.errors import InfeasibleThrow
from tossopt.eval.scenarios import SCENARIOS, outcome_table, run_scenario, scenario


@pytest.fixture(scope="module")
def outcomes():
    return {
        ("bin at 1.41 m", "seed"): run_scenario(scenario("bin at 1.41 m"), "seed"),
        ("low goal", "seed"): run_scenario(scenario("low goal"), "seed"),
        ("bin at 7.07 m", "datasheet"): run_scenario(scenario("bin at 7.07 m"), "datasheet", simulate=False),
        ("high goal", "datasheet"): run_scenario(scenario("high goal"), "datasheet", simulate=False),
    }


def test_the_scenarios_are_the_papers_six_at_its_distances():
    distances = {s.name: s.distance for s in SCENARIOS}
    assert len(SCENARIOS) == 6
    assert distances["bin at 1.41 m"] == pytest.approx(math.sqrt(2))
    assert distances["bin at 4.24 m"] == pytest.approx(3 * math.sqrt(2))
    assert distances["bin at 7.07 m"] == pytest.approx(5 * math.sqrt(2))
    assert distances["three-pointer"] == pytest.approx(7.25)
    assert scenario("three-pointer").target[2] == 3.0
    assert scenario("high goal").target == (-1.0, 1.0, 4.0)
    assert scenario("low goal").target == (-3.0, -3.0, -4.0)


def test_an_unknown_scenario_name_raises_a_key_error_listing_the_names():
    with pytest.raises(KeyError, match="three-pointer"):
        scenario("free throw")


@pytest.mark.parametrize("key", [("bin at 1.41 m", "seed"), ("low goal", "seed")])
def test_a_seed_limit_plan_simulates_to_a_landing(outcomes, key):
    outcome = outcomes[key]
    assert outcome.feasible and outcome.refusal is None
    assert outcome.plan.robot.limits.name == "seed"
    assert outcome.plan.approach_angle <= math.radians(-45) + 1e-6
    assert outcome.result.released and outcome.result.landed
    assert outcome.result.landing[2] == pytest.approx(outcome.scenario.target[2], abs=1e-6)


def test_a_far_bin_under_datasheet_limits_is_refused_with_the_reach_that_binds(outcomes):
    outcome = outcomes[("bin at 7.07 m", "datasheet")]
    assert not outcome.feasible and outcome.result is None
    refusal = outcome.refusal
    assert isinstance(refusal, InfeasibleThrow)
    assert refusal.max_distance is not None and 1.0 < refusal.max_distance < outcome.scenario.distance
    assert "too far" in refusal.reason and "joint speed" in refusal.reason
    assert f"{refusal.max_distance:.2f} m" in str(refusal) and "limits='seed'" in str(refusal)


def test_the_high_goal_under_datasheet_limits_is_refused_as_out_of_reach_at_that_height(outcomes):
    refusal = outcomes[("high goal", "datasheet")].refusal
    assert isinstance(refusal, InfeasibleThrow)
    assert refusal.feasible_angles is None
    assert "(-1.000, 1.000, 4.000)" in str(refusal)


def test_the_table_has_a_row_per_outcome_saying_planned_or_why_not(outcomes):
    table = outcome_table(list(outcomes.values()))
    lines = table.splitlines()
    assert len(lines) == 2 + len(outcomes)
    assert sum("| planned |" in line for line in lines) == 2
    assert sum("refused: too far" in line for line in lines) == 1
    assert all(line.count("|") == lines[0].count("|") for line in lines)
