"""Tests of the perturbations (tossopt.sim.perturb) and the closed-loop correction (tossopt.eval.correction)."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

import tossopt
from tossopt.errors import InvalidRequest
from tossopt.eval.correction import SAME_MOTION, correct_once, correction_aims, motion_change, replan_on_motion
from tossopt.eval.robustness import scenario_perturbation
from tossopt.sim import Perturbation, SimResult, simulate
from tossopt.sim.perturb import PERTURBATION_KINDS, JointSensor, extreme, offset_towards
from tossopt.sim.rollout import scene_for
from tossopt.sim.scene import SceneOptions


@pytest.fixture(scope="module")
def plan() -> tossopt.Plan:
    return tossopt.plan((1.2 * math.cos(0.8), 1.2 * math.sin(0.8), 0.0), math.radians(-45.0))


@pytest.fixture(scope="module")
def nominal(plan: tossopt.Plan) -> SimResult:
    return simulate(plan)


def _landing_shift(a: SimResult, b: SimResult) -> float:
    return float(np.linalg.norm(a.landing[:2] - b.landing[:2]))


def test_a_zero_perturbation_gives_exactly_the_unperturbed_throw(plan, nominal) -> None:
    for release in ("compensated", "seed"):
        plain = nominal if release == "compensated" else simulate(plan, release="seed")
        zero = simulate(plan, release=release, perturbation=Perturbation())
        np.testing.assert_array_equal(zero.landing, plain.landing)
        np.testing.assert_array_equal(zero.joint_positions, plain.joint_positions)
        assert zero.perturbation == "none"


def test_a_gripper_20_ms_slower_releases_20_ms_late_and_misses_by_centimetres(plan, nominal) -> None:
    slow = simulate(plan, perturbation=Perturbation(opening_delay=0.02))
    assert slow.separation_time - nominal.separation_time == pytest.approx(0.02, abs=1e-3)
    assert slow.opening_delay == nominal.opening_delay  # the controller keeps its belief
    assert _landing_shift(slow, nominal) > 0.03


@pytest.mark.parametrize("release", ["compensated", "seed"])
def test_a_gripper_20_ms_faster_releases_20_ms_early_with_either_controller(plan, release) -> None:
    plain = simulate(plan, release=release)
    fast = simulate(plan, release=release, perturbation=Perturbation(opening_delay=-0.02))
    assert fast.open_command_time - plain.open_command_time == pytest.approx(-0.02, abs=2e-4)
    assert fast.separation_time - plain.separation_time == pytest.approx(-0.02, abs=1e-3)
    assert _landing_shift(fast, plain) > 0.03


def test_doubling_the_ball_mass_doubles_it_in_the_mujoco_model_and_in_the_grip_load(plan, nominal) -> None:
    scene = scene_for(plan.robot, SceneOptions(timestep=1e-3, fine_timestep=1e-4))
    model = scene.private_model()
    body = int(model.geom_bodyid[scene.ball_geom])
    Perturbation(mass_factor=2.0).apply(scene, model)
    assert model.body_mass[body] == pytest.approx(2 * scene.model.body_mass[body])
    np.testing.assert_allclose(model.body_inertia[body], 2 * scene.model.body_inertia[body])
    heavy = simulate(plan, perturbation=Perturbation(mass_factor=2.0))
    # The pads must hold a larger inertial force with the same grip (not quite twice: the grip's
    # normal force also takes up part of the heavier ball's inertia across the pads).
    assert heavy.grip_friction_use > 1.3 * nominal.grip_friction_use
    assert not np.array_equal(heavy.landing, nominal.landing)


def test_lower_friction_is_set_on_the_ball_contact_and_needs_a_larger_share_of_the_grip(plan, nominal) -> None:
    scene = scene_for(plan.robot, SceneOptions(timestep=1e-3, fine_timestep=1e-4))
    model = scene.private_model()
    Perturbation(friction=0.3).apply(scene, model)
    assert model.geom_friction[scene.ball_geom, 0] == 0.3
    slippery = simulate(plan, perturbation=Perturbation(friction=0.5))
    assert slippery.grip_friction_use == pytest.approx(2 * nominal.grip_friction_use, rel=0.15)


def test_an_offset_grasp_holds_the_ball_a_centimetre_off_the_grasp_point_and_moves_the_landing(plan, nominal):
    offset = offset_towards(math.pi / 2)  # along the pads' width
    result = simulate(plan, perturbation=Perturbation(ball_offset=offset))
    robot = plan.robot
    data = robot.model.createData()
    for t in (0.0, 0.2):  # at rest and mid-stroke, while the grip holds
        k = int(np.searchsorted(result.times, t))
        pin.framesForwardKinematics(robot.model, data, result.joint_positions[k])
        frame = data.oMf[robot.object_frame_id]
        in_grasp = frame.rotation.T @ (result.ball_positions[k] - frame.translation)
        np.testing.assert_allclose(in_grasp, offset, atol=5e-4)
    assert _landing_shift(result, nominal) > 0.005


def test_sensor_noise_replays_from_its_seed_and_changes_the_throw(plan, nominal) -> None:
    noisy = Perturbation(position_noise=1e-4, velocity_noise=1e-2, seed=3)
    first, again = simulate(plan, perturbation=noisy), simulate(plan, perturbation=noisy)
    other = simulate(plan, perturbation=noisy.with_seed(4))
    np.testing.assert_array_equal(first.landing, again.landing)
    assert not np.array_equal(first.landing, other.landing)
    assert not np.array_equal(first.landing, nominal.landing)
    q, dq = np.zeros(7), np.zeros(7)
    reads = np.array([np.concatenate(JointSensor(noisy.with_seed(s)).read(q, dq)) for s in range(400)])
    assert np.std(reads[:, :7]) == pytest.approx(1e-4, rel=0.1)
    assert np.std(reads[:, 7:]) == pytest.approx(1e-2, rel=0.1)


def test_the_one_shot_correction_removes_most_of_a_systematic_miss(plan) -> None:
    cell = Perturbation(opening_delay=0.015, ball_offset=offset_towards(2.0), mass_factor=1.5, friction=0.6)
    corrected = correct_once(plan, cell)  # aim off the whole miss
    assert corrected.first.xy_error > 0.03
    assert corrected.second is not None and corrected.refusal is None
    assert corrected.xy_error < 0.2 * corrected.first.xy_error
    np.testing.assert_allclose(corrected.aim[:2], plan.target[:2] - corrected.miss)
    assert corrected.shares == (1.0, 1.0) and motion_change(plan, corrected.second_plan) <= SAME_MOTION


def test_the_correction_of_a_plan_taken_as_it_stood_stays_on_its_arm_motion() -> None:
    # The reach grid's (-1.2, 0, 0.5) m under its random draw (delay +13 ms, mass x1.6, 1 cm off centre):
    # a warm-started re-plan of this table throw left its motion (a joint 1.9 rad away) and the second
    # throw landed 16.7 cm off where the first had landed 12.1 cm off.
    from tossopt.eval.robustness import SCENARIOS

    plan = tossopt.plan((-1.2, 0.0, 0.5), math.radians(-45.0), budget=None)
    cell = scenario_perturbation("random", np.random.default_rng([0, 2, SCENARIOS.index("random")]))
    corrected = correct_once(plan, cell)
    assert corrected.first.xy_error > 0.05
    assert motion_change(plan, corrected.second_plan) <= SAME_MOTION
    assert corrected.xy_error < 0.5 * corrected.first.xy_error


def test_a_correction_aims_off_the_whole_miss_first_then_shares_of_its_radial_and_lateral_parts() -> None:
    target = np.array([1.2 * math.cos(0.8), 1.2 * math.sin(0.8), 0.3])
    radial = np.array([math.cos(0.8), math.sin(0.8)])
    lateral = np.array([-radial[1], radial[0]])
    miss = 0.03 * radial - 0.10 * lateral  # 3 cm long, 10 cm to the right
    aims = correction_aims(target, miss)
    assert aims[0][0] == (1.0, 1.0)
    np.testing.assert_allclose(aims[0][1], [*(target[:2] - miss), 0.3])
    shares = [k for k, _ in aims]
    assert len(shares) == 8 and (0.0, 0.0) not in shares
    left = [math.hypot((1 - a) * 0.03, (1 - b) * 0.10) for a, b in shares]
    assert left == sorted(left)  # what each leaves of the miss, least first
    for (a, b), aim in aims:
        shift = target[:2] - aim[:2]
        assert shift @ radial == pytest.approx(0.03 * a) and shift @ lateral == pytest.approx(-0.10 * b)
        assert aim[2] == 0.3
    # A miss with no lateral part: the lateral shares aim at the same points, tried once.
    assert [k for k, _ in correction_aims(target, 0.05 * radial)] == [(1.0, 1.0), (0.5, 1.0)]


def _fake_plan(target: Any, q: Any, dq: Any, *, warm_started: bool = True) -> Any:
    from types import SimpleNamespace

    return SimpleNamespace(target=np.asarray(target, float), release=SimpleNamespace(q=np.asarray(q, float),
                           dq=np.asarray(dq, float)), robot=SimpleNamespace(limits=SimpleNamespace(velocity=np.full(
                           3, 2.0))), checks=SimpleNamespace(release_jitter=0.0), requested_angle=None,
                           approach_angle=-0.7, solver=SimpleNamespace(warm_started=warm_started))


def test_a_throw_turned_about_the_base_is_the_same_arm_motion_and_another_branch_is_not() -> None:
    first = _fake_plan((1.0, 0.0, 0.0), [0.1, 0.5, -0.3], [1.0, 0.5, 0.0])
    turned = _fake_plan((math.cos(0.2), math.sin(0.2), 0.0), [0.3, 0.5, -0.3], [1.0, 0.5, 0.0])
    assert motion_change(first, first) == 0.0
    assert motion_change(first, turned) == pytest.approx(0.0, abs=1e-12)
    # Across the ±pi seam of the heading and of the base joint alike.
    behind = _fake_plan((-1.0, 1e-3, 0.0), [3.14, 0.5, -0.3], [1.0, 0.5, 0.0])
    across = _fake_plan((-1.0, -1e-3, 0.0), [math.remainder(3.14 + 2e-3, 2 * math.pi), 0.5, -0.3], [1.0, 0.5, 0.0])
    assert across.release.q[0] < 0 and motion_change(behind, across) == pytest.approx(0.0, abs=1e-6)
    assert motion_change(first, _fake_plan((1.0, 0.0, 0.0), [0.1, 2.0, -0.3], [1.0, 0.5, 0.0])) == pytest.approx(1.5)
    # Joint speeds count in shares of their limits (2 rad/s here).
    assert motion_change(first, _fake_plan((1.0, 0.0, 0.0), [0.1, 0.5, -0.3], [1.0, 0.5, 1.2])) == pytest.approx(0.6)


class _Planner:
    """Plans on the first throw's motion except for the aims it is told to refuse or to plan elsewhere."""

    def __init__(self, first: Any, elsewhere: list[np.ndarray], refused: list[np.ndarray]) -> None:
        self.first, self.elsewhere, self.refused, self.calls = first, elsewhere, refused, []

    def plan(self, aim: Any, request: Any, *, warm_start: Any, diagnose: bool, release_jitter: float) -> Any:
        from tossopt.errors import InfeasibleThrow

        self.calls.append((np.array(aim), warm_start is not None))
        if any(np.allclose(aim, a) for a in self.refused):
            raise InfeasibleThrow("no throw found", reason="no throw found")
        turn = math.atan2(aim[1], aim[0]) - math.atan2(self.first.target[1], self.first.target[0])
        q = self.first.release.q + [turn, 0.0, 0.0]
        if any(np.allclose(aim, a) for a in self.elsewhere):
            q = q + [0.0, 1.5, 0.0]  # another branch
        return _fake_plan(aim, q, self.first.release.dq, warm_started=warm_start is not None)


def test_a_correction_throws_the_largest_share_of_the_miss_on_the_first_throws_motion() -> None:
    first = _fake_plan((1.0, 0.0, 0.0), [0.1, 0.5, -0.3], [1.0, 0.5, 0.0])
    miss = np.array([-0.03, 0.08])  # 3 cm short, 8 cm to the left
    aims = dict(correction_aims(first.target, miss))
    # The whole miss: only on another branch, warm-started or not; half the radial part: refused.
    planner = _Planner(first, elsewhere=[aims[(1.0, 1.0)]], refused=[aims[(0.5, 1.0)]])
    throw, shares, aim, refusal = replan_on_motion(first, miss, planner)
    assert shares == (0.0, 1.0) and refusal is None
    np.testing.assert_allclose(aim, aims[(0.0, 1.0)])
    assert throw.target is not first.target and motion_change(first, throw) == pytest.approx(0.0, abs=1e-12)
    assert [warm for _, warm in planner.calls] == [True, False, True, True]  # afresh once, after the warm jump
    # Nothing on the motion: the first plan again, aimed at its own target; the whole aim's refusal said.
    planner = _Planner(first, elsewhere=[a for k, a in aims.items() if k != (1.0, 1.0)], refused=[aims[(1.0, 1.0)]])
    throw, shares, aim, refusal = replan_on_motion(first, miss, planner)
    assert throw is first and shares == (0.0, 0.0) and refusal == "no throw found"
    np.testing.assert_allclose(aim, first.target)


def test_the_timing_fit_finds_an_early_release_and_cancels_it(plan) -> None:
    corrected = correct_once(plan, Perturbation(opening_delay=-0.015), timing=True)
    assert corrected.timing_error == pytest.approx(-0.015, abs=2e-3)
    assert corrected.xy_error < 0.1 * corrected.first.xy_error


def test_random_perturbations_stay_in_the_studied_ranges_and_replay_from_their_seed() -> None:
    draws = [Perturbation.random(np.random.default_rng([7, k])) for k in range(300)]
    delays = np.array([p.opening_delay for p in draws])
    masses = np.array([p.mass_factor for p in draws])
    assert np.all(np.abs(delays) <= 0.02) and delays.min() < -0.015 and delays.max() > 0.015
    assert np.all((masses >= 0.5) & (masses <= 2.0))
    assert np.mean(masses < 1.0) == pytest.approx(0.5, abs=0.1)  # log-uniform: half below ×1
    assert all(np.linalg.norm(p.ball_offset) == pytest.approx(0.01) and p.ball_offset[0] == 0 for p in draws)
    assert all(0.3 <= (p.friction or 0) <= 1.0 and p.noisy for p in draws)
    assert repr(Perturbation.random(np.random.default_rng([7, 3]))) == repr(draws[3])


def test_every_named_scenario_is_one_kind_alone_or_none() -> None:
    rng = np.random.default_rng(0)
    assert scenario_perturbation("none", rng).is_zero
    assert not scenario_perturbation("random", rng).is_zero
    for kind in PERTURBATION_KINDS:
        assert not extreme(kind, rng).is_zero or kind == "friction 1.0"
    with pytest.raises(InvalidRequest):
        scenario_perturbation("gravity x2", rng)


@pytest.mark.parametrize("values", [
    {"opening_delay": 0.5}, {"opening_delay": math.nan}, {"mass_factor": 0.0}, {"mass_factor": math.inf},
    {"friction": 0.0}, {"friction": math.nan}, {"position_noise": -1e-4}, {"velocity_noise": 5.0},
    {"ball_offset": (0.01, 0.0, 0.0)}, {"ball_offset": (0.0, 0.02, 0.0)}, {"ball_offset": (0.0, math.nan, 0.0)},
    {"ball_offset": (0.0, 0.01)}, {"seed": -1}, {"mass_factor": "2"},
])
def test_out_of_range_or_non_finite_perturbations_raise_a_typed_error(values) -> None:
    with pytest.raises(InvalidRequest):
        Perturbation(**values)


def test_simulate_refuses_a_perturbation_that_is_not_one(plan) -> None:
    with pytest.raises(InvalidRequest, match="perturbation"):
        simulate(plan, perturbation={"opening_delay": 0.02})  # type: ignore[arg-type]


# --- reprs and input checks ----------------------------------------------------------------------


def test_a_corrected_throw_and_its_records_have_short_readable_reprs(plan) -> None:
    from tossopt.eval import CorrectedThrow, RobustRecord, RobustRow

    corrected = correct_once(plan, Perturbation(opening_delay=0.01))
    text = repr(corrected)
    assert len(text) < 200 and "array(" not in text and "SimResult(" not in text
    assert text.startswith("CorrectedThrow(first throw ") and "second throw" in text
    record = RobustRecord(3, [1.2, 0.5, -1e-12], 1.3, "mass x2", "mass ×2.00", "compensated", True, landed=True,
                          xy_error=0.0123)
    assert repr(record) == "RobustRecord(#3 (1.20, 0.50, 0.00) m, mass x2, compensated: xy 1.23 cm)"
    refused = RobustRecord(4, [9.0, 0.0, 0.0], 9.0, "none", "", "seed", False, refusal="too far. Try closer.")
    assert refused.summary() == "refused: too far"
    row = RobustRow("none", "seed", 6, 5, 1.234, 1.0, 2.5, 1, 0)
    assert repr(row) == ("RobustRow(none, seed: 5/6 landed, RMS XY 1.23 cm, median 1.00 cm, worst 2.5 cm, "
                         "1 refused)")
    assert isinstance(corrected, CorrectedThrow)


@pytest.mark.parametrize(("call", "words"), [
    (lambda plan: correct_once(plan, release="seed", timing=True), ["timing fit", "compensated"]),
    (lambda plan: correct_once(plan, perturbation="delay +20 ms"), ["perturbation", "Perturbation"]),
    (lambda plan: correct_once("plan"), ["correct_once", "tossopt.plan"]),
    (lambda plan: __import__("tossopt.eval", fromlist=["timing_fit"]).timing_fit(plan, [0.01]),
     ["miss", "(2,)"]),
    (lambda plan: __import__("tossopt.eval", fromlist=["timing_fit"]).timing_fit(plan, [0.01, 0.0],
                                                                                        bound=-1.0),
     ["bound", "(0, 1]"]),
    (lambda plan: scenario_perturbation("none", 3), ["rng", "default_rng"]),
])
def test_the_robustness_calls_check_their_arguments_with_a_typed_error(plan, call, words) -> None:
    with pytest.raises(InvalidRequest) as refused:
        call(plan)
    for word in words:
        assert word in str(refused.value)


@pytest.mark.parametrize(("options", "words"), [
    ({"scenarios": "random"}, ["scenarios must be a tuple", "('random',)"]),
    ({"scenarios": ("gravity x2",)}, ["must be one of", "'sensor noise'"]),
    ({"seed": -1}, ["seed", ">= 0"]),
    ({"workers": 0}, ["workers", ">= 1"]),
    ({"targets": np.zeros((3, 2))}, ["targets", "(N, 3)"]),
])
def test_a_robustness_run_checks_its_arguments_before_any_worker_starts(options, words, monkeypatch) -> None:
    from tossopt.eval import robustness, run_robustness

    monkeypatch.setattr(robustness, "run_pool", lambda *a, **k: pytest.fail("the run started"))
    arguments = {"targets": np.array([[1.2, 0.5, 0.0]]), "approach": -0.7, "scenarios": ("none",), **options}
    with pytest.raises(InvalidRequest) as refused:
        run_robustness(arguments.pop("targets"), arguments.pop("approach"), arguments.pop("scenarios"), **arguments)
    for word in words:
        assert word in str(refused.value)


# --- robust plans beside plain plans, engines -----------------------------------------------------


def test_the_gripper_10_ms_off_is_a_delay_alone_inside_the_studied_range() -> None:
    from tossopt.eval.robustness import SCENARIOS

    rng = np.random.default_rng(0)
    for scenario, delay in (("delay -10 ms", -0.01), ("delay +10 ms", 0.01)):
        assert scenario in SCENARIOS
        perturbation = scenario_perturbation(scenario, rng)
        assert perturbation.opening_delay == delay
        assert dataclasses.replace(perturbation, opening_delay=0.0).is_zero


def test_a_robust_plan_meets_the_plain_plans_perturbation_and_a_late_gripper_moves_it_far_less() -> None:
    from tossopt.eval.robustness import evaluate_robustness

    job = (0, (1.2, 0.0, 0.0), math.radians(-45.0), "iiwa7", "datasheet", ("delay +20 ms", "sensor noise"),
           ("compensated",), 0, (0.0, 0.02))
    plain_late, plain_noisy, robust_late, robust_noisy = evaluate_robustness(job)
    assert [r.release_jitter for r in (plain_late, robust_late)] == [0.0, 0.02]
    assert all(r.planned and r.landed and r.engine == "mujoco" for r in (plain_late, robust_late))
    # The same perturbation for both kinds of plan (the noise's seed too), drawn as for the plain run alone.
    assert plain_noisy.perturbation == robust_noisy.perturbation != "none"
    alone = evaluate_robustness(job[:8])
    assert [(r.perturbation, r.xy_error) for r in alone] == [(r.perturbation, r.xy_error)
                                                            for r in (plain_late, plain_noisy)]
    # The robust plan's landing is first-order insensitive to the release instant, the plain one's is not.
    assert abs(robust_late.release_sensitivity) < 0.05 * abs(plain_late.release_sensitivity)
    assert plain_late.xy_error > 0.03 and robust_late.xy_error < 0.2 * plain_late.xy_error
    assert plain_late.plan_time > 0 and robust_late.plan_time > 0


def test_a_refused_plan_leaves_one_unplanned_record_with_the_planners_reason() -> None:
    from tossopt.eval.robustness import evaluate_robustness

    job = (5, (2.4, 0.0, 0.0), math.radians(-45.0), "iiwa7", "datasheet", ("none", "delay +20 ms"),
           ("compensated", "seed"), 0, (0.02,), ("mujoco",))
    [record] = evaluate_robustness(job)  # robust plans do not reach 2.4 m
    assert not record.planned and record.refusal and record.release_jitter == 0.02
    assert (record.index, record.scenario, record.controller) == (5, "none", "compensated")


def _record(index: int, jitter: float, engine: str, xy: float, planned: bool = True) -> Any:
    from tossopt.eval import RobustRecord

    return RobustRecord(index, [1.2, 0.0, 0.0], 1.2, "delay +20 ms", "delay +20.0 ms", "compensated", planned,
                        landed=planned, xy_error=xy if planned else math.nan, engine=engine, release_jitter=jitter,
                        refusal=None if planned else "too far")


def test_robustness_rows_and_table_keep_engines_and_kinds_of_plan_apart() -> None:
    from tossopt.eval.robustness import planned_by_all, robustness_table, summarize_robustness

    records = [_record(0, 0.0, "mujoco", 0.03), _record(0, 0.0, "drake", 0.04), _record(0, 0.02, "mujoco", 0.003),
               _record(1, 0.0, "mujoco", 0.05), _record(1, 0.02, "mujoco", 0.0, planned=False)]
    rows = {(r.engine, r.release_jitter): r for r in summarize_robustness(records)}
    assert rows[("mujoco", 0.0)].planned == 2
    assert rows[("mujoco", 0.0)].rms_xy_cm == pytest.approx(100 * math.sqrt((0.03**2 + 0.05**2) / 2))
    assert rows[("drake", 0.0)].rms_xy_cm == pytest.approx(4.0)
    assert rows[("mujoco", 0.02)].planned == 1 and rows[("mujoco", 0.02)].rms_xy_cm == pytest.approx(0.3)
    assert planned_by_all(records) == {0}
    paired = {(r.engine, r.release_jitter): r for r in summarize_robustness(records, targets={0})}
    assert paired[("mujoco", 0.0)].rms_xy_cm == pytest.approx(3.0)
    lines = robustness_table(summarize_robustness(records)).splitlines()
    assert lines[0].startswith("| perturbation | plans | engine | planned | compensated: RMS XY [cm]")
    # Plain plans first, MuJoCo before Drake, each line its own plans and engine.
    assert [line.split(" | ")[1:3] for line in lines[2:]] == [["plain", "MuJoCo"], ["plain", "Drake"],
                                                              ["robust ±20 ms", "MuJoCo"]]
    assert repr(rows[("drake", 0.0)]).startswith("RobustRow(plain in drake, delay +20 ms, compensated: 1/1 landed")


@pytest.mark.parametrize(("options", "words"), [
    ({"engines": ("bullet",)}, ["engine must be one of", "'drake'"]),
    ({"engines": ("drake",), "scenarios": ("mass x2", "friction 0.3")}, ["drake cell models none", "'sensor noise'"]),
    ({"engines": "drake"}, ["engines must be a tuple", "('drake',)"]),
    ({"release_jitters": (0.0, 0.5)}, ["release_jitter", "[0, 0.1]"]),
    ({"release_jitters": ()}, ["release_jitters must be a non-empty tuple"]),
])
def test_a_robustness_run_checks_its_engines_and_jitters_before_any_worker_starts(options, words,
                                                                                   monkeypatch) -> None:
    from tossopt.eval import robustness, run_robustness

    monkeypatch.setattr(robustness, "run_pool", lambda *a, **k: pytest.fail("the run started"))
    scenarios = options.pop("scenarios", ("none",))
    with pytest.raises(InvalidRequest) as refused:
        run_robustness(np.array([[1.2, 0.5, 0.0]]), -0.7, scenarios, **options)
    for word in words:
        assert word in str(refused.value)
