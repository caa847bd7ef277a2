"""The planner core: the release table's closed form, the problem's layout, refusals as verdicts."""

import math

import numpy as np
import pinocchio as pin
import pytest

import tossopt
from tossopt.ballistics import descending_crossing
from tossopt.planning.planner import Planner, get_planner
from tossopt.planning.reference import exhaustive
from tossopt.validation import parse_approach_angle


def _lands(plan) -> bool:
    """Whether the plan's release state, read with Pinocchio, lands within 1 mm (closed-form crossing)."""
    p, v = plan.robot.object_state(plan.release.q, plan.release.dq)
    crossing = descending_crossing(p, v, plan.target[2])
    return crossing is not None and float(np.linalg.norm(crossing.position - plan.target)) < 1e-3


def test_a_table_throw_lands_on_its_target_at_its_angle_by_pinocchio():
    """The table's closed form (launch in the finger plane, aimed at the target, the gentlest
    joint velocity) checked with Pinocchio's numeric kinematics and the closed-form crossing."""
    planner = get_planner()
    robot = planner.robot
    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(6):
        distance, heading, height = rng.uniform(0.8, 2.4), rng.uniform(-math.pi, math.pi), rng.uniform(-0.5, 0.5)
        angle = math.radians(rng.uniform(-70, -25))
        scored = planner.table.score(distance, height, heading, np.array([angle]))
        target = np.array([distance * math.cos(heading), distance * math.sin(heading), height])
        for k in np.flatnonzero(scored.feasible)[:5]:
            p, v = robot.object_state(scored.q[k], scored.dq[k])
            crossing = descending_crossing(p, v, height)
            assert crossing is not None
            assert np.linalg.norm(crossing.position - target) < 1e-6
            assert abs(crossing.approach_angle - angle) < 1e-6
            assert abs(float(scored.flight[k]) - crossing.time) < 1e-6
            finger_normal = robot.object_placement(scored.q[k]).rotation[:, 0]
            assert abs(finger_normal @ v) <= math.sin(planner.problem.settings.clean_release_angle) * np.linalg.norm(v)
            assert np.all(np.abs(scored.dq[k]) <= robot.limits.velocity * (1 + 1e-9))
            checked += 1
    assert checked >= 10


def test_a_line_table_throw_inside_a_range_meets_every_constraint_as_it_stands():
    """On the seed's stroke line the table's throw that arrives inside a requested range is a
    start the problem takes as it is (its ramps run the whole line), so no IPOPT solve is needed."""
    from tossopt.planning import starts
    from tossopt.planning.problem import parameters

    planner = get_planner("iiwa7", "seed", "seed")
    feasible = 0
    for target, bounds in (((2.5, 1.0, 0.5), (-70.0, -40.0)), ((-1.5, 3.0, -1.0), (-80.0, -45.0)),
                           ((1.0, -2.0, 1.5), (-60.0, -30.0))):
        request = parse_approach_angle(tuple(np.radians(bounds)))
        params = parameters(np.array(target), request.tan_low, request.tan_high, settings=planner.problem.settings)
        for start in starts.table_starts(planner, np.array(target), request, count=4):
            if start.source == "table":
                assert planner.problem.violation(start.x, params, exact_angle=False) <= 1e-9
                feasible += 1
    assert feasible >= 6
    plan = planner.plan((2.5, 1.0, 0.5), tuple(np.radians((-70.0, -40.0))))
    assert plan.solver.iterations == 0 and _lands(plan)


def test_a_solution_vector_is_the_stroke_the_trajectory_moves():
    plan = tossopt.plan((1.6, -0.4, 0.1), np.radians(-50))
    problem = get_planner().problem
    q, dq = problem.part(plan.solution, "q"), problem.part(plan.solution, "dq")
    q_t, dq_t = plan.trajectory.release_state()
    assert np.allclose(q_t, q, atol=1e-7) and np.allclose(dq_t, dq, atol=1e-7)
    assert np.allclose(plan.release.q, q) and np.allclose(plan.release.dq, dq)
    # The solver's flight time is the closed-form crossing's.
    p, v = plan.robot.object_state(q, dq)
    assert abs(descending_crossing(p, v, plan.target[2]).time - plan.flight_time) < 1e-6


@pytest.mark.parametrize("target, angle", [((1.8, 0.0, 0.0), -30.0), ((1.0, 1.0, 0.0), -45.0),
                                           ((3.1, 0.0, 0.0), -45.0), ((0.5, 0.2, 0.3), -70.0)])
def test_requests_an_earlier_planner_refused_are_planned(target, angle):
    plan = tossopt.plan(target, np.radians(angle))
    crossing = descending_crossing(*plan.robot.object_state(plan.release.q, plan.release.dq), target[2])
    assert np.linalg.norm(crossing.position - np.asarray(target)) < 1e-3


def test_the_readme_example_plans_under_seed_limits_too():
    datasheet = tossopt.plan((1.8, 0.6, 0.0), np.radians(-45))
    seed = tossopt.plan((1.8, 0.6, 0.0), np.radians(-45), limits="seed")
    assert seed.robot.limits.name == "seed" and datasheet.robot.limits.name == "datasheet"


def test_a_refusal_reports_angles_that_plan_and_a_reach_inside_which_throws_plan():
    target = (1.5, 0.0, 1.5)
    with pytest.raises(tossopt.InfeasibleThrow) as info:
        tossopt.plan(target, np.radians(-45))
    err = info.value
    assert err.feasible_angles is not None
    low, high = err.feasible_angles
    for angle in np.linspace(low, high, 3):
        assert tossopt.plan(target, float(angle)).checks.angle_error < math.radians(0.1)
    assert err.max_distance is not None
    inside = 0.97 * err.max_distance
    assert _lands(tossopt.plan((inside, 0.0, 1.5), np.radians(-45)))


def test_a_target_beyond_reach_is_refused_with_a_reach_that_plans():
    with pytest.raises(tossopt.InfeasibleThrow) as info:
        tossopt.plan((5.0, 1.0, 0.0), np.radians(-45))
    reach = info.value.max_distance
    assert reach is not None and 3.0 < reach < math.hypot(5.0, 1.0)
    heading = math.atan2(1.0, 5.0)
    near = 0.98 * reach
    tossopt.plan((near * math.cos(heading), near * math.sin(heading), 0.0), np.radians(-45))


def test_the_exhaustive_reference_finds_what_the_planner_finds():
    planner = get_planner()
    target = np.array([1.2, -0.9, 0.3])
    request = parse_approach_angle(math.radians(-55))
    found = exhaustive(planner, target, request, starts=8)
    assert found is not None and _lands(found)


def test_a_robot_whose_first_joint_does_not_turn_about_the_vertical_is_refused():
    from dataclasses import replace

    robot = tossopt.load_robot("iiwa7")
    model = pin.Model(robot.model)
    placement = model.jointPlacements[1]
    model.jointPlacements[1] = pin.SE3(pin.utils.rotate("x", 0.5) @ placement.rotation, placement.translation)
    with pytest.raises(tossopt.InvalidRequest, match="vertical axis"):
        Planner(replace(robot, model=model))


def test_a_warm_start_of_another_robot_is_an_invalid_request():
    plan = tossopt.plan((1.8, 0.6, 0.0), np.radians(-45))
    with pytest.raises(tossopt.InvalidRequest, match="warm_start"):
        tossopt.plan((1.8, 0.6, 0.0), np.radians(-45), robot="iiwa14", warm_start=plan)
    with pytest.raises(tossopt.InvalidRequest, match="warm_start"):
        tossopt.plan((1.8, 0.6, 0.0), np.radians(-45), warm_start="x")



def _landing_rate(robot, q, dq, flight) -> float:
    """The table's ``|dL/dδ|`` of a release state (constant joint speed), read with Pinocchio."""
    from tossopt.planning import timing

    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, q, dq, np.zeros_like(dq))
    pin.updateFramePlacements(robot.model, data)
    a = pin.getFrameClassicalAcceleration(robot.model, data, robot.object_frame_id, pin.LOCAL_WORLD_ALIGNED).linear
    _, v = robot.object_state(q, dq)
    return float(timing.landing_rate(v[None], np.asarray(a)[None], np.array([flight]))[0])


def test_the_table_ranks_its_throws_by_their_release_timing_too():
    """Within the table's bounds the score prefers throws whose landing moves least with the
    release instant (its rate is the plan's measured sensitivity), not the gentlest alone (long
    throws under the relaxed limits, where the rates differ most)."""
    planner = get_planner("iiwa7", "seed")
    robot = planner.robot
    rng = np.random.default_rng(5)
    differing = 0
    for _ in range(8):
        distance, heading, height = rng.uniform(2.5, 5.0), rng.uniform(-math.pi, math.pi), rng.uniform(-1.5, 1.5)
        angle = np.array([math.radians(rng.uniform(-70, -25))])
        timed = planner.table.score(distance, height, heading, angle, count=4)
        gentle = planner.table.score(distance, height, heading, angle, count=4, timing_weight=0.0)
        if not (timed.feasible[0] and gentle.feasible[0]):
            continue
        rates = [_landing_rate(robot, s.q[0], s.dq[0], float(s.flight[0])) for s in (timed, gentle)]
        assert rates[0] <= rates[1] + 1e-9 and timed.peak[0] >= gentle.peak[0] - 1e-12
        differing += timed.index[0] != gentle.index[0]
    assert differing >= 4
    plan = planner.plan((3.5, 0.5, 0.0), math.radians(-40.0))
    rate = _landing_rate(robot, plan.release.q, plan.release.dq, plan.flight_time)
    assert rate == pytest.approx(plan.checks.release_sensitivity, rel=0.05)


def test_a_table_throw_within_its_bounds_meets_the_problem_under_either_profile():
    """The score's ramps are the problem's (its smooth maxima, floor included): a throw the score
    finds within its bounds satisfies every constraint of the problem, also under the seed
    profile's large jerk limits (where a tiny jerk ratio makes the floor count)."""
    from tossopt.planning import starts
    from tossopt.planning.problem import parameters

    for limits in ("datasheet", "seed"):
        planner = get_planner("iiwa7", limits)
        rng = np.random.default_rng(9)
        within = 0
        for _ in range(16):
            distance, heading, height = rng.uniform(0.8, 2.2), rng.uniform(-math.pi, math.pi), rng.uniform(-0.5, 0.5)
            target = np.array([distance * math.cos(heading), distance * math.sin(heading), height])
            request = parse_approach_angle(math.radians(rng.uniform(-65, -30)))
            params = parameters(target, request.tan_low, request.tan_high, settings=planner.problem.settings)
            for start in starts.table_starts(planner, target, request, count=2):
                if start.source == "table":
                    assert planner.problem.violation(start.x, params, exact_angle=True) <= 1e-9
                    within += 1
        assert within >= 6, limits
