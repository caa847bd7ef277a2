"""Throws robust to the release instant: the landing's sensitivity to it, held at zero, checked
independently (Pinocchio, the closed-form crossing) and in MuJoCo physics."""

import math

import numpy as np
import pytest

import tossopt
from tossopt.ballistics import descending_crossing
from tossopt.checks import JITTER_TOLERANCE, release_timing
from tossopt.planning.planner import get_planner
from tossopt.sim.perturb import Perturbation

TARGET, ANGLE = (1.0, 0.5, 0.2), math.radians(-50.0)


@pytest.fixture(scope="module")
def plans():
    return tossopt.plan(TARGET, ANGLE), tossopt.plan(TARGET, ANGLE, release_jitter=0.02)


def _landing(plan, t):
    """The landing point of a ball leaving the hand at time ``t``, from Pinocchio's kinematics."""
    q, dq, _ = plan.trajectory.at(t)
    crossing = descending_crossing(*plan.robot.object_state(q, dq), plan.target[2])
    assert crossing is not None
    return crossing.position


def test_a_robust_plan_lands_where_it_lands_whenever_the_ball_leaves(plans):
    plain, robust = plans
    t_p, t_r = plain.trajectory.release_time, robust.trajectory.release_time
    for plan, t in ((plain, t_p), (robust, t_r)):
        assert np.linalg.norm(_landing(plan, t) - plan.target) < 1e-3
    step = 1e-3  # a millisecond either way
    plain_speed = np.linalg.norm(_landing(plain, t_p + step) - _landing(plain, t_p - step)) / (2 * step)
    robust_speed = np.linalg.norm(_landing(robust, t_r + step) - _landing(robust, t_r - step)) / (2 * step)
    assert plain_speed > 1.0  # more than a millimetre per millisecond of release error
    assert robust_speed < 0.01 * plain_speed
    assert robust.checks.release_sensitivity < 0.01 * plain_speed  # (its own 0.1 ms step)
    assert plain.checks.release_sensitivity == pytest.approx(plain_speed, rel=0.01)
    # Over the whole window the landing stays within the tolerance (the checks' figure, re-measured).
    shifts = [np.linalg.norm(_landing(robust, t_r + d)[:2] - _landing(robust, t_r)[:2])
              for d in np.linspace(-0.02, 0.02, 9)]
    assert max(shifts) <= JITTER_TOLERANCE
    assert robust.checks.jitter_shift == pytest.approx(release_timing(robust.robot, robust.trajectory,
                                                                      TARGET[2], 0.02).worst_shift)
    assert robust.checks.release_jitter == 0.02 and plain.checks.release_jitter == 0.0


def test_the_robust_throw_accelerates_through_the_release_within_the_limits(plans):
    _, robust = plans
    t = robust.trajectory.release_time
    _, dq, ddq = robust.trajectory.at(t)
    assert np.linalg.norm(ddq) > 0.1  # the push: the path accelerates at release
    # The joint acceleration at release is along the stroke (the straight line), ``push · dq``.
    direction = robust.trajectory.stroke / np.linalg.norm(robust.trajectory.stroke)
    assert np.linalg.norm(ddq - (ddq @ direction) * direction) < 1e-9 * max(1.0, np.linalg.norm(ddq))
    assert robust.checks.max_speed_ratio <= 1 + 1e-9 and robust.checks.max_acceleration_ratio <= 1 + 1e-9


@pytest.mark.parametrize("delay", [-0.02, 0.02])
def test_in_physics_a_robust_plan_bears_a_late_or_early_gripper(plans, delay):
    plain, robust = plans
    perturbation = Perturbation(opening_delay=delay)
    plain_miss = tossopt.simulate(plain, perturbation=perturbation).xy_error
    robust_miss = tossopt.simulate(robust, perturbation=perturbation).xy_error
    assert plain_miss > 0.03
    assert robust_miss < 0.015


def test_release_jitter_is_checked_and_picks_the_robust_planner():
    with pytest.raises(tossopt.InvalidRequest, match="release_jitter"):
        tossopt.plan(TARGET, ANGLE, release_jitter=-0.01)
    with pytest.raises(tossopt.InvalidRequest, match="release_jitter"):
        tossopt.plan(TARGET, ANGLE, release_jitter=float("nan"))
    plain, robust = get_planner(), get_planner(robust=True)
    assert plain.variant(True) is robust and robust.variant(False) is plain
    assert robust.problem.size == plain.problem.size + 1 and "release_timing" in robust.problem.groups


def test_a_saved_robust_plan_replays_as_a_robust_plan(plans, tmp_path):
    _, robust = plans
    path = tmp_path / "robust.json"
    robust.save(path)
    again = tossopt.load_plan(path)
    assert again.checks.release_jitter == robust.checks.release_jitter
    np.testing.assert_allclose(again.solution, robust.solution, atol=1e-9)


def test_the_table_s_robust_release_keeps_the_ball_velocity_and_stills_the_landing():
    from tossopt.planning import timing

    planner = get_planner(robust=True)
    table = planner.table
    rows = np.arange(0, len(table), 7)
    rng = np.random.default_rng(3)
    heading = rng.uniform(-math.pi, math.pi, rows.size)
    speed, elevation = rng.uniform(2.0, 5.0, rows.size), rng.uniform(0.2, 0.9, rows.size)
    velocity = speed[:, None] * np.stack([np.cos(elevation) * np.cos(heading), np.cos(elevation) * np.sin(heading),
                                          np.sin(elevation)], axis=1)
    flight = rng.uniform(0.4, 1.0, rows.size)
    gentlest = np.einsum("mj,mjn->mn", velocity, table.pinv_t[rows])
    limits = planner.robot.limits
    ratios, acceleration, push, _ = timing.robust_release(
        velocity, gentlest, flight, table.jacobian[rows], table.pinv_t[rows], table.hessians[rows], limits)
    dq = ratios * limits.velocity
    assert np.allclose(np.einsum("mij,mj->mi", table.jacobian[rows], dq), velocity, atol=1e-6)  # the same ball
    centripetal = np.einsum("mn,minj,mj->mi", dq, table.hessians[rows], dq)
    assert np.allclose(acceleration, centripetal + push[:, None] * velocity)
    # Where the hand's sideways acceleration could be zeroed, the landing does not move with the release instant.
    across = np.stack([-velocity[:, 1], velocity[:, 0], np.zeros(rows.size)], axis=1)
    across /= np.linalg.norm(across, axis=1, keepdims=True)
    still = np.abs(np.sum(across * acceleration, axis=1)) < 1e-6
    assert still.sum() >= 10
    rate = timing.landing_rate(velocity[still], acceleration[still], flight[still])
    assert np.max(rate) < 1e-6
