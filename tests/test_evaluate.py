"""Tests of the grid evaluation (tossopt.eval) and the seed's method in the simulator."""

from __future__ import annotations

import argparse
import json
import math

import numpy as np
import pytest

from tossopt import load_robot
from tossopt.baselines import seed_plan
from tossopt.baselines.seed_sim import SEED_THRESHOLDS_DEG, SeedStroke, SeedThrow, simulate_seed
from tossopt.errors import InvalidRequest
from tossopt.eval import (
    NEAR_DISTANCE,
    ThrowRecord,
    evaluate_target,
    main,
    markdown_table,
    reach_grid,
    seed_grid,
    summarize,
)


@pytest.fixture(scope="module")
def seed_robot():
    return load_robot("iiwa7", "seed")


@pytest.fixture(scope="module")
def near_seed_throw(seed_robot) -> SeedThrow:
    return SeedThrow.from_seed_plan(seed_plan(np.array([-1.0, 1.0, -3.0]), seed_robot), seed_robot)


def test_seed_grid_holds_the_175_integer_targets_of_fig_5_with_28_within_3_m():
    grid = seed_grid()
    assert grid.shape == (175, 3)
    assert len({tuple(t) for t in grid}) == 175
    np.testing.assert_array_equal(grid, np.round(grid))
    assert grid[:, 0].min() == -5 and grid[:, 0].max() == -1
    assert grid[:, 1].min() == 1 and grid[:, 1].max() == 5
    assert grid[:, 2].min() == -3 and grid[:, 2].max() == 3
    assert int(np.sum(np.hypot(grid[:, 0], grid[:, 1]) <= NEAR_DISTANCE)) == 28


def test_reach_grid_spans_radii_from_0_8_to_3_m_at_8_headings_and_3_heights():
    grid = reach_grid()
    radii = np.hypot(grid[:, 0], grid[:, 1])
    headings = np.round(np.degrees(np.arctan2(grid[:, 1], grid[:, 0])) % 360, 6)
    assert grid.shape == (7 * 8 * 3, 3)
    assert radii.min() == pytest.approx(0.8) and radii.max() == pytest.approx(3.0)
    assert len(set(headings)) == 8
    assert sorted(set(grid[:, 2])) == [-0.5, 0.0, 0.5]


def test_a_scaled_reach_grid_runs_its_radii_from_0_8_m_to_the_arms_reach_at_each_height():
    from tossopt.eval.grids import scaled_reach_grid

    reach = {-0.5: 3.19, 0.0: 3.13, 0.5: 2.46}
    grid = scaled_reach_grid(reach)
    radii = np.hypot(grid[:, 0], grid[:, 1])
    assert grid.shape == reach_grid().shape
    for z, farthest in reach.items():
        at = np.isclose(grid[:, 2], z)
        assert at.sum() == 7 * 8
        assert np.unique(np.round(radii[at], 9)) == pytest.approx(np.linspace(0.8, farthest, 7))
        headings = np.round(np.degrees(np.arctan2(grid[at, 1], grid[at, 0])) % 360, 6)
        assert sorted(set(headings)) == pytest.approx(list(range(0, 360, 45)))
    small = scaled_reach_grid(reach, small=True)
    assert len(small) == 6
    assert all(np.min(np.linalg.norm(grid - t, axis=1)) < 1e-12 for t in small)
    for z, farthest in reach.items():  # the small grid throws to the arm's reach at every height
        assert np.hypot(small[:, 0], small[:, 1])[np.isclose(small[:, 2], z)].max() == pytest.approx(farthest)


@pytest.mark.parametrize("reach", [{-0.5: 3.0, 0.0: 3.0}, {-0.5: 3.0, 0.0: math.nan, 0.5: 2.0},
                                   {-0.5: 3.0, 0.0: 0.5, 0.5: 2.0}, [3.0, 3.0, 3.0]])
def test_a_scaled_reach_grid_wants_a_finite_reach_of_at_least_0_8_m_at_every_height(reach):
    from tossopt.eval.grids import scaled_reach_grid

    with pytest.raises(InvalidRequest, match="at least 0.8 m at each height"):
        scaled_reach_grid(reach)


def test_small_grids_are_subsets_of_the_full_ones():
    for small, full in ((seed_grid(True), seed_grid()), (reach_grid(True), reach_grid())):
        assert 0 < len(small) < len(full)
        for target in small:
            assert np.min(np.linalg.norm(full - target, axis=1)) < 1e-9


def test_seed_stroke_is_the_seed_plans_velocity_step_and_reaches_its_release_state(seed_robot, near_seed_throw):
    plan = near_seed_throw.seed
    stroke = near_seed_throw.trajectory
    times = np.array([-0.1, 0.0, 0.3 * plan.tau, plan.tau, plan.tau + 0.1])
    q, dq, ddq, _ = stroke.sample(times)
    q_ref, dq_ref = plan.velocity_step(times)
    np.testing.assert_allclose(q, q_ref, atol=1e-12)
    np.testing.assert_allclose(dq, dq_ref, atol=1e-12)
    assert np.all(ddq == 0)
    assert stroke.duration == plan.tau and stroke.release_time == pytest.approx(plan.lam * plan.tau)
    q_rel, dq_rel, _ = stroke.at(stroke.release_time)
    position, velocity = seed_robot.object_state(q_rel, dq_rel)
    np.testing.assert_allclose(position, near_seed_throw.release.position, atol=1e-9)
    np.testing.assert_allclose(velocity, near_seed_throw.release.velocity, atol=1e-9)


def test_a_seed_stroke_rejects_a_non_positive_throw_time():
    with pytest.raises(ValueError, match="throw_time"):
        SeedStroke(np.zeros(7), np.ones(7), 0.0, 0.5)


def test_the_seeds_slow_near_throw_lands_within_15_cm_of_its_target_in_simulation(near_seed_throw):
    result = simulate_seed(near_seed_throw, 0.0)
    assert result.released and result.landed
    assert result.release_mode == "seed" and result.threshold == 0.0
    assert result.xy_error < 0.15
    assert abs(result.heading_error) < math.radians(1.0)  # the seed's planar stroke keeps its heading


def test_the_seed_method_gives_one_record_per_release_threshold_and_one_with_a_fast_gripper():
    records = evaluate_target((0, (-1.0, 1.0, -3.0), "seed", None, "iiwa7", "seed"))
    assert [r.threshold_deg for r in records] == [*SEED_THRESHOLDS_DEG, 0.0]
    assert [r.gripper_period for r in records] == [None] * len(SEED_THRESHOLDS_DEG) + [1e-3]
    assert all(r.planned and r.landed and r.error is None for r in records)
    rows = summarize(records)
    assert [r.release for r in rows] == ["launch angle -3°", "launch angle +0°", "launch angle +3°",
                                         "launch angle +6°", "launch angle +0°, gripper commands every 1 ms"]


def test_a_refused_target_is_counted_with_the_planners_reason():
    records = evaluate_target((0, (-5.0, 5.0, 0.0), "tossopt", math.radians(-45), "iiwa7", "datasheet"))
    assert len(records) == 1 and not records[0].planned
    assert records[0].refusal
    (row,) = summarize(records)
    assert (row.planned, row.targets, row.landed) == (0, 1, 0)
    assert math.isnan(row.rms_xy_cm)


def _record(index: int, target: list[float], xy: float, angle: float, phi: float, short: bool) -> ThrowRecord:
    return ThrowRecord(index=index, target=target, distance=math.hypot(target[0], target[1]), method="tossopt",
                       threshold_deg=None, planned=True, landed=True, xy_error=xy,
                       range_error=-xy if short else xy, angle_error_deg=angle, heading_error_deg=phi,
                       release_time_error=0.001, release_position_error=0.002, release_velocity_error=0.03,
                       plan_time=0.1, sim_time=0.2, within_datasheet=True)


def test_the_table_takes_rms_over_all_targets_and_over_those_within_3_m():
    records = [
        _record(0, [-1.0, 1.0, 0.0], 0.03, 1.0, 0.1, True),
        _record(1, [-2.0, 2.0, 0.0], 0.04, -2.0, -0.2, False),
        _record(2, [-4.0, 4.0, 0.0], 0.12, 2.0, 0.2, True),
        ThrowRecord(3, [-5.0, 5.0, 0.0], math.hypot(5, 5), "tossopt", None, False, refusal="too far"),
    ]
    records[1].violations = ["torque of A2 (1.100× the limit)"]
    (row,) = summarize(records)
    assert (row.targets, row.planned, row.landed, row.near_targets, row.near_landed) == (4, 3, 3, 2, 2)
    assert row.rms_xy_cm == pytest.approx(100 * math.sqrt((0.03**2 + 0.04**2 + 0.12**2) / 3))
    assert row.near_rms_xy_cm == pytest.approx(100 * math.sqrt((0.03**2 + 0.04**2) / 2))
    assert row.rms_angle_deg == pytest.approx(math.sqrt((1 + 4 + 4) / 3))
    assert row.near_rms_phi_deg == pytest.approx(math.sqrt((0.01 + 0.04) / 2))
    assert row.worst_xy_cm == pytest.approx(12.0)
    assert row.short_fraction == pytest.approx(2 / 3)
    assert row.throws_with_violations == 1
    table = markdown_table([row])
    assert table.count("\n") == 2 and "| 3/4 |" in table


def test_eval_command_writes_json_markdown_and_figures_for_the_small_reach_grid(tmp_path):
    args = argparse.Namespace(grid="reach", robot="iiwa7", limits="datasheet", method="tossopt",
                              json=str(tmp_path / "r.json"), markdown=str(tmp_path / "r.md"),
                              png=str(tmp_path / "r.png"), small=True, workers=2)
    assert main(args) == 0
    data = json.loads((tmp_path / "r.json").read_text())
    assert len(data["throws"]) == len(reach_grid(True)) and data["workers"] == 2
    assert "_deg is in degrees" in data["units"]
    (row,) = data["rows"]
    assert row["planned"] + len(data["refused"]) == row["targets"] == 6
    assert row["landed"] > 0 and row["rms_xy_cm"] < 20  # a sanity bound; the figures are in benchmarks/
    assert "| tossopt | compensated |" in (tmp_path / "r.md").read_text()
    for name in ("r.png", "r_joints.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_eval_command_rejects_an_unknown_method_with_a_typed_error():
    args = argparse.Namespace(grid="seed", robot="iiwa7", limits="seed", method="drake", json=None,
                              markdown=None, png=None, small=True, workers=1)
    with pytest.raises(InvalidRequest, match="method must be one of"):
        main(args)


@pytest.mark.parametrize(("method", "perturb", "closed_loop", "match"), [
    ("tossopt", None, True, "give --perturb too"),
    ("tossopt", "gravity x2", False, "--perturb must be one of .* or .all."),
    ("seed", "random", False, "runs tossopt's plans"),
])
def test_eval_command_rejects_bad_perturbation_options_with_a_typed_error(method, perturb, closed_loop, match):
    args = argparse.Namespace(grid="reach", robot="iiwa7", limits="datasheet", method=method, json=None,
                              markdown=None, png=None, small=True, workers=1, perturb=perturb,
                              closed_loop=closed_loop, perturb_seed=0)
    with pytest.raises(InvalidRequest, match=match):
        main(args)


@pytest.mark.parametrize(("robot", "method"), [("xarm7", "seed"), ("panda", "both"), ("ur5", "seed")])
def test_eval_refuses_the_seeds_method_on_an_arm_other_than_the_iiwa_before_any_work(robot, method, monkeypatch):
    from tossopt.eval import command

    monkeypatch.setattr(command, "run_grid", lambda *a, **k: pytest.fail("the evaluation started"))
    args = argparse.Namespace(grid="reach", robot=robot, limits="datasheet", method=method, json=None,
                              markdown=None, png=None, small=True, workers=1)
    with pytest.raises(InvalidRequest, match=f"iiwa's stroke .* not robot='{robot}'; use method='tossopt'"):
        main(args)


def test_the_eval_report_lists_throws_that_failed_in_the_simulator_and_names_datasheet_speeds():
    from tossopt.eval import markdown_report, report

    failed = ThrowRecord(0, [0.85, -1e-16, 0.0], 0.85, "tossopt", None, True, error="StopIteration: ")
    good = _record(1, [1.2, 0.0, 0.5], 0.001, 0.0, 0.0, False)
    data = report([failed, good], grid="reach", robot="xarm7", limits="datasheet", small=True,
                  approach=math.radians(-45), timings={"tossopt": 1.0}, workers=1)
    text = markdown_report(data, summarize([failed, good]))
    assert "Failed in the simulator: 1 planned throws.\n- (0.85, 0.00, 0.00) m (tossopt): StopIteration" in text
    assert "| within datasheet speeds |" in text and "iiwa" not in text


@pytest.mark.slow
def test_an_xarm7_throw_of_the_reach_grid_lands_within_a_centimetre_in_mujoco():
    (record,) = evaluate_target((0, (0.85, 0.85, 0.0), "tossopt", math.radians(-45), "xarm7", "datasheet"))
    assert record.planned and record.landed and record.error is None, record
    assert record.xy_error < 0.01 and not record.violations
    assert record.max_torque_ratio <= 1.0 + 1e-9  # the motors clip; the command before clipping is no smaller
    assert record.max_commanded_torque_ratio >= record.max_torque_ratio - 1e-9


def test_a_record_keeps_the_torque_the_controller_commanded_beside_the_clipped_one():
    from types import SimpleNamespace


    effort = np.array([100.0, 10.0])
    result = SimpleNamespace(
        wall_time=0.1, landed=True, released=True, xy_error=0.001, range_error=0.001, angle_error=0.0,
        heading_error=0.0, release_time_error=0.0, release_position_error=np.zeros(3),
        release_velocity_error=np.zeros(3), release_slip_velocity=np.zeros(3), free_flight_time=0.2,
        separation_time=0.2, tracking_error=0.0, limit_violations=lambda: [], max_speed_ratio=np.array([0.5, 0.5]),
        max_torque_ratio=np.array([1.0, 0.4]), commanded_torques=np.array([[50.0, -2.0], [-230.0, 4.0]]),
        limits=SimpleNamespace(effort=effort))
    record = ThrowRecord(0, [1.0, 0.0, 0.0], 1.0, "tossopt", None, True).fill(result)
    assert record.max_torque_ratio == 1.0 and record.max_commanded_torque_ratio == pytest.approx(2.3)


# --- reprs and input checks ----------------------------------------------------------------------


def test_records_and_rows_have_short_readable_reprs():
    landed = ThrowRecord(2, [1.2, -1e-12, 0.5], 1.2, "tossopt", None, True, landed=True, released=True,
                         xy_error=0.0011, angle_error_deg=0.02, heading_error_deg=-0.004)
    assert repr(landed) == "ThrowRecord(#2 (1.20, 0.00, 0.50) m, tossopt, compensated: xy 0.11 cm, angle +0.02°, " \
                           "φ -0.004°)"
    refused = ThrowRecord(5, [6.0, 0.0, 0.0], 6.0, "tossopt", None, False,
                          refusal="cannot throw to target (6.000, 0.000, 0.000) m. Try a closer target.")
    assert refused.summary() == "refused: cannot throw to target (6.000, 0.000, 0.000) m"
    (row,) = summarize([landed, refused])
    text = repr(row)
    assert text.startswith("Row(tossopt, compensated: 1/2 planned, 1 landed, RMS XY 0.11 cm") and len(text) < 150


@pytest.mark.parametrize(("call", "words"), [
    (lambda: __import__("tossopt.eval", fromlist=["run_grid"]).run_grid(np.zeros((2, 2)), "tossopt", -0.7),
     ["targets", "(N, 3)"]),
    (lambda: __import__("tossopt.eval", fromlist=["run_grid"]).run_grid(np.ones((1, 3)), "drake", -0.7),
     ["method", "'tossopt'"]),
    (lambda: __import__("tossopt.eval", fromlist=["run_grid"]).run_grid(np.ones((1, 3)), "tossopt", -0.7,
                                                                            robot="ur10"), ["robot", "'iiwa7'"]),
    (lambda: __import__("tossopt.eval", fromlist=["run_grid"]).run_grid(np.ones((1, 3)), "tossopt", 0.7),
     ["approach_angle"]),
    (lambda: __import__("tossopt.eval", fromlist=["run_grid"]).run_grid(np.ones((1, 3)), "tossopt", -0.7,
                                                                            workers=0), ["workers", ">= 1"]),
    (lambda: __import__("tossopt.eval", fromlist=["make_throw"]).make_throw(
        "both", np.ones(3), -0.7, "iiwa7", "datasheet"), ["method", "'seed'"]),
    (lambda: __import__("tossopt.eval", fromlist=["run_grid"]).run_grid(np.ones((1, 3)), "seed", -0.7,
                                                                            robot="xarm7"), ["iiwa", "'xarm7'"]),
])
def test_a_grid_run_checks_its_arguments_before_any_worker_starts(call, words, monkeypatch):
    from tossopt.eval import run

    monkeypatch.setattr(run, "run_pool", lambda *a, **k: pytest.fail("the run started"))
    with pytest.raises(InvalidRequest) as refused:
        call()
    for word in words:
        assert word in str(refused.value)


def test_eval_checks_its_output_paths_before_the_first_target(tmp_path, monkeypatch):
    from tossopt.eval import command

    monkeypatch.setattr(command, "run_grid", lambda *a, **k: pytest.fail("the evaluation started"))
    args = argparse.Namespace(grid="reach", robot="iiwa7", limits="datasheet", method="tossopt",
                              json=str(tmp_path / "missing" / "r.json"), markdown=None, png=None, small=True,
                              workers=1)
    with pytest.raises(InvalidRequest, match="--json .* does not exist"):
        main(args)


def test_a_perturbed_eval_draws_its_error_bars_to_the_png(tmp_path, monkeypatch, capsys):
    from tossopt.eval import RobustRecord, command

    def fake_run(targets, approach, scenarios, **options):
        return [RobustRecord(0, [1.2, 0.5, 0.0], 1.3, s, "", c, True, landed=True, xy_error=0.01 * (k + 1))
                for s in scenarios for k, c in enumerate(("compensated", "seed"))]

    monkeypatch.setattr(command, "run_robustness", fake_run)
    args = argparse.Namespace(grid="reach", robot="iiwa7", limits="datasheet", method="tossopt", json=None,
                              markdown=None, png=str(tmp_path / "bars.png"), small=True, workers=1,
                              perturb="mass x2", closed_loop=False, perturb_seed=0)
    assert main(args) == 0
    assert (tmp_path / "bars.png").read_bytes()[:4] == b"\x89PNG"
    assert "closed loop" not in capsys.readouterr().out  # not run, so not explained


@pytest.mark.parametrize(("engine", "engines"), [(None, ("mujoco",)), ("mujoco", ("mujoco",)),
                                                 ("drake", ("drake",)), ("both", ("mujoco", "drake"))])
def test_a_perturbed_eval_throws_in_the_engines_its_engine_option_names(engine, engines, tmp_path, monkeypatch,
                                                                         capsys):
    from tossopt.eval import RobustRecord, command

    asked = []

    def fake_run(targets, approach, scenarios, **options):
        asked.append(options["engines"])
        return [RobustRecord(0, [1.2, 0.5, 0.0], 1.3, s, "", "compensated", True, landed=True, xy_error=0.01,
                             engine=e) for s in scenarios for e in options["engines"]]

    monkeypatch.setattr(command, "run_robustness", fake_run)
    args = argparse.Namespace(grid="reach", robot="iiwa7", limits="datasheet", method="tossopt", json=None,
                              markdown=None, png=str(tmp_path / "bars.png"), small=True, workers=1,
                              perturb="delay +20 ms", closed_loop=False, perturb_seed=0)
    if engine is not None:
        args.engine = engine
    assert main(args) == 0
    assert asked == [engines]
    table = capsys.readouterr().out
    assert all(f"| {name} |" in table for name in {"mujoco": "MuJoCo", "drake": "Drake"}.values()
               if name.lower() in engines)


def test_a_perturbed_eval_refuses_an_unknown_engine_before_any_throw(monkeypatch):
    from tossopt.eval import command

    monkeypatch.setattr(command, "run_robustness", lambda *a, **k: pytest.fail("the run started"))
    args = argparse.Namespace(grid="reach", robot="iiwa7", limits="datasheet", method="tossopt", json=None,
                              markdown=None, png=None, small=True, workers=1, perturb="random", closed_loop=False,
                              perturb_seed=0, engine="bullet")
    with pytest.raises(InvalidRequest, match="engine"):
        main(args)


def test_scenarios_say_their_approach_in_degrees_and_an_unknown_one_is_a_typed_error():
    from tossopt.errors import UnknownScenario
    from tossopt.eval import ScenarioOutcome, run_scenario, scenario

    assert repr(scenario("high goal")) == "Scenario('high goal', target (-1.00, 1.00, 4.00) m, approach -89.0° to " \
                                          "-45.0°)"
    with pytest.raises(UnknownScenario, match="no scenario 'free throw'; the scenarios are 'bin at 1.41 m'") as e:
        scenario("free throw")
    assert isinstance(e.value, KeyError) and isinstance(e.value, InvalidRequest)
    with pytest.raises(InvalidRequest, match="limits must be one of"):
        run_scenario(scenario("high goal"), "loose")
    with pytest.raises(InvalidRequest, match="takes a Scenario"):
        run_scenario("high goal")
    outcome = ScenarioOutcome(scenario("high goal"), "datasheet", None,
                              __import__("tossopt").InfeasibleThrow("long. Try x.", reason="too high"), None, None,
                              0.1)
    assert repr(outcome) == "ScenarioOutcome('high goal', datasheet limits: refused: too high)"



def test_the_evaluation_imports_as_the_subpackage_tossopt_eval():
    from tossopt import eval as evaluation
    from tossopt.eval.run import run_grid

    assert evaluation.__name__ == "tossopt.eval" and evaluation.run_grid is run_grid
