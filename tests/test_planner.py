import math

import numpy as np
import pinocchio as pin
import pytest

import tossopt
from tossopt.ballistics import descending_crossing


def _independent_landing(plan):
    p, v = plan.robot.object_state(plan.release.q, plan.release.dq)
    return descending_crossing(p, v, plan.target[2])


def _lands(plan) -> bool:
    """Whether the plan's release state, read with Pinocchio, lands within 1 mm (closed-form crossing)."""
    crossing = _independent_landing(plan)
    return crossing is not None and float(np.linalg.norm(crossing.position - plan.target)) < 1e-3


@pytest.fixture(scope="module")
def plan():
    return tossopt.plan((1.8, 0.6, 0.0), approach_angle=np.radians(-45))


def test_plan_lands_on_target_within_a_millimetre(plan):
    crossing = _independent_landing(plan)
    assert np.linalg.norm(crossing.position - np.array([1.8, 0.6, 0.0])) < 1e-3
    assert np.allclose(plan.landing, crossing.position, atol=1e-9)


def test_plan_meets_an_exact_approach_angle_within_a_tenth_of_a_degree(plan):
    assert abs(math.degrees(_independent_landing(plan).approach_angle) + 45) < 0.1
    assert abs(math.degrees(plan.approach_angle) + 45) < 0.1


def test_public_contract_has_the_documented_shapes(plan):
    assert plan.release.q.shape == plan.release.dq.shape == (7,)
    assert plan.release.position.shape == plan.release.velocity.shape == (3,)
    assert 0 < plan.release.time < plan.trajectory.duration
    assert plan.flight_time > 0
    q, dq, ddq = plan.trajectory.at(plan.release.time)
    assert np.allclose(q, plan.release.q) and np.allclose(dq, plan.release.dq)
    assert plan.robot.model.nq == 7
    assert plan.robot.object_frame == "ball_center"
    assert plan.robot.limits.velocity.shape == (7,)
    with pytest.raises(ValueError):
        plan.release.q[0] = 1.0  # read-only


def test_plan_stays_within_joint_velocity_and_torque_limits_at_1ms(plan):
    times = plan.trajectory.times(1e-3)
    q, dq, ddq, _ = plan.trajectory.sample(times)
    lim = plan.robot.limits
    assert np.all(np.abs(dq) <= lim.velocity * (1 + 1e-6))
    assert np.all(np.abs(ddq) <= lim.acceleration * (1 + 1e-6))
    assert np.all((q >= lim.position_lower) & (q <= lim.position_upper))
    assert np.all(np.abs(plan.robot.torques(q, dq, ddq)) <= lim.effort)


def test_ball_leaves_through_the_open_side_of_the_grasp(plan):
    rotation = plan.robot.object_placement(plan.release.q).rotation
    local = rotation.T @ plan.release.velocity
    speed = np.linalg.norm(local)
    assert abs(local[0]) <= math.sin(math.radians(5)) * speed + 1e-9  # not into a finger
    assert local[1] >= -math.sin(math.radians(30)) * speed - 1e-9  # not into the palm


def test_a_bounded_request_lands_inside_the_bound():
    plan = tossopt.plan((-1.5, 1.5, 0.0), approach_angle=(np.radians(-80), np.radians(-45)))
    assert np.radians(-80) - 1e-6 <= plan.approach_angle <= np.radians(-45) + 1e-6


def test_no_angle_request_lets_the_planner_choose_a_descending_one():
    plan = tossopt.plan((1.2, -0.8, 0.3), approach_angle=None)
    assert plan.approach_angle < 0
    assert _lands(plan)


def test_the_same_request_gives_the_same_plan(plan):
    again = tossopt.plan((1.8, 0.6, 0.0), approach_angle=np.radians(-45))
    # Identical up to rounding: the derivatives may switch to their compiled twin between calls.
    assert np.allclose(again.solution, plan.solution, atol=1e-9, rtol=0)


def test_warm_start_from_a_neighbour_converges_in_few_iterations(plan):
    near = tossopt.plan((1.83, 0.61, 0.0), approach_angle=np.radians(-45), warm_start=plan)
    assert near.solver.warm_started
    assert near.solver.iterations < 20
    assert _lands(near)



def test_a_warm_start_solved_with_a_tighter_release_keeps_it(plan):
    """A throw solved with a tighter finger cone (its default release would have grazed a
    finger) passes the same tightening to a neighbour warm-started from it."""
    from dataclasses import replace

    tight = replace(plan, release_tightening=0.4)
    near = tossopt.plan((1.82, 0.6, 0.01), approach_angle=np.radians(-45), warm_start=tight)
    assert near.release_tightening == 0.4
    assert near.solver.warm_started and near.solver.starts_tried == 1
    assert near.to_dict()["release_tightening"] == 0.4


def test_gentlest_throw_is_not_at_the_speed_limit_for_a_near_target(plan):
    assert plan.checks.max_speed_ratio < 0.95


def test_seed_stroke_moves_only_a1_a4_a6():
    plan = tossopt.plan((-0.8, 0.5, 0.0), approach_angle=(np.radians(-85), np.radians(-45)), stroke="seed")
    stroke = plan.trajectory.q_post - plan.trajectory.q_pre
    assert np.allclose(stroke[[0, 1, 2, 4, 6]], 0)
    assert np.allclose(plan.trajectory.q_pre[[3, 5]], [1.9, -1.9])


def test_iiwa7_throws_three_metres_at_minus_45_degrees_under_datasheet_limits():
    plan = tossopt.plan((3.0, 0.0, 0.0), approach_angle=np.radians(-45))
    assert _lands(plan)
    assert plan.robot.limits.name == "datasheet"


def test_an_unreachable_target_raises_infeasible_throw_with_a_diagnosis():
    with pytest.raises(tossopt.InfeasibleThrow) as info:
        tossopt.plan((6.0, 0.0, 0.0), approach_angle=np.radians(-45))
    err = info.value
    assert err.max_distance is not None and 3.0 < err.max_distance < 6.0
    assert "farthest throw found" in str(err) and "joint speed" in str(err)


def test_seed_limits_reach_the_seed_grid_far_corner_with_an_unbounded_search():
    # Within the default search budget this request is refused (budget_spent): the library's
    # throws there graze a finger and the stroke pattern that works needs ~150 more iterations.
    plan = tossopt.plan((-5.0, 5.0, 0.0), approach_angle=(np.radians(-85), np.radians(-45)), limits="seed",
                        budget=None)
    assert _lands(plan)


def test_plan_saves_and_replays(tmp_path, plan):
    path = tmp_path / "plan.json"
    plan.save(path)
    again = tossopt.load_plan(path)
    assert np.allclose(again.release.q, plan.release.q, atol=1e-6)


def test_torques_and_ball_heights_in_the_checks_equal_pinocchio_along_the_plan(plan):
    from tossopt.checks import sampled_dynamics

    times = plan.trajectory.times(5e-3)
    q, dq, ddq, _ = plan.trajectory.sample(times)
    torques, positions, _ = sampled_dynamics(plan.robot.model, plan.robot.object_frame).evaluate(q, dq, ddq)
    expected = np.array([plan.robot.object_placement(qk).translation[2] for qk in q])
    assert np.allclose(positions[:, 2], expected, atol=1e-12)
    assert np.allclose(torques, plan.robot.torques(q, dq, ddq), atol=1e-9)
    # The checks' own path: straight from the path samples (s, ds, dds) on the stroke's line.
    s, ds, dds, _ = plan.trajectory.sample_path(times)
    line_torques, heights = sampled_dynamics(plan.robot.model, plan.robot.object_frame).along_line(
        plan.trajectory.q_pre, plan.trajectory.stroke, s, ds, dds)
    assert np.allclose(line_torques, plan.robot.torques(q, dq, ddq), atol=1e-9)
    assert np.allclose(heights, expected, atol=1e-12)
    every_ms = plan.trajectory.sample(plan.trajectory.times())[:3]
    worst = np.max(np.abs(plan.robot.torques(*every_ms)) / plan.robot.limits.effort)
    assert plan.checks.max_torque_ratio == pytest.approx(worst)


def test_ball_leaves_the_grasp_without_touching_the_hand(plan):
    from tossopt.checks import release_exit_margin

    margin = release_exit_margin(plan.robot, plan.trajectory, plan.release.position, plan.release.velocity)
    assert margin >= 0
    assert margin == pytest.approx(plan.checks.release_exit_margin)


def test_exit_check_sees_a_ball_thrown_into_a_finger(plan):
    from tossopt.checks import release_exit_margin

    # The same hand motion, but the ball launched sideways, along the fingers' closing axis.
    sideways = plan.robot.object_placement(plan.release.q).rotation[:, 0] * 2.0
    assert release_exit_margin(plan.robot, plan.trajectory, plan.release.position, sideways) < 0


def test_a_spent_search_budget_still_tries_the_evidence_of_a_refusal():
    target, angle = (2.2, -0.4, 0.2), np.radians(-50)
    # Less than the smallest solve: no table throw can be polished, the farthest throw plans.
    found = tossopt.plan(target, angle, budget=1)
    assert _lands(found) and found.solver.start == "farthest throw"
    assert any("Maximum_Iterations_Exceeded" in r for r in found.solver.rejected)
    with pytest.raises(tossopt.InfeasibleThrow) as info:  # the evidence explains it: not undecided
        tossopt.plan((6.0, 0.0, 0.0), angle, budget=1)
    assert not info.value.budget_spent and "too far" in info.value.reason


def test_a_refusal_the_evidence_does_not_explain_says_the_budget_was_spent():
    from tossopt.planning import diagnosis, search
    from tossopt.planning.planner import get_planner
    from tossopt.planning.reach import Reach
    from tossopt.validation import parse_approach_angle

    record = search.Record(parse_approach_angle(np.radians(-50)), np.array([2.2, -0.4, 0.2]), budget=1,
                           budget_spent=True, reach=Reach(3.0, None), angles=(np.radians(-70), np.radians(-30)))
    refusal = diagnosis.diagnose(get_planner(), record)
    assert refusal.budget_spent and "budget=None" in str(refusal)
    record.budget_spent = False
    assert not diagnosis.diagnose(get_planner(), record).budget_spent


@pytest.mark.parametrize("budget", [0, -5, 2.5, True, "100"])
def test_a_malformed_budget_is_an_invalid_request(budget):
    with pytest.raises(tossopt.InvalidRequest, match="budget"):
        tossopt.plan((1.8, 0.6, 0.0), np.radians(-45), budget=budget)


def test_replaying_a_missing_or_malformed_file_is_an_invalid_request(tmp_path):
    with pytest.raises(tossopt.InvalidRequest, match="cannot read"):
        tossopt.load_plan(tmp_path / "missing.json")
    bad = tmp_path / "bad.json"
    bad.write_text('{"robot": "iiwa7"}')
    with pytest.raises(tossopt.InvalidRequest, match="not a plan"):
        tossopt.load_plan(bad)
    bad.write_text("not json")
    with pytest.raises(tossopt.InvalidRequest, match="not a plan"):
        tossopt.load_plan(bad)


def test_a_plan_and_its_parts_read_in_one_short_line_each(plan):
    for part in (plan, plan.release, plan.solver, plan.checks, plan.trajectory, plan.robot):
        text = repr(part)
        assert len(text) < 250 and "\n" not in text and " at 0x" not in text, text
    assert "1.800, 0.600, 0.000" in repr(plan)
    lines = plan.summary().splitlines()
    assert 3 <= len(lines) <= 8 and f"{plan.checks.max_speed_ratio:.0%}" in plan.summary()


def test_a_planner_takes_a_robot_or_its_name_and_nothing_else():
    assert tossopt.Planner("iiwa7").robot.name == "iiwa7"
    for bad in (["iiwa7"], 7):
        with pytest.raises(tossopt.InvalidRequest, match="robot must be"):
            tossopt.Planner(bad)
    with pytest.raises(tossopt.UnknownRobot):
        tossopt.Planner("x")


def test_saving_a_plan_where_it_cannot_be_written_is_an_invalid_request(tmp_path, plan):
    with pytest.raises(tossopt.InvalidRequest, match="cannot write"):
        plan.save(tmp_path / "missing" / "plan.json")
    with pytest.raises(tossopt.InvalidRequest, match="cannot write"):
        plan.save(tmp_path)


def test_a_malformed_initial_guess_or_multipliers_is_an_invalid_request(plan):
    planner = tossopt.Planner("iiwa7")
    with pytest.raises(tossopt.InvalidRequest, match="initial_guess"):
        planner.plan((1.8, 0.6, 0.0), -0.785, initial_guess=np.zeros(3))
    with pytest.raises(tossopt.InvalidRequest, match="initial_multipliers"):
        planner.plan((1.8, 0.6, 0.0), -0.785, initial_guess=plan.solution, initial_multipliers={"lam_x": [0.0]})


def test_plan_takes_a_robot_object_and_each_arm_keeps_its_own_gripper_figures():
    from tossopt.planning.planner import Planner, get_planner

    robot = tossopt.load_robot("iiwa7")
    by_object = tossopt.plan((1.5, 0.2, 0.0), np.radians(-45), robot=robot)
    by_name = tossopt.plan((1.5, 0.2, 0.0), np.radians(-45))
    np.testing.assert_array_equal(by_object.solution, by_name.solution)
    with pytest.raises(tossopt.InvalidRequest, match="carries its own limits"):
        tossopt.plan((1.5, 0.2, 0.0), np.radians(-45), robot=robot, limits="seed")
    panda = tossopt.load_robot("panda")
    # The drift bound is half the fingers' opening acceleration: the Panda hand's is slower than a WSG 50's.
    assert Planner(panda).problem.settings.max_finger_drift == pytest.approx(0.5 * panda.gripper.max_acceleration)
    assert get_planner().problem.settings.max_finger_drift == pytest.approx(2.5)
    with pytest.raises(tossopt.InvalidRequest, match="seed stroke"):
        Planner(panda, stroke="seed")


def test_a_throw_whose_torques_exceed_their_limits_is_planned_again_with_gentler_ramps():
    from tossopt.planning.planner import Planner
    from tossopt.planning.reach import ReachMap

    # A UR5 throw whose full-acceleration ramps ask more torque of a joint than it has, from the
    # quasi-random table alone (a complete reach map's throws in the table start it elsewhere).
    planner = Planner("ur5")
    planner.reach_map = ReachMap(planner)  # (in memory, not complete)
    plan = planner.plan(np.array([1.775742766102711, 0.2935759109049552, -0.25678349596896366]), -1.1085200039535592)
    assert plan.acceleration_share < 1.0 and "slowed" in plan.solver.start
    assert any("torque" in reason for reason in plan.solver.rejected)
    assert plan.checks.max_torque_ratio <= 1.0
    assert plan.checks.max_acceleration_ratio <= plan.acceleration_share + 1e-6


def test_the_loaded_problem_bounds_the_stroke_torques_as_pinocchio_computes_them(plan):
    from tossopt.planning.planner import get_planner

    problem = get_planner().loaded_problem
    ratios = problem.torque_ratios(plan.solution)
    model, data = plan.robot.model, plan.robot.model.createData()
    q, dq, rest = plan.release.q, plan.release.dq, np.zeros(plan.release.q.size)
    q_pre, q_post, _, _ = problem.stroke_of(plan.solution)
    wind, follow = problem.part(plan.solution, "wind"), problem.part(plan.solution, "follow")
    from tossopt.planning.loads import SHARES
    from tossopt.planning.problem import SMOOTH_NORM

    # The ramps' path acceleration: n^(1/p) over the smooth maximum of dq/a (Ruckig's at most).
    accel = q.size ** (1 / SMOOTH_NORM) / np.sum((dq / plan.robot.limits.acceleration) ** SMOOTH_NORM) ** (
        1 / SMOOTH_NORM)
    loads = [(q, dq, rest)]
    for share in SHARES:
        for point, ddq in ((q - share * wind * dq, accel * dq), (q + share * follow * dq, -accel * dq)):
            loads += [(point, speed, pushed) for speed in (dq, rest) for pushed in (rest, ddq)]
    loads += [(q_pre, rest, rest), (q_post, rest, rest)]
    expected = np.array([np.abs(pin.rnea(model, data, *load)) for load in loads]) / plan.robot.limits.effort
    assert np.allclose(ratios, expected, atol=1e-9)
    assert get_planner().problem.torque_ratios(plan.solution).size == 0  # the plain problem leaves them to the checks


def test_an_xarm_throw_whose_table_throws_all_exceed_a_torque_is_planned_within_it():
    from tossopt.planning.loads import TORQUE_SHARE
    from tossopt.planning.planner import get_planner

    # Every throw of the table (and each slowed again) asked more of A2 than its 50 N·m, near the
    # release: solved again with the stroke's torques bounded, IPOPT finds a throw within them.
    planner = get_planner("xarm7")
    plan = planner.plan(np.array([0.10513616623284446, 3.1068636385366424, -0.3734205338541141]),
                        -0.8375774923615251)
    assert plan.checks.max_torque_ratio <= 1.0
    assert "torques bounded" in plan.solver.start
    assert np.all(planner.loaded_problem.torque_ratios(plan.solution) <= TORQUE_SHARE + 1e-6)


def test_an_xarm_throw_whose_torque_peaks_just_before_the_release_is_planned_within_the_budget():
    from tossopt.planning.planner import get_planner

    # A2's torque peaked between the release and the ramp's next load (1.01-1.04x its limit in the
    # checks with both loads at 0.95): the load at 0.1 of the ramp holds it.
    plan = get_planner("xarm7").plan((1.39, -1.94, 0.35), None)
    assert plan.checks.max_torque_ratio <= 1.0
    assert "torques bounded" in plan.solver.start


def test_two_solutions_a_whole_turn_apart_in_a_joint_are_one_throw(planner):
    from tossopt.planning.search import SAME, one_throw

    layout = planner.problem.layout
    x = np.random.default_rng(0).uniform(-1.0, 1.0, planner.problem.size)
    turned = x.copy()
    turned[layout["q"].start + 2] += 2 * np.pi
    assert one_throw(planner, x, turned)
    faster = turned.copy()
    faster[layout["dq"].start] += 10 * SAME
    assert not one_throw(planner, x, faster)
    assert not one_throw(planner, x, x + np.r_[np.zeros(layout["q"].stop), np.full(x.size - layout["q"].stop, 0.1)])
