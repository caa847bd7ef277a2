"""The plan checks: against independent evaluations, and from many threads at once."""

import contextlib
import math
import sys
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import tossopt
from tossopt import verify
from tossopt.planning.problem import ProblemSettings
from tossopt.validation import parse_approach_angle


@pytest.fixture(scope="module")
def plans():
    targets = [((1.8, 0.6, 0.0), -0.785), ((2.2, -0.4, 0.2), math.radians(-50)), ((1.5, 1.1, -0.2), -0.7),
               ((2.5, 0.2, 0.1), math.radians(-40))]
    return [tossopt.plan(target, angle) for target, angle in targets]


@contextlib.contextmanager
def _often_switching():
    """Threads take turns between almost every two calls (to show a shared workspace if any)."""
    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    try:
        yield
    finally:
        sys.setswitchinterval(interval)


def _verify(plan):
    return verify.verify_plan(plan.robot, plan.trajectory, plan.target, plan.requested_angle, ProblemSettings())


def test_eight_threads_verifying_the_same_plans_get_the_sequential_checks(plans):
    sequential = [_verify(plan).to_dict() for plan in plans]
    with _often_switching(), ThreadPoolExecutor(8) as pool:
        threaded = list(pool.map(lambda plan: _verify(plan).to_dict(), plans * 16))
    assert threaded == sequential * 16


def test_eight_threads_on_a_robot_seen_for_the_first_time_build_its_checks_once():
    """The checks' compiled functions and collision model are built on a robot's first check; eight
    threads asking at once share one of each and agree with a later sequential check."""
    plan = tossopt.plan((1.8, 0.6, 0.0), -0.785)
    robot = plan.robot.__class__(**{k: getattr(plan.robot, k) for k in (
        "name", "model", "full_model", "object_frame", "limits", "ball", "urdf_path", "gripper")})
    request = plan.requested_angle

    def check(_):
        return verify.verify_plan(robot, plan.trajectory, plan.target, request, ProblemSettings()).to_dict()

    with _often_switching(), ThreadPoolExecutor(8) as pool:
        threaded = list(pool.map(check, range(8)))
    assert threaded == [check(0)] * 8
    assert verify._exit_gaps(robot) is verify._exit_gaps(robot)


def test_the_checks_torque_peak_is_pinocchios_over_the_1_ms_samples(plans):
    for plan in plans:
        q, dq, ddq, _ = plan.trajectory.sample(plan.trajectory.times(verify.CHECK_STEP))
        worst = np.max(np.abs(plan.robot.torques(q, dq, ddq)) / plan.robot.limits.effort)
        assert _verify(plan).max_torque_ratio == pytest.approx(worst, rel=1e-12)
        heights = [plan.robot.object_placement(qk).translation[2] for qk in q]
        assert _verify(plan).min_ball_height == pytest.approx(min(heights), abs=1e-12)


def test_the_speed_check_is_the_whole_motions_peak_and_a_1_ms_sampling_stays_below_it(plans):
    for plan in plans:
        checks = _verify(plan)
        _, dq, _, _ = plan.trajectory.sample(plan.trajectory.times(1e-4))
        sampled = np.max(np.abs(dq) / plan.robot.limits.velocity)
        assert sampled <= checks.max_speed_ratio * (1 + 1e-12)
        assert sampled == pytest.approx(checks.max_speed_ratio, rel=1e-4)


def test_a_plan_for_another_target_fails_the_landing_check(plans):
    plan = plans[0]
    with pytest.raises(tossopt.PlanCheckFailed, match="misses the target"):
        verify.verify_plan(plan.robot, plan.trajectory, plan.target + np.array([0.05, 0.0, 0.0]),
                           parse_approach_angle(None), ProblemSettings())


def test_the_exit_gap_is_the_smallest_over_its_samples_and_sees_a_ball_thrown_into_a_finger(plans):
    plan = plans[0]
    robot, trajectory = plan.robot, plan.trajectory
    margin = verify.release_exit_margin(robot, trajectory, plan.release.position, plan.release.velocity)
    assert margin == plan.checks.release_exit_margin >= 0
    sideways = robot.object_placement(plan.release.q).rotation[:, 0] * 2.0  # along the fingers' closing axis
    assert verify.release_exit_margin(robot, trajectory, plan.release.position, sideways) < 0
