import math
import sys
from concurrent.futures import ThreadPoolExecutor

import coal
import numpy as np
import pinocchio as pin
import pytest

import tossopt
from tossopt import verify
from tossopt.collision import (
    BALL_MARGIN,
    GRIPPER_EXIT_WINDOW,
    SELF_MARGIN,
    check_motion,
    moving_joints,
    safety_checker,
)
from tossopt.robot import load_robot
from tossopt.trajectory import ThrowTrajectory

HOME = np.zeros(7)
FOLDED = np.array([0.0, 1.0, 0.0, -2.0, 0.0, 1.5, 0.0])  # the hand folded back onto the base
HAND_DOWN = np.array([0.0, 1.57, 0.0, -1.0, 0.0, 0.0, 0.0])  # arm out level, the hand pointing at the floor


@pytest.fixture(scope="module")
def robot():
    return load_robot("iiwa7")


@pytest.fixture(scope="module")
def checker(robot):
    return safety_checker(robot)


@pytest.fixture(scope="module")
def typical_plan():
    return tossopt.plan((1.8, 0.6, 0.0), -0.785)


def stroke(robot, q_pre, q_post):
    return ThrowTrajectory.build(q_pre, q_post, 0.6, 0.5, robot.limits)


def test_the_arm_folded_back_on_itself_is_a_self_collision(checker):
    distance, pair = checker.self_distance(FOLDED)
    assert distance < -0.02
    assert "iiwa_link_0" in pair


def test_the_home_pose_is_clear_of_itself_and_the_floor(checker):
    distance, _ = checker.self_distance(HOME)
    assert distance > 0.05
    assert checker.floor_height(HOME)[0] > 0.3


def test_exclusions_are_rigid_bodies_and_parent_child_links_only(checker):
    rigid = [e for e in checker.excluded if e.endswith("one rigid body")]
    joined = [e for e in checker.excluded if e.endswith("touching at their joint")]
    assert len(rigid) + len(joined) == len(checker.excluded)
    # Link 7, the palm, two closed fingers and the grasped ball: C(5, 2) pairs on one body; and
    # link 6's shell with its A6 housing sphere.
    assert len(rigid) == 10 + 1
    # A1..A7 parent/child cylinders (link 6's sphere adds link 5–link 6 once more), and link 6's
    # shell and sphere each with the five objects on link 7.
    assert len(joined) == 6 + 1 + 2 * 5
    assert all("iiwa_link_6" in e for e in joined if "wsg" in e or "ball" in e)


def test_pairs_moved_by_one_joint_depend_on_that_joint_alone(checker, robot):
    """The twist joints turn link cylinders about their own axes: other joints leave such a pair's distance."""
    rng = np.random.default_rng(5)
    data = pin.GeometryData(checker.geometry)
    lo, hi = robot.limits.position_lower, robot.limits.position_upper
    swept = checker.tables
    assert [checker._pair_name(t.pair) for t in swept] == [("iiwa_link_5", "iiwa_link_7")]
    # Link 6's sphere adds one pair about A6; the grasped ball sits on A7's axis, so A6 alone
    # moves it against links 4 and 5.
    assert len(checker.never_close) == 11
    for table in swept:
        for _ in range(20):
            q = rng.uniform(lo, hi)
            pin.updateGeometryPlacements(checker.model, checker.model.createData(), checker.geometry, data, q)
            d = pin.computeDistance(checker.geometry, data, table.pair).min_distance
            assert d == pytest.approx(np.interp(q[table.joint - 1], table.angles, table.distances), abs=2e-3)


def test_the_wrist_pair_meets_only_near_the_ends_of_a6(checker):
    (table,) = checker.tables
    worst = max(abs(a) for cell in table.unsafe for a in cell)
    closest_safe = min(min(abs(a), abs(b)) for a, b in table.unsafe)
    assert math.degrees(worst) == pytest.approx(120, abs=0.1)
    # The link-5 shell stops short of the A6 axis (the A6 fork): the wrist clears to about ±118°.
    assert 115 < math.degrees(closest_safe) < 120


def test_distances_agree_with_hand_computed_primitives(checker):
    # Home pose: base cylinder top at 0.1575 m; link 4's cylinder starts at A4, 0.1575 + 0.183 + 0.184 +
    # 0.2155 m, on the same axis: the gap between the two discs.
    data = pin.GeometryData(checker.geometry)
    names = [(checker.names[p.first], checker.names[p.second]) for p in checker.geometry.collisionPairs]
    pin.updateGeometryPlacements(checker.model, checker.model.createData(), checker.geometry, data, HOME)
    k = names.index(("iiwa_link_0", "iiwa_link_4"))
    assert pin.computeDistance(checker.geometry, data, k).min_distance == pytest.approx(0.7400 - 0.1575, abs=1e-9)
    # The palm box's lowest face: A7 at 1.2205 m, 0.114 m to the palm centre, half depth 0.036 m.
    height, link = checker.floor_height(HOME)
    assert link == "iiwa_link_2"  # link 2 starts lowest, at A2
    assert height == pytest.approx(0.1575 + 0.183, abs=1e-9)
    # A ball 0.3 m beside link 3's axis at mid-height: 0.3 − radius 0.065 − ball radius 0.04.
    gap, link = checker.ball_distance(HOME, np.array([0.3, 0.0, 0.5235 + 0.10775]))
    assert link == "iiwa_link_3"
    assert gap == pytest.approx(0.3 - 0.065 - 0.04, abs=1e-9)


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


def test_a_typical_plan_is_safe(typical_plan):
    report = check_motion(typical_plan.robot, typical_plan.trajectory, typical_plan.release.position,
                          typical_plan.release.velocity)
    assert report.safe, report.problems
    report.raise_if_unsafe()
    assert report.self_distance > SELF_MARGIN and report.floor_height > 0 and report.ball_distance > BALL_MARGIN


def test_a_safe_verdict_holds_between_the_samples(checker, typical_plan):
    """Dense 1 ms resampling never finds what the sparse certified check let through."""
    trajectory = typical_plan.trajectory
    report = checker.check(trajectory, typical_plan.release.position, typical_plan.release.velocity)
    q = trajectory.sample(trajectory.times(1e-3))[0]
    dense = min(checker.self_distance(qk)[0] for qk in q)
    floor = min(checker.floor_height(qk)[0] for qk in q)
    assert report.safe and dense > SELF_MARGIN and floor > 0
    assert report.samples < q.shape[0] / 5


def test_the_hand_is_left_to_the_exit_check_exactly_as_long_as_it_looks(checker):
    assert GRIPPER_EXIT_WINDOW == verify.EXIT_WINDOW


def test_joints_left_out_of_a_pair_do_not_change_its_distance(checker, robot):
    """Every joint that :func:`moving_joints` leaves out of a self pair (a twist turning a cylinder
    or a sphere in place) leaves coal's distance of the pair where it was, and a joint it keeps
    moves it somewhere in the range."""
    rng = np.random.default_rng(6)
    geometry, model = checker.geometry, checker.model
    data, geometry_data = model.createData(), pin.GeometryData(geometry)
    lo, hi = robot.limits.position_lower, robot.limits.position_upper

    def distance(q, k):
        pin.updateGeometryPlacements(model, data, geometry, geometry_data, q)
        return pin.computeDistance(geometry, geometry_data, k).min_distance

    left_out = kept = 0
    for k in list(checker.self_groups[0].pairs) + [t.pair for t in checker.tables]:
        pair = geometry.collisionPairs[k]
        first, second = geometry.geometryObjects[pair.first], geometry.geometryObjects[pair.second]
        proximal, distal = sorted((first, second), key=lambda g: g.parentJoint)
        moving = set(moving_joints(model, proximal, distal))
        between = {j for j in range(proximal.parentJoint + 1, distal.parentJoint + 1)}
        for _ in range(3):
            q = rng.uniform(lo, hi)
            for joint in between:
                turned = q.copy()
                turned[joint - 1] = rng.uniform(lo[joint - 1], hi[joint - 1])
                change = abs(distance(turned, k) - distance(q, k))
                if joint in moving:
                    kept += change > 1e-4
                else:  # to coal's own precision (its GJK between two cylinders: microns)
                    left_out += 1
                    assert change < 1e-5, (checker._pair_name(k), joint)
    assert left_out > 20 and kept > 20


def test_ball_gaps_are_coals_sphere_distances_at_random_poses(checker, robot):
    """The ball check's gap (the free ball placed in the robot's coal workspace) equals coal's own
    distance between a sphere and each link's shape, placed from Pinocchio's frame placements."""
    rng = np.random.default_rng(5)
    model, geometry = checker.model, checker.geometry
    data = model.createData()
    sphere, request = coal.Sphere(robot.ball.radius), coal.DistanceRequest()
    for _ in range(30):
        q = rng.uniform(robot.limits.position_lower, robot.limits.position_upper)
        position = rng.uniform([-1.0, -1.0, 0.0], [1.0, 1.0, 1.5])
        gap, link = checker.ball_distance(q, position)
        pin.forwardKinematics(model, data, q)
        expected = []
        for k in checker.ball_all.pairs:
            pair = geometry.collisionPairs[k]
            shape_of = geometry.geometryObjects[pair.first if pair.second == checker.ball else pair.second]
            placement = data.oMi[shape_of.parentJoint] * shape_of.placement
            result = coal.DistanceResult()
            coal.distance(shape_of.geometry, coal.Transform3s(placement.rotation, placement.translation), sphere,
                          coal.Transform3s(np.eye(3), position), request, result)
            expected.append((result.min_distance, checker.names[pair.first]))
        assert gap == pytest.approx(min(expected)[0], abs=1e-9)
        assert link == min(expected)[1]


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
