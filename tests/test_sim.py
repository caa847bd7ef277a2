"""Tests of the MuJoCo physics check (tossopt.sim), against independent truth where there is one."""

from __future__ import annotations

import math
from dataclasses import FrozenInstanceError, dataclass

import mujoco
import numpy as np
import pytest

from tossopt import Plan, Planner, load_robot
from tossopt.ballistics import descending_crossing
from tossopt.robot import Robot
from tossopt.sim import (
    GraspMotion,
    SimResult,
    build_scene,
    grasp_motion,
    measure_opening_delay,
    measure_release,
    simulate,
)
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


def test_planned_throw_meets_the_required_accuracy(planned: tuple[Plan, SimResult]) -> None:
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
    fine, coarse = np.isclose(steps, 1e-4, rtol=1e-6), np.isclose(steps, 1e-3, rtol=1e-6)
    assert fine.sum() >= 10 and coarse.sum() >= 10
    # Besides the two steps, only the coarse step that shortens to land on the window's start.
    odd = steps[~(fine | coarse)]
    assert odd.size <= 1 and np.all((odd > 0) & (odd < 1e-3))
    assert steps.max() == pytest.approx(1e-3, rel=1e-6)
    assert np.min(np.abs(result.times - result.open_command_time)) < 1e-9
    near = np.abs(result.joint_times[:-1] - result.open_command_time) < 1e-3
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


def test_a_simulated_throw_records_its_wall_time(result: SimResult) -> None:
    # How long it takes is a benchmark's question; that it is recorded is the result's.
    assert math.isfinite(result.wall_time) and result.wall_time > 0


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


# --- input checks --------------------------------------------------------------------------------


@pytest.fixture
def no_simulation(monkeypatch: pytest.MonkeyPatch) -> None:
    """Fail instead of simulating: a setting that slipped through must not run (or allocate)."""
    import importlib

    module = importlib.import_module("tossopt.sim.simulate")  # the package's "simulate" is the function

    def started(*args: object, **kwargs: object) -> None:
        raise AssertionError("the simulation started with a setting it should have refused")

    monkeypatch.setattr(module, "run_throw", started)


@pytest.mark.parametrize(("options", "words"), [
    ({"release_window": None}, ["release_window", "pair"]),
    ({"release_window": (math.nan, math.nan)}, ["release_window[0]", "finite"]),
    ({"release_window": (0.005,)}, ["release_window", "pair"]),
    ({"release_window": (0.005, 5.0)}, ["release_window[1]", "at most 0.1"]),
    ({"release_window": (-0.005, 0.02)}, ["release_window[0]", "at least 0"]),
    ({"release_dt": "x"}, ["release_dt", "a number [s]", "'x'"]),
    ({"release_dt": 1e-9}, ["release_dt", "at least 1e-06"]),
    ({"release_dt": 0.002}, ["release_dt", "at most dt"]),
    ({"dt": 0.0}, ["dt", "above 0"]),
    ({"dt": 0.5}, ["dt", "at most 0.01"]),
    ({"dt": True}, ["dt", "a number"]),
    ({"gripper_period": -1}, ["gripper_period", "at least 0"]),
    ({"gripper_period": "fast"}, ["gripper_period", "a number"]),
    ({"settle": 1e9}, ["settle", "at most 10"]),
    ({"settle": -0.1}, ["settle", "at least 0"]),
    ({"max_hold": 1e9}, ["max_hold", "at most 10"]),
    ({"hold": 0.5, "max_hold": 0.1}, ["max_hold", "at least hold"]),
    ({"opening_delay_s": 1e6}, ["opening_delay_s", "within the", "motion"]),
    ({"opening_delay_s": -1e6}, ["opening_delay_s", "within the", "motion"]),
    ({"opening_delay_s": math.nan}, ["opening_delay_s", "finite"]),
    ({"release": "seed", "opening_delay_s": 0.003}, ["opening_delay_s", "compensated"]),
    ({"threshold_deg": 120.0}, ["threshold_deg", "at most 45"]),
    ({"release": None}, ["release must be one of", "'compensated'"]),
    ({"gains": (1600, 80)}, ["gains", "ArmGains"]),
    ({"scene_options": {"timestep": 1e-3}}, ["scene_options", "SceneOptions"]),
    ({"gripper_settings": 0.42}, ["gripper_settings", "GripperSettings"]),
    ({"dt": 1e-5, "release_dt": None, "settle": 10.0}, ["steps", "at most 200,000"]),
])
def test_simulate_refuses_a_bad_setting_at_once_saying_what_is_allowed(plan: _Plan, options, words,
                                                                        no_simulation) -> None:
    import tossopt

    with pytest.raises(tossopt.InvalidRequest) as refused:
        simulate(plan, **options)
    for word in words:
        assert word in str(refused.value), f"{word!r} not in {refused.value}"


def test_simulate_takes_numpy_scalars_for_its_times_as_the_same_numbers(plan: _Plan) -> None:
    dt, release_dt = np.float32(1e-3), np.float32(1e-4)
    numpy_result = simulate(plan, dt=dt, settle=np.float64(0.3), release_dt=release_dt, threshold_deg=np.int64(0))
    python_result = simulate(plan, dt=float(dt), settle=0.3, release_dt=float(release_dt), threshold_deg=0)
    assert numpy_result.landed
    np.testing.assert_array_equal(numpy_result.landing, python_result.landing)


def test_a_sim_result_has_a_short_readable_repr_and_summary(result: SimResult) -> None:
    text = repr(result)
    assert len(text) < 300 and "array(" not in text
    assert text.startswith("SimResult(target (") and "landed at" in text and "xy error" in text
    assert f"{100 * result.xy_error:.2f} cm" in text and "-0.000" not in text
    assert "xy" in result.summary() and "\n" not in result.summary()


def test_the_simulation_parts_have_short_readable_reprs(plan: _Plan) -> None:
    from tossopt.sim import ArmController, Gripper, Perturbation
    from tossopt.sim.delays import opening_delay
    from tossopt.sim.release import CompensatedRelease
    from tossopt.sim.rig import ReleaseTiming

    scene = build_scene(plan.robot)
    motion = GraspMotion(load=[0.0, 9.81, 0.0])
    timing = ReleaseTiming(delay=0.003, separation=0.0044, exit_velocity=np.zeros(3), push=np.zeros(3),
                           exit_offset=np.zeros(3), load=motion.load, timestep=1e-4)
    texts = [repr(x) for x in (scene, Gripper(scene), ArmController(scene), motion, timing, opening_delay(scene),
                               CompensatedRelease(0.3, 0.003, 1e-4), Perturbation(), Perturbation(mass_factor=2.0))]
    for text in texts:
        assert len(text) < 200 and "array(" not in text and "object at 0x" not in text, text
    assert texts[0] == "Scene(iiwa7, datasheet limits, step 1 ms, grip lock on, torques clipped)"
    assert "3.00 ms" in texts[4]
    assert texts[-2:] == ["Perturbation()", "Perturbation(mass_factor=2.0)"]
    from tossopt.sim import JointSensor

    assert repr(JointSensor(None)) == "JointSensor(exact)"
    assert repr(JointSensor(Perturbation(position_noise=1e-4, velocity_noise=0.01))) == \
        "JointSensor(noise 0.1 mrad, 0.01 rad/s)"


def test_equal_perturbations_have_equal_reprs_and_different_ones_differ() -> None:
    from tossopt.sim import Perturbation
    from tossopt.sim.perturb import offset_towards

    a = Perturbation(opening_delay=0.02, ball_offset=offset_towards(0.3), seed=4)
    b = Perturbation(opening_delay=0.02, ball_offset=offset_towards(0.3), seed=4)
    assert repr(a) == repr(b) and repr(a) != repr(a.with_seed(5))
    assert repr(a) != repr(Perturbation(opening_delay=0.02, ball_offset=offset_towards(0.4), seed=4))


@pytest.mark.parametrize(("make", "words"), [
    (lambda: SceneOptions(timestep=math.nan), ["timestep", "finite"]),
    (lambda: SceneOptions(friction=(1.0, 0.005)), ["friction", "3 finite numbers"]),
    (lambda: SceneOptions(finger_kv=-1.0), ["finger_kv", "0 or more"]),
    (lambda: __import__("tossopt.sim", fromlist=["GripperSettings"]).GripperSettings(max_speed=math.nan),
     ["max_speed", "finite"]),
    (lambda: __import__("tossopt.sim", fromlist=["GripperSettings"]).GripperSettings(command_period=-0.05),
     ["command_period", "0 or more"]),
    (lambda: __import__("tossopt.sim", fromlist=["ArmGains"]).ArmGains(kp=-1.0), ["kp", "0 or more"]),
    (lambda: __import__("tossopt.sim", fromlist=["ArmGains"]).ArmGains(kd=math.inf), ["kd", "finite"]),
    (lambda: GraspMotion(load=[1.0, 2.0]), ["load", "3 numbers"]),
    (lambda: GraspMotion(load=[1.0, math.nan, 0.0]), ["load", "finite"]),
    (lambda: build_scene("iiwa7"), ["build_scene", "Robot"]),
    (lambda: grasp_motion(load_robot(), np.zeros(6), np.zeros(7), np.zeros(7)), ["q must be 7 joint values"]),
    (lambda: grasp_motion(load_robot(), np.zeros(7), np.full(7, math.nan), np.zeros(7)), ["dq", "finite"]),
])
def test_simulation_settings_are_checked_with_a_typed_error(make, words) -> None:
    import tossopt

    with pytest.raises(tossopt.InvalidRequest) as refused:
        make()
    for word in words:
        assert word in str(refused.value)


def test_numpy_gains_and_settings_are_numbers() -> None:
    from tossopt.sim import ArmGains, GripperSettings

    assert ArmGains(kp=np.float32(100.0), kd=np.int64(20)) == ArmGains(kp=100.0, kd=20.0)
    assert GripperSettings(max_speed=np.float64(0.42)).max_speed == 0.42
    assert SceneOptions(timestep=np.float32(1e-3)).timestep == pytest.approx(1e-3)


def test_a_release_rig_that_gives_up_raises_a_typed_runtime_error() -> None:
    import tossopt

    scene = build_scene(load_robot())
    with pytest.raises(tossopt.SimulationFailed, match="did not release the ball within") as failed:
        measure_release(scene, np.array([0.0, 9.81, 0.0]), max_time=2e-4)
    assert isinstance(failed.value, RuntimeError)
    with pytest.raises(tossopt.InvalidRequest, match="max_time"):
        measure_release(scene, np.array([0.0, 9.81, 0.0]), max_time=1e9)
    with pytest.raises(tossopt.InvalidRequest, match="q must be 7"):
        measure_opening_delay(scene, q=np.zeros(3))
