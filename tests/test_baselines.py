"""Tests of the seed's planner rebuilt as a baseline (tossopt.baselines.seed)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tossopt.ballistics import GRAVITY, position
from tossopt.baselines import SeedPlan, seed_cost, seed_plan, seed_stroke
from tossopt.baselines.seed import AWAY_PENALTY
from tossopt.errors import InvalidRequest
from tossopt.robot import load_robot

NEAR = np.array([-2.0, 2.0, 0.0])


@pytest.fixture(scope="module")
def robot():
    return load_robot("iiwa7", "seed")


@pytest.fixture(scope="module")
def near_plan(robot) -> SeedPlan:
    return seed_plan(NEAR, robot=robot)


def test_the_optimiser_matches_height_and_angle_for_a_near_target(near_plan):
    assert near_plan.cost < 1e-3
    assert near_plan.reached_target


def test_the_release_state_recomputed_by_pinocchio_lands_within_two_centimetres(robot, near_plan):
    # Independent truth: Pinocchio's kinematics of the stroke, then closed-form projectile motion.
    p0, v0 = robot.object_state(near_plan.release_q, near_plan.release_dq)
    np.testing.assert_allclose(p0, near_plan.release_position, atol=1e-12)
    disc = v0[2] ** 2 + 2 * GRAVITY * (p0[2] - NEAR[2])
    flight = (v0[2] + math.sqrt(disc)) / GRAVITY
    landing = position(p0, v0, flight)
    assert np.linalg.norm(landing - NEAR) < 0.02
    np.testing.assert_allclose(near_plan.predicted_landing, landing, atol=1e-9)
    vz = v0[2] - GRAVITY * flight
    angle = math.atan2(vz, math.hypot(v0[0], v0[1]))
    assert angle <= math.radians(-45.0) + 1e-3
    assert near_plan.approach_angle == pytest.approx(angle, abs=1e-9)


def test_the_predicted_height_change_is_the_true_height_at_the_targets_distance(robot, near_plan):
    # Eq. 19 evaluated at the eq. 18 time equals the projectile's height there (eqs. 1-2).
    p0, v0 = near_plan.release_position, near_plan.release_velocity
    t_land = math.hypot(*(NEAR[:2] - p0[:2])) / math.hypot(v0[0], v0[1])
    height_change = position(p0, v0, t_land)[2] - p0[2]
    assert NEAR[2] - p0[2] == pytest.approx(height_change, abs=1e-3)


def test_the_same_seed_gives_the_same_plan_twice(robot, near_plan):
    again = seed_plan(NEAR, robot=robot)
    assert again.tau == near_plan.tau
    assert again.lam == near_plan.lam
    assert again.evaluations == near_plan.evaluations


def test_a_release_velocity_pointing_away_from_the_target_costs_a_thousand(robot):
    heading, q_pre, q_post = seed_stroke(NEAR)
    # Late in the stroke the ball is thrown back over the arm (the velocity turns past vertical).
    p0, v0 = robot.object_state(q_pre + 0.9 * (q_post - q_pre), (q_post - q_pre) / 0.5)
    assert np.dot(v0[:2], NEAR[:2] - p0[:2]) < 0
    assert seed_cost(np.array([0.5, 0.9]), robot, NEAR, q_pre, q_post) == AWAY_PENALTY


def test_a_working_throw_gets_the_slowest_throw_bonus_of_tau_squared(robot, near_plan):
    x = np.array([near_plan.tau, near_plan.lam])
    args = (robot, NEAR, near_plan.q_pre, near_plan.q_post)
    plain = seed_cost(x, *args, slowest_bonus=False)
    assert plain < 1e-6
    assert seed_cost(x, *args) == pytest.approx(plain - near_plan.tau**2, abs=1e-15)
    assert near_plan.objective == pytest.approx(plain - near_plan.tau**2, abs=1e-15)


def test_the_stroke_keeps_a2_a3_a5_a7_at_zero_and_a1_at_heading_minus_pi(near_plan):
    assert near_plan.heading == pytest.approx(math.atan2(2.0, -2.0))
    expected_a1 = near_plan.heading - math.pi
    q, dq = near_plan.velocity_step(np.linspace(-0.1, near_plan.tau + 0.1, 50))
    np.testing.assert_allclose(q[:, [1, 2, 4, 6]], 0.0, atol=0)
    np.testing.assert_allclose(q[:, 0], expected_a1, atol=1e-15)
    np.testing.assert_allclose(dq[:, [0, 1, 2, 4, 6]], 0.0, atol=0)
    np.testing.assert_allclose(near_plan.q_pre[[3, 5]], [1.9, -1.9])
    np.testing.assert_allclose(near_plan.q_post[[3, 5]], [0.4, -0.4])


def test_the_release_lies_on_the_commanded_stroke_at_lambda_tau(near_plan):
    q, dq = near_plan.velocity_step(near_plan.lam * near_plan.tau)
    np.testing.assert_allclose(q, near_plan.release_q, atol=1e-12)
    np.testing.assert_allclose(dq, near_plan.release_dq, atol=1e-12)
    q_before, dq_before = near_plan.velocity_step(-1.0)
    q_after, dq_after = near_plan.velocity_step(near_plan.tau + 1.0)
    np.testing.assert_allclose(q_before, near_plan.q_pre)
    np.testing.assert_allclose(q_after, near_plan.q_post)
    assert not dq_before.any() and not dq_after.any()


@pytest.mark.parametrize("target, a1", [((1.0, 0.0, 0.0), math.pi), ((0.0, -1.0, 0.0), math.pi / 2)])
def test_a1_is_wrapped_into_minus_pi_to_pi(target, a1):
    _, q_pre, q_post = seed_stroke(np.array(target))
    assert q_pre[0] == pytest.approx(a1) and q_post[0] == pytest.approx(a1)


def test_the_evaluation_count_is_in_the_range_the_seed_observed(near_plan):
    # The seed's rerun took 1,212-1,950 evaluations; allow the same order of magnitude.
    assert 200 <= near_plan.evaluations <= 5000


def test_the_speed_ratio_is_reported_against_the_given_robots_limits(robot, near_plan):
    datasheet = load_robot("iiwa7", "datasheet")
    ratio = np.max(np.abs(near_plan.release_dq) / datasheet.limits.velocity)
    plan = seed_plan(NEAR, robot=datasheet)
    # The limits do not change the seed's optimisation, only the report.
    assert plan.tau == near_plan.tau
    assert plan.max_speed_ratio == pytest.approx(ratio)
    assert plan.within_limits == (ratio <= 1.0)
    assert near_plan.max_speed_ratio == pytest.approx(
        np.max(np.abs(near_plan.release_dq) / robot.limits.velocity)
    )


def test_a_plan_survives_a_save_and_load(tmp_path, near_plan):
    path = tmp_path / "plan.json"
    near_plan.save(path)
    loaded = SeedPlan.load(path)
    assert loaded.tau == near_plan.tau
    np.testing.assert_array_equal(loaded.release_q, near_plan.release_q)
    assert not loaded.release_q.flags.writeable


@pytest.mark.parametrize("target", [(0.0, 0.0, 1.0), (1.0, np.nan, 0.0), (1.0, 2.0)])
def test_a_malformed_target_is_refused(target):
    with pytest.raises(InvalidRequest):
        seed_stroke(np.array(target, dtype=float))


def test_the_cost_is_eq_15_in_metres_and_radians_from_the_projectile_path(robot):
    # Independent truth: fly the ball (eqs. 1-2) for the eq. 18 time and measure height and angle.
    _, q_pre, q_post = seed_stroke(NEAR)
    rng = np.random.default_rng(7)
    checked = 0
    for tau, lam in zip(rng.uniform(0.05, 3.0, 40), rng.uniform(0.1, 0.9, 40), strict=True):
        stroke = q_post - q_pre
        p0, v0 = robot.object_state(q_pre + lam * stroke, stroke / tau)
        if np.dot(v0[:2], NEAR[:2] - p0[:2]) < 0:
            continue
        t_land = math.hypot(*(NEAR[:2] - p0[:2])) / math.hypot(v0[0], v0[1])
        dz_hat = position(p0, v0, t_land)[2] - p0[2]
        angle = math.atan2(v0[2] - GRAVITY * t_land, math.hypot(v0[0], v0[1]))
        expected = (NEAR[2] - p0[2] - dz_hat) ** 2 + max(angle + math.pi / 4, 0.0) ** 2
        got = seed_cost(np.array([tau, lam]), robot, NEAR, q_pre, q_post, slowest_bonus=False)
        assert got == pytest.approx(expected, rel=1e-9, abs=1e-12)
        checked += 1
    assert checked >= 10
