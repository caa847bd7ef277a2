"""The motion's safety check: strikes, the base plane and self-collisions caught, certified between samples."""

import sys
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pinocchio as pin
import pytest

import tossopt
from tossopt.checks import BALL_MARGIN, SELF_MARGIN
from tossopt.trajectory import ThrowTrajectory

HOME = np.zeros(7)
FOLDED = np.array([0.0, 1.0, 0.0, -2.0, 0.0, 1.5, 0.0])  # the hand folded back onto the base
HAND_DOWN = np.array([0.0, 1.57, 0.0, -1.0, 0.0, 0.0, 0.0])  # arm out level, the hand pointing at the floor


@pytest.fixture(scope="module")
def typical_plan():
    return tossopt.plan((1.8, 0.6, 0.0), -0.785)


def stroke(robot, q_pre, q_post):
    return ThrowTrajectory.build(q_pre, q_post, 0.6, 0.5, robot.limits)


def test_a_ball_thrown_straight_at_the_arm_is_caught(checker, robot, typical_plan):
    trajectory = typical_plan.trajectory
    position = typical_plan.release.position
    q_rel = trajectory.at(trajectory.release_time)[0]
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q_rel)
    elbow = data.oMf[robot.model.getFrameId("iiwa_link_4")].translation
    velocity = 6.0 * (elbow - position) / np.linalg.norm(elbow - position)
    report = checker.check(trajectory, position, velocity)
    assert not report.safe  # refused: the gap could not be certified above the margin
    assert report.ball_distance < 4 * BALL_MARGIN
    with pytest.raises(tossopt.PlanCheckFailed, match="released ball comes within .* of iiwa_link"):
        report.raise_if_unsafe()


def test_a_hand_driven_below_the_base_plane_is_caught(checker, robot):
    assert checker.floor_height(HAND_DOWN)[0] < 0
    report = checker.check(stroke(robot, HOME, HAND_DOWN), np.array([2.0, 0, 2.0]), np.array([1.0, 0, 0]))
    assert report.floor_height < 0
    with pytest.raises(tossopt.PlanCheckFailed, match="of the base plane z = 0"):
        report.raise_if_unsafe()


def test_a_stroke_through_a_self_collision_is_caught(checker, robot):
    q_pre = FOLDED.copy()
    q_pre[1] = -0.5
    report = checker.check(stroke(robot, q_pre, FOLDED), np.array([2.0, 0, 2.0]), np.array([1.0, 0, 0]))
    assert not report.safe
    assert "iiwa_link_0" in report.self_pair
    with pytest.raises(tossopt.PlanCheckFailed, match="iiwa_link_0 and"):
        report.raise_if_unsafe()


def test_a_safe_verdict_holds_between_the_samples(checker, typical_plan):
    """Dense 1 ms resampling never finds what the sparse certified check let through."""
    trajectory = typical_plan.trajectory
    report = checker.check(trajectory, typical_plan.release.position, typical_plan.release.velocity)
    q = trajectory.sample(trajectory.times(1e-3))[0]
    dense = min(checker.self_distance(qk)[0] for qk in q)
    floor = min(checker.floor_height(qk)[0] for qk in q)
    assert report.safe and dense > SELF_MARGIN and floor > 0
    assert report.samples < q.shape[0] / 5


def test_many_threads_check_at_once_as_one_does(checker, robot, typical_plan):
    """Eight threads checking throws at once get the reports one thread gets: each thread has its
    own Pinocchio and coal workspaces."""
    rng = np.random.default_rng(7)
    throws = [(typical_plan.trajectory, typical_plan.release.position, typical_plan.release.velocity)]
    for _ in range(5):
        q_pre = rng.uniform(robot.limits.position_lower, robot.limits.position_upper) * 0.7
        q_post = np.clip(q_pre + rng.normal(0.0, 0.8, 7), robot.limits.position_lower, robot.limits.position_upper)
        trajectory = ThrowTrajectory.build(q_pre, q_post, 0.5, rng.uniform(0.4, 1.5), robot.limits)
        throws.append((trajectory, *robot.object_state(*trajectory.release_state())))
    alone = [checker.check(*throw) for throw in throws]
    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)  # threads take turns between almost every two calls
    try:
        with ThreadPoolExecutor(8) as pool:
            together = list(pool.map(lambda throw: checker.check(*throw), throws * 8))
    finally:
        sys.setswitchinterval(interval)
    assert [repr(r) for r in together] == [repr(r) for r in alone * 8]  # repr: NaN equals itself
    assert {report.safe for report in alone} == {True, False}  # safe and unsafe throws both
