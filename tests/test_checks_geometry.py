"""The collision model's distances: hand-computed primitives, coal's own, the one-joint sweeps."""

import math

import coal
import numpy as np
import pinocchio as pin
import pytest

HOME = np.zeros(7)
FOLDED = np.array([0.0, 1.0, 0.0, -2.0, 0.0, 1.5, 0.0])  # the hand folded back onto the base


def test_the_arm_folded_back_on_itself_is_a_self_collision(checker):
    distance, pair = checker.self_distance(FOLDED)
    assert distance < -0.02
    assert "iiwa_link_0" in pair


def test_the_home_pose_is_clear_of_itself_and_the_floor(checker):
    distance, _ = checker.self_distance(HOME)
    assert distance > 0.05
    assert checker.floor_height(HOME)[0] > 0.3


def test_pairs_moved_by_one_joint_depend_on_that_joint_alone(checker, robot):
    """The twist joints turn link cylinders about their own axes: other joints leave such a pair's distance."""
    rng = np.random.default_rng(5)
    data = pin.GeometryData(checker.geometry)
    lo, hi = robot.limits.position_lower, robot.limits.position_upper
    swept = checker.tables
    assert [checker.pair_name(t.pair) for t in swept] == [("iiwa_link_5", "iiwa_link_7")]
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
