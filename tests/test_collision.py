import math
import time

import coal
import numpy as np
import pinocchio as pin
import pytest

import tossopt
from tossopt import collision, verify
from tossopt.collision import (
    BALL_MARGIN,
    GRIPPER_EXIT_WINDOW,
    SELF_MARGIN,
    check_motion,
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
    assert len(checker.never_close) == 9  # link 6's sphere adds one pair about A6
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


def test_the_check_is_fast(checker, typical_plan):
    args = (typical_plan.trajectory, typical_plan.release.position, typical_plan.release.velocity)
    checker.check(*args)
    runs = []
    for _ in range(20):
        start = time.perf_counter()
        checker.check(*args)
        runs.append(time.perf_counter() - start)
    assert np.median(runs) < 3e-3


def test_closed_form_floor_heights_are_coal_distances_to_the_base_plane(checker, robot):
    """The floor check's closed-form heights equal coal's distance of each link to z = 0 above it
    (and are not positive where coal finds the link through the plane)."""
    heights_of = checker._floor_heights
    assert heights_of is not None
    floor = checker.geometry.getGeometryId("floor")
    pair_of = {({cp.first, cp.second} - {floor}).pop(): k for k, cp in enumerate(checker.geometry.collisionPairs)
               if floor in (cp.first, cp.second)}
    rng = np.random.default_rng(3)
    data = checker.floor_group.data
    above = 0
    for _ in range(60):
        q = rng.uniform(robot.limits.position_lower, robot.limits.position_upper)
        heights_of.share(np.zeros(7), q)
        heights = heights_of.values(1.0).copy()
        pin.updateGeometryPlacements(checker.model, checker.data, checker.geometry, data, q)
        for height, geometry in zip(heights, checker.floor_geometries):
            distance = pin.computeDistance(checker.geometry, data, pair_of[geometry]).min_distance
            if distance > 0:
                above += 1
                assert height == pytest.approx(distance, abs=1e-9)
            else:
                assert height <= 1e-12
    assert above > 100


def test_closed_form_self_bounds_never_exceed_coal_distances(checker, robot):
    """The self check's closed-form bounds (capsules holding the links) are lower bounds of coal's
    distances, exact where a sphere is involved, and not far off elsewhere."""
    rng = np.random.default_rng(4)
    looseness, exact = [], 0
    for _ in range(100):
        q = rng.uniform(robot.limits.position_lower, robot.limits.position_upper)
        for bound, group in zip(checker._self_bounds, checker.self_groups):
            bound.share(np.zeros(7), q)
            values = bound.values(1.0).copy()
            pin.computeDistances(checker.model, checker.data, checker.geometry, group.data, q)
            for value, k in zip(values, group.pairs):
                distance = group.data.distanceResults[k].min_distance
                if distance <= 0:
                    assert value <= 1e-12
                    continue
                assert value <= distance + 1e-9
                pair = checker.geometry.collisionPairs[k]
                if any(isinstance(checker.geometry.geometryObjects[i].geometry, coal.Sphere)
                       for i in (pair.first, pair.second)):
                    exact += 1
                    assert value == pytest.approx(distance, abs=1e-9)
                looseness.append(distance - value)
    assert exact > 100
    assert np.median(looseness) < 0.03  # capsules: loose by at most a radius at the cylinders' ends


def test_closed_form_ball_gaps_are_coal_distances(checker, robot):
    """The ball check's closed-form gaps equal coal's sphere distances to every link and the hand."""
    rng = np.random.default_rng(5)
    group, bound = checker.ball_all, checker._ball_bounds
    compared = 0
    for _ in range(100):
        q = rng.uniform(robot.limits.position_lower, robot.limits.position_upper)
        position = rng.uniform([-1.0, -1.0, 0.0], [1.0, 1.0, 1.5])
        bound.share(np.zeros(7), q, position, np.zeros(3))
        values = bound.values((1.0, 0.0)).copy()
        pin.updateGeometryPlacements(checker.model, checker.data, checker.geometry, group.data, q)
        group.data.oMg[checker.ball].translation = position
        pin.computeDistances(checker.geometry, group.data)
        for value, k in zip(values, group.pairs):
            distance = group.data.distanceResults[k].min_distance
            if distance > 0:
                compared += 1
                assert value == pytest.approx(distance, abs=1e-9)
    assert compared > 1000


@pytest.mark.parametrize("which", ["_floor_heights", "_self_bounds", "_ball_bounds"])
def test_without_the_closed_forms_coal_decides_the_same(checker, typical_plan, monkeypatch, which):
    """With a closed form missing (a link of another shape), coal's distances decide: the same verdict,
    and the same clearances where the closed form is exact."""
    args = (typical_plan.trajectory, typical_plan.release.position, typical_plan.release.velocity)
    closed_form = checker.check(*args)
    monkeypatch.setitem(checker.__dict__, which, None)
    by_coal = checker.check(*args)
    assert closed_form.safe and by_coal.safe
    assert (by_coal.floor_link, by_coal.ball_link) == (closed_form.floor_link, closed_form.ball_link)
    assert by_coal.floor_height == pytest.approx(closed_form.floor_height, abs=1e-9)
    assert by_coal.ball_distance == pytest.approx(closed_form.ball_distance, abs=1e-9)
    # The capsules' bound is below coal's distance, by less than a link's radius.
    assert closed_form.self_distance - 1e-9 <= by_coal.self_distance <= closed_form.self_distance + 0.07


def test_where_the_capsules_do_not_certify_coal_decides(checker, typical_plan, monkeypatch):
    """Capsule bounds too low to certify a stroke hand the group to coal, which passes it."""
    args = (typical_plan.trajectory, typical_plan.release.position, typical_plan.release.velocity)
    low, self_bounds = collision._Bounds.__call__, checker._self_bounds

    def too_low(self, sample, columns=None):
        d, k = low(self, sample, columns)
        return (d - 1.0, k) if self in self_bounds else (d, k)

    monkeypatch.setattr(collision._Bounds, "__call__", too_low)
    report = checker.check(*args)
    monkeypatch.setitem(checker.__dict__, "_self_bounds", None)
    by_coal = checker.check(*args)
    assert report.safe and by_coal.safe
    assert report.self_distance == by_coal.self_distance and report.self_pair == by_coal.self_pair


def test_the_compiled_certificate_takes_the_python_certificates_samples(robot, checker):
    """Where the certificate runs compiled (over the compiled bound functions), each certificate
    of the stroke (self groups, floor) and of the ball's flight equals the Python certificate's
    over the same bounds: the same smallest distance, pair, place, verdict, end and sample count,
    also where it fails. (Coal's own distances, which decide where the capsules do not certify,
    depend on its earlier queries, so whole reports are not compared.)"""
    if not checker.closed_form_compiled(900) or checker._floor_heights.certify(0.0, 1.0, 1.0, rate=1.0) is None:
        pytest.skip("no C compiler on this machine")
    rng = np.random.default_rng(8)
    outcomes = set()
    for _ in range(25):
        q_pre = rng.uniform(robot.limits.position_lower, robot.limits.position_upper) * 0.8
        q_post = np.clip(q_pre + rng.normal(0.0, 0.8, 7), robot.limits.position_lower, robot.limits.position_upper)
        trajectory = ThrowTrajectory.build(q_pre, q_post, rng.uniform(0.3, 0.7), rng.uniform(0.5, 2.0), robot.limits)
        p0, v0 = robot.object_state(*trajectory.release_state())
        q_pre, u = trajectory.q_pre, trajectory.stroke
        lines = [(bound, float(np.abs(u[group.joints]) @ checker.reach[group.joints]), collision.SELF_MARGIN)
                 for bound, group in zip(checker._self_bounds, checker.self_groups)]
        lines.append((checker._floor_heights, float(np.abs(u[1:]) @ checker.reach[1:]), collision.FLOOR_MARGIN))
        for bound, rate, margin in lines:
            bound.share(q_pre, u)
            compiled = bound.certify(-0.05, 1.05, margin, rate=rate)
            assert compiled == _python_certificate(lambda s, bound=bound, rate=rate: (*bound(s), rate),
                                                   -0.05, 1.05, margin)
            outcomes.add(compiled[3])
        stop = trajectory.segments[1]
        ball = checker._ball_bounds
        ball.share(q_pre, u, p0, v0)
        speed, robot_speed = float(np.linalg.norm(v0)) + 5.0, float(np.abs(u) @ checker.reach)
        for columns, start, end in ((checker.ball_arm.size, 0.0, 0.25), (checker.ball_all.size, 0.25, 0.5)):
            compiled = ball.certify(start, end, collision.BALL_MARGIN, columns=columns, path=stop,
                                    ball_speed=speed, robot_speed=robot_speed, stop_at=collision.BALL_FAR)
            python = _python_certificate(_in_flight(ball, stop, columns, speed, robot_speed), start, end,
                                         collision.BALL_MARGIN, stop_at=collision.BALL_FAR)
            assert compiled[1:] == python[1:] and compiled[0] == pytest.approx(python[0], abs=1e-12)
    assert outcomes == {True, False}


def _python_certificate(evaluate, x0, x1, margin, **kwargs):
    """:func:`collision._certify` with the number of samples it took."""
    samples = []

    def counted(x):
        samples.append(x)
        return evaluate(x)

    return (*collision._certify(counted, x0, x1, margin, **kwargs), len(samples))


def _in_flight(ball, stop, columns, speed, robot_speed):
    """The ball check's evaluation at a time since release, the path from Ruckig's trajectory."""
    def evaluate(t):
        s, ds, _ = stop.trajectory.at_time(t)
        return (*ball((s[0], t), columns), speed + abs(ds[0]) * robot_speed)
    return evaluate
