"""The limit and torque checks: Ruckig's whole-motion peaks and pinocchio.rnea over the 1 ms samples."""

import math
from dataclasses import replace

import numpy as np
import pytest

import tossopt
from tossopt.checks import (
    CHECK_STEP,
    check_joint_limits,
    check_torques,
    line_samples,
    pinocchio_torque_ratio,
    verify_plan,
)
from tossopt.planning.settings import ProblemSettings
from tossopt.trajectory import ThrowTrajectory


@pytest.fixture(scope="module")
def plans():
    targets = [((1.8, 0.6, 0.0), -0.785), ((2.2, -0.4, 0.2), math.radians(-50)), ((1.5, 1.1, -0.2), -0.7),
               ((2.5, 0.2, 0.1), math.radians(-40))]
    return [tossopt.plan(target, angle) for target, angle in targets]


def _verify(plan):
    return verify_plan(plan.robot, plan.trajectory, plan.target, plan.requested_angle, ProblemSettings())


def test_the_checks_torque_peak_is_pinocchios_over_the_1_ms_samples(plans):
    for plan in plans:
        q, dq, ddq, _ = plan.trajectory.sample(plan.trajectory.times(CHECK_STEP))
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


def test_a_stroke_too_fast_for_the_arm_fails_the_limit_check_naming_the_joints():
    robot = tossopt.load_robot("iiwa7")
    q_pre = np.zeros(robot.nq)
    q_post = q_pre.copy()
    q_post[0] = 1.5
    trajectory = ThrowTrajectory.build(q_pre, q_post, 0.6, 0.5, robot.limits)  # A1 at 3 rad/s at release
    with pytest.raises(tossopt.PlanCheckFailed, match=r"limits exceeded along the trajectory: .*velocity of A1"):
        check_joint_limits(trajectory, robot.limits)


def test_torques_beyond_the_effort_limits_fail_the_torque_check_naming_a_joint(plans):
    plan = plans[0]
    weak = replace(plan.robot, limits=replace(plan.robot.limits, effort=plan.robot.limits.effort * 0.01))
    samples = line_samples(weak, plan.trajectory)
    with pytest.raises(tossopt.PlanCheckFailed, match=r"torque of A\d exceeds its limit"):
        check_torques(weak, plan.trajectory, samples)
    strong = check_torques(plan.robot, plan.trajectory, line_samples(plan.robot, plan.trajectory))
    assert pinocchio_torque_ratio(weak, plan.trajectory, samples) == pytest.approx(100 * strong, rel=1e-9)
