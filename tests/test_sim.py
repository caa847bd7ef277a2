"""Tests of the MuJoCo physics check (tossopt.sim), against independent truth where there is one."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import FrozenInstanceError, dataclass

import mujoco
import numpy as np
import pytest

from tossopt import load_robot
from tossopt.ballistics import descending_crossing
from tossopt.planner import Plan, Planner
from tossopt.robot import Robot
from tossopt.sim import GraspMotion, SimResult, build_scene, measure_opening_delay, measure_release, simulate
from tossopt.sim.gripper import Gripper
from tossopt.sim.scene import SceneOptions
from tossopt.trajectory import ThrowTrajectory

Q_PRE = np.array([-2.95, -1.81, -1.33, 1.71, -0.17, -0.3, 0.93])
Q_POST = np.array([-2.51, -1.38, -1.78, 1.14, 0.43, 0.5, 0.93])


@dataclass(frozen=True)
class _Release:
    q: np.ndarray
    dq: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    time: float


@dataclass(frozen=True)
class _Plan:
    """A plan built by hand from a stroke, with its landing from closed-form ballistics."""

    target: np.ndarray
    approach_angle: float
    release: _Release
    trajectory: ThrowTrajectory
    robot: Robot


def _example_plan(target_height: float = 0.0) -> _Plan:
    robot = load_robot("iiwa7", "datasheet")
    trajectory = ThrowTrajectory.build(Q_PRE, Q_POST, 0.5, 0.336, robot.limits)
    q, dq, _ = trajectory.at(trajectory.release_time)
    position, velocity = robot.object_state(q, dq)
    crossing = descending_crossing(position, velocity, target_height)
    assert crossing is not None
    release = _Release(q, dq, position, velocity, trajectory.release_time)
    return _Plan(crossing.position, crossing.approach_angle, release, trajectory, robot)


@pytest.fixture(scope="module")
def plan() -> _Plan:
    return _example_plan()


@pytest.fixture(scope="module")
def result(plan: _Plan) -> SimResult:
    return simulate(plan)


@pytest.fixture(scope="module")
def planned() -> tuple[Plan, SimResult]:
    """A real plan (clean-release constraints and all) to a reachable target, and its simulation."""
    plan = Planner(load_robot("iiwa7", "datasheet")).plan(np.array([1.5, 0.8, 0.0]), approach_angle=math.radians(-45))
    return plan, simulate(plan)


def test_ball_site_sits_where_pinocchio_puts_the_object_frame() -> None:
    robot = load_robot()
    scene = build_scene(robot)
    data = scene.make_data()
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(robot.limits.position_lower, robot.limits.position_upper)
        scene.place(data, q)
        placement = robot.object_placement(q)
        np.testing.assert_allclose(data.site_xpos[scene.ball_site], placement.translation, atol=1e-9)
        np.testing.assert_allclose(data.site_xmat[scene.ball_site].reshape(3, 3), placement.rotation, atol=1e-9)


@pytest.mark.parametrize("grip_lock", [True, False])
def test_held_ball_does_not_drop_during_a_long_settle_under_real_gravity(grip_lock: bool) -> None:
    scene = build_scene(load_robot(), SceneOptions(grip_lock=grip_lock))
    rng = np.random.default_rng(7)
    for _ in range(3):
        q = rng.uniform(-1.5, 1.5, size=7)
        delay = measure_opening_delay(scene, q, settle=1.0, pull=0.0)
        assert delay.held_drift < 5e-4  # metres the ball moved in the grasp over 1 s
        assert delay.grip_force == pytest.approx(40.0, abs=1.0)


def test_gripper_squeezes_with_its_force_limit_and_no_more() -> None:
    scene = build_scene(load_robot())
    data = scene.make_data()
    scene.place(data, np.zeros(7))
    gripper = Gripper(scene)
    for k in range(200):
        gripper.update(k * scene.timestep, data)
        mujoco.mj_step(scene.model, data)
    forces = data.actuator_force[scene.finger_actuators]
    assert np.all(np.abs(forces) <= 40.0 + 1e-9)
    assert np.all(np.abs(forces) > 39.0)


def test_measured_opening_delay_is_positive_and_plausible() -> None:
    delay = measure_opening_delay(build_scene(load_robot()))
    # Contact breaks once the fingers have backed off the grip's sink: a few steps.
    assert 0.0 < delay.separation < 0.05
    # 1 cm at 5 m/s² from rest takes at least sqrt(2 * 0.01 / 5) = 63 ms; robot-facts quote ~90 ms.
    assert math.sqrt(2 * 0.01 / 5.0) - 1e-3 <= delay.one_centimetre < 0.12


def test_arm_tracks_the_reference_within_two_milliradians(result: SimResult) -> None:
    assert result.tracking_error < 2e-3


def test_torques_never_exceed_the_effort_limits_under_datasheet(result: SimResult, plan: _Plan) -> None:
    effort = plan.robot.limits.effort
    assert np.all(np.abs(result.joint_torques) <= effort + 1e-9)
    # This throw is feasible: the controller should not even ask for more than the limits.
    assert np.all(np.abs(result.commanded_torques) <= effort)
    assert result.limit_violations() == []


def test_seed_limits_leave_torques_unclipped() -> None:
    scene = build_scene(load_robot("iiwa7", "seed"))
    assert not scene.torque_limited
    assert not np.any(scene.model.actuator_ctrllimited[scene.arm_actuators])
    assert not np.any(scene.model.jnt_actfrclimited[: len(scene.arm_qpos)])


def test_hand_built_throw_lands_on_the_target_height_within_a_decimetre(result: SimResult, plan: _Plan) -> None:
    # This stroke is not a plan: its release pushes the ball sideways into a finger (see below).
    assert result.released and result.landed
    assert result.xy_error < 0.15
    assert abs(result.angle_error) < math.radians(5.0)
    assert abs(result.landing[2] - plan.target[2]) < 1e-9


def test_a_sideways_release_load_makes_the_ball_ride_a_finger(result: SimResult) -> None:
    # 11 m/s² towards a finger pad, against the finger's 5 m/s²: the planner forbids this
    # (max_finger_drift); the simulation must show the contact after separation.
    assert abs(result.release_load[0]) > 5.0
    assert result.free_flight_time - result.separation_time > 0.01


def test_planned_throw_meets_the_issue_accuracy(planned: tuple[Plan, SimResult]) -> None:
    plan, result = planned
    assert result.released and result.landed
    assert result.xy_error < 0.01
    assert abs(result.angle_error) < math.radians(0.2)
    assert abs(result.heading_error) < math.radians(0.05)
    assert result.limit_violations() == []
    # A clean release: the ball touches nothing after it has left the fingers.
    assert result.free_flight_time - result.separation_time < 1e-3


def test_planned_throw_release_state_error_is_not_the_arm(planned: tuple[Plan, SimResult]) -> None:
    _, result = planned
    # The arm's share of the release-velocity error (the midpoint-consistent tracking).
    assert np.linalg.norm(result.release_tracking_velocity) < 5e-4
    assert np.linalg.norm(result.release_tracking_position) < 2e-4


def test_grip_lock_holds_the_ball_in_the_grasp_until_the_open_command(planned: tuple[Plan, SimResult]) -> None:
    plan, result = planned
    robot = plan.robot
    k = int(np.searchsorted(result.times, result.open_command_time))
    held = [j for j in range(result.joint_times.size) if 0.0 <= result.times[j] < result.times[k]]
    for j in held[:: max(1, len(held) // 20)] + [k - 1]:
        position, _ = robot.object_state(result.joint_positions[j], result.joint_velocities[j])
        assert np.linalg.norm(result.ball_positions[j] - position) < 5e-5
    assert 0.0 < result.grip_friction_use < 0.5  # the lock never asked more than friction can give
    assert math.isnan(result.grip_slip_time)


def test_release_window_steps_finely_and_hits_the_open_command(planned: tuple[Plan, SimResult]) -> None:
    _, result = planned
    steps = np.diff(result.joint_times)
    assert steps.min() == pytest.approx(1e-4, rel=1e-6)
    assert steps.max() == pytest.approx(1e-3, rel=1e-6)
    assert np.min(np.abs(result.times - result.open_command_time)) < 1e-9
    near = np.abs(result.joint_times[:-1] - result.open_command_time) < 4e-3
    assert np.allclose(steps[near], 1e-4)


def test_release_rig_delay_explains_the_exit_velocity() -> None:
    scene = build_scene(load_robot())
    load = np.array([0.0, 20.0, 0.0])
    timing = measure_release(scene, load)
    assert 0.0 < timing.delay <= timing.separation < 0.01
    # A sharp release at the delay, then the load alone: the velocity the ball leaves with.
    np.testing.assert_allclose(timing.exit_velocity[1], load[1] * (timing.separation - timing.delay), atol=1e-9)
    # A symmetric grip pulled straight out: nothing sideways.
    assert np.linalg.norm(timing.push) < 1e-4
    # A turning gripper (7 rad/s about the finger normal) adds Coriolis and centrifugal forces.
    turning = measure_release(scene, GraspMotion(load, angular_velocity=np.array([7.0, 0.0, 0.0])))
    assert np.linalg.norm(turning.push) > np.linalg.norm(timing.push)


def test_ball_separates_near_the_planned_release_instant(result: SimResult) -> None:
    assert abs(result.release_time_error) < 0.03
    assert np.linalg.norm(result.release_position_error) < 0.1


def test_landing_is_the_last_sample_above_the_target_height(result: SimResult) -> None:
    z = result.ball_positions[:, 2]
    last_above = np.flatnonzero(z > result.target[2])[-1]
    t_cross = np.interp(result.target[2], [z[last_above + 1], z[last_above]],
                        [result.times[last_above + 1], result.times[last_above]])
    assert result.times[last_above] <= t_cross <= result.times[last_above + 1]
    np.testing.assert_allclose(result.landing[:2], result.ball_positions[last_above, :2], atol=0.01)


def test_free_flight_after_the_last_contact_is_a_projectile(result: SimResult) -> None:
    k = int(np.argmin(np.abs(result.times - result.free_flight_time)))
    crossing = descending_crossing(result.ball_positions[k], result.ball_velocities[k], result.target[2])
    assert crossing is not None
    np.testing.assert_allclose(result.landing, crossing.position, atol=1e-4)
    assert result.approach_angle == pytest.approx(crossing.approach_angle, abs=1e-4)


def test_one_simulated_throw_takes_under_a_second_of_wall_time(plan: _Plan) -> None:
    # Cold: the release rig measures this plan's delay first (the scene is cached).
    other = dataclasses.replace(plan, release=dataclasses.replace(plan.release, time=plan.release.time - 0.01))
    assert simulate(other).wall_time < 1.0
    assert simulate(plan).wall_time < 1.0


def test_seed_controller_opens_later_for_larger_thresholds(plan: _Plan) -> None:
    opened = [simulate(plan, release="seed", threshold_deg=th, gripper_period=0.0).open_command_time
              for th in (-3.0, 0.0, 3.0, 6.0)]
    assert all(np.isfinite(opened))
    assert opened == sorted(opened) and opened[0] < opened[-1]


def test_result_is_frozen_with_read_only_arrays(result: SimResult) -> None:
    with pytest.raises(FrozenInstanceError):
        result.xy_error = 0.0  # type: ignore[misc]
    with pytest.raises(ValueError):
        result.ball_positions[0, 0] = 1.0


def test_result_survives_a_save_and_load_round_trip(result: SimResult, tmp_path) -> None:
    path = tmp_path / "throw.npz"
    result.save(path)
    loaded = SimResult.load(path)
    assert loaded.xy_error == result.xy_error
    np.testing.assert_array_equal(loaded.ball_positions, result.ball_positions)
    assert loaded.limits.name == result.limits.name


def test_invalid_options_are_rejected(plan: _Plan) -> None:
    with pytest.raises(ValueError, match="release"):
        simulate(plan, release="magic")
    with pytest.raises(ValueError, match="timestep"):
        SceneOptions(timestep=0.0)


def test_finer_timestep_gives_a_similar_landing(plan: _Plan, result: SimResult) -> None:
    fine = simulate(plan, dt=5e-4)
    assert fine.released and np.linalg.norm(fine.landing - result.landing) < 0.05


def test_simulate_refuses_what_is_not_a_plan_with_a_typed_error():
    import tossopt

    for bad in (None, 3, "throw"):
        with pytest.raises(tossopt.InvalidRequest, match="takes a plan"):
            tossopt.simulate(bad)


def test_simulate_refuses_non_finite_settings_with_a_typed_error():
    import math as _math

    import tossopt

    plan = tossopt.plan((1.8, 0.6, 0.0), approach_angle=_math.radians(-45))
    for options in ({"dt": float("nan")}, {"threshold_deg": float("inf")}, {"release": "magic"}, {"dt": -1.0}):
        with pytest.raises(tossopt.InvalidRequest):
            tossopt.simulate(plan, **options)
