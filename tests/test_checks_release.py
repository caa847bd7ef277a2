"""The clean-release check: the ball's gaps to the opening hand after release."""

import numpy as np
import pytest

import tossopt
from tossopt.checks import check_release_exit, check_release_state, release_exit_margin


@pytest.fixture(scope="module")
def plan():
    return tossopt.plan((1.8, 0.6, 0.0), -0.785)


def test_the_exit_gap_is_the_smallest_over_its_samples_and_sees_a_ball_thrown_into_a_finger(plan):
    robot, trajectory = plan.robot, plan.trajectory
    margin = release_exit_margin(robot, trajectory, plan.release.position, plan.release.velocity)
    assert margin == plan.checks.release_exit_margin >= 0
    sideways = robot.object_placement(plan.release.q).rotation[:, 0] * 2.0  # along the fingers' closing axis
    assert release_exit_margin(robot, trajectory, plan.release.position, sideways) < 0


def test_the_release_state_read_off_ruckig_is_the_planned_one(plan):
    q, dq, error = check_release_state(plan.trajectory)
    assert error == plan.checks.release_state_error < 1e-7
    np.testing.assert_allclose(q, plan.release.q, atol=1e-12)
    np.testing.assert_allclose(dq, plan.release.dq, atol=1e-12)


def test_a_ball_thrown_into_a_finger_fails_the_exit_check_and_says_by_how_much(plan):
    sideways = plan.robot.object_placement(plan.release.q).rotation[:, 0] * 2.0
    with pytest.raises(tossopt.PlanCheckFailed, match=r"within 0\.3 mm of a finger or the palm \(short by"):
        check_release_exit(plan.robot, plan.trajectory, plan.release.position, sideways)
