"""Tests of the Drake engine (tossopt.drake): its options, its typed refusals, and its physics against truth.

The physics tests need pydrake (``pip install 'tossopt[drake]'``) and skip cleanly without it;
the options and the refusals are tested either way.
"""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest

from tossopt import InvalidRequest, Planner, load_robot
from tossopt.ballistics import GRAVITY
from tossopt.drake import DrakeSettings, require_drake
from tossopt.errors import EngineUnavailable
from tossopt.sim import Perturbation, SimResult, simulate


@pytest.fixture(scope="module")
def plan():
    """A real plan to a reachable target (the one the MuJoCo tests throw)."""
    return Planner(load_robot("iiwa7", "datasheet")).plan(np.array([1.5, 0.8, 0.0]), approach_angle=math.radians(-45))


@pytest.fixture(scope="module")
def pydrake():
    return pytest.importorskip("pydrake")


@pytest.fixture(scope="module")
def both(plan, pydrake) -> tuple[SimResult, SimResult]:
    """The plan simulated in MuJoCo and in Drake with the same settings."""
    return simulate(plan), simulate(plan, engine="drake")


@pytest.mark.parametrize(("field", "value", "words"), [
    ("time_step", 0.0, "time_step must lie in"),
    ("time_step", math.nan, "finite"),
    ("point_stiffness", -1.0, "point_stiffness must lie in"),
    ("relaxation_time", 2.0, "relaxation_time must lie in"),
    ("friction", "1", "friction must be a number"),
    ("contact_model", "soft", "contact_model must be one of 'point', 'hydroelastic_with_fallback'"),
    ("contact_solver", "tamsi", "contact_solver must be one of 'sap'"),
    ("opening_start", "palm", "opening_start must be one of 'surface', 'fingers'"),
])
def test_drake_settings_refuse_a_bad_value_saying_what_is_allowed(field, value, words) -> None:
    with pytest.raises(InvalidRequest, match=words):
        DrakeSettings(**{field: value})


def test_drake_settings_say_every_physics_option_in_one_line() -> None:
    text = DrakeSettings().describe()
    for words in ("SAP", "point contact", "k 100000 N/m", "τ 1 ms", "μ 1", "step 0.1 ms"):
        assert words in text


def test_drake_settings_name_an_opening_from_the_pressed_fingers() -> None:
    assert "opening" not in DrakeSettings().describe()
    assert "opening from the pressed fingers" in DrakeSettings(opening_start="fingers").describe()


def test_a_missing_drake_raises_a_typed_error_naming_the_extra(monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "pydrake.multibody.plant", None)  # an import of it now fails
    with pytest.raises(EngineUnavailable, match=r"pip install 'tossopt\[drake\]'") as caught:
        require_drake()
    assert isinstance(caught.value, ImportError)


def test_an_unknown_engine_or_misplaced_options_are_refused_at_once(plan) -> None:
    with pytest.raises(InvalidRequest, match="engine must be one of 'mujoco', 'drake'"):
        simulate(plan, engine="bullet")
    with pytest.raises(InvalidRequest, match="engine_options are the Drake engine's"):
        simulate(plan, engine_options=DrakeSettings())


def test_drake_refuses_options_of_the_wrong_type_and_perturbations_it_does_not_model(plan, pydrake) -> None:
    with pytest.raises(InvalidRequest, match="must be a tossopt.drake.DrakeSettings"):
        simulate(plan, engine="drake", engine_options={"time_step": 1e-4})
    with pytest.raises(InvalidRequest, match="not mass"):
        simulate(plan, engine="drake", perturbation=Perturbation(mass_factor=2.0))


def test_a_free_ball_in_the_drake_cell_falls_as_the_closed_form_projectile(pydrake) -> None:
    from tossopt.drake import build_cell
    from tossopt.drake.stepper import Stepper

    cell = build_cell(load_robot("iiwa7"))
    stepper = Stepper(cell)
    context = stepper.plant_context
    cell.place(context, np.zeros(7))
    from pydrake.math import RigidTransform
    from pydrake.multibody.math import SpatialVelocity

    p0, v0 = np.array([2.0, 0.0, 1.0]), np.array([1.0, -0.5, 2.0])  # far from the robot
    cell.plant.SetFreeBodyPose(context, cell.ball_body, RigidTransform(p0))
    cell.plant.SetFreeBodySpatialVelocity(context, cell.ball_body, SpatialVelocity(np.zeros(3), v0))
    steps = 2000
    for _ in range(steps):
        stepper.step()
    t = steps * cell.settings.time_step
    position, velocity = cell.ball_state(context)
    gravity = np.array([0.0, 0.0, -GRAVITY])
    # Semi-implicit Euler is exact in velocity and off by g·h·t/2 in position.
    np.testing.assert_allclose(velocity, v0 + gravity * t, atol=1e-9)
    np.testing.assert_allclose(position, p0 + v0 * t + 0.5 * gravity * t**2, atol=GRAVITY * cell.settings.time_step * t)


def test_the_drake_grip_holds_the_ball_still_under_gravity(pydrake) -> None:
    from tossopt.drake import build_cell
    from tossopt.drake.gripper import DrakeGripper
    from tossopt.drake.stepper import Stepper
    from tossopt.sim import GripperSettings

    robot = load_robot("iiwa7")
    cell = build_cell(robot)
    stepper = Stepper(cell)
    context = stepper.plant_context
    q = np.array([0.0, 0.6, 0.0, -1.2, 0.0, 0.8, 0.0])  # the hand sideways: gravity pulls along the pads
    cell.place(context, q)
    for joint in cell.arm_joints:
        joint.Lock(context)
    gripper = DrakeGripper(cell, GripperSettings.from_robot_facts(robot.gripper))
    positions = []
    for k in range(3000):
        stepper.set_inputs(np.zeros(7), *gripper.update(k * 1e-4, cell.finger_positions(context)))
        stepper.step()
        rotation, origin = cell.grasp_pose(context)
        positions.append(rotation.T @ (cell.ball_state(context)[0] - origin))
    drift = np.linalg.norm(np.array(positions[-1000:]) - positions[1000], axis=1)
    assert float(np.max(drift)) < 2e-5  # 0.02 mm over the last 0.2 s of a 0.3 s hold
    assert float(np.linalg.norm(positions[-1])) < 2e-3  # and it sits where the grasp puts it


def _open_in_a_fixture(opening_start: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Grip for 0.1 s with the arm locked, then open for 50 ms: finger joints, set-points, finger contact."""
    from tossopt.drake import build_cell
    from tossopt.drake.gripper import DrakeGripper
    from tossopt.drake.stepper import Stepper
    from tossopt.sim import GripperSettings

    robot = load_robot("iiwa7")
    cell = build_cell(robot, DrakeSettings(opening_start=opening_start))
    stepper = Stepper(cell)
    context = stepper.plant_context
    cell.place(context, np.array([0.0, 0.6, 0.0, -1.2, 0.0, 0.8, 0.0]))  # gravity pulls the ball along the pads
    for joint in cell.arm_joints:
        joint.Lock(context)
    gripper = DrakeGripper(cell, GripperSettings.from_robot_facts(robot.gripper))
    fingers, setpoints, touching = [], [], []
    for k in range(1500):
        if k == 1000:
            gripper.request_open(k * 1e-4)
        position, speed, force = gripper.update(k * 1e-4, cell.finger_positions(context))
        stepper.set_inputs(np.zeros(7), position, speed, force)
        fingers.append(cell.finger_positions(context))
        setpoints.append(position)
        touching.append(cell.ball_touches(context)[0])
        stepper.step()
    return np.array(fingers)[1000:], np.array(setpoints)[1000:], np.array(touching)[1000:]


def test_the_drake_fingers_open_from_the_balls_surface_not_from_where_the_grip_pressed_them(pydrake) -> None:
    radius = load_robot("iiwa7").ball.radius
    fingers, setpoints, touching = _open_in_a_fixture("surface")
    pressed, pressed_setpoints, pressed_touching = _open_in_a_fixture("fingers")
    assert float(pressed[0].min()) < radius - 5e-4  # the 40 N grip sinks the compliant pads into the ball
    assert float(setpoints.min()) >= radius - 1e-12  # the opening never asks for a finger inside the ball
    separation, pressed_separation = int(np.argmax(~touching)), int(np.argmax(~pressed_touching))
    assert separation > 0 and pressed_separation > 0
    assert float(pressed_setpoints[pressed_separation].min()) < radius - 2e-4  # still inside as the ball leaves
    # 5 ms after the ball left, the fingers opened from its surface are further from it.
    later = float(fingers[separation + 50].min()) - radius
    pressed_later = float(pressed[pressed_separation + 50].min()) - radius
    assert later > 2 * pressed_later > 0


def test_exit_report_replays_a_throw_in_the_drake_geometry(plan, both) -> None:
    from tossopt.drake import build_cell
    from tossopt.drake.exit import exit_report

    cell = build_cell(plan.robot)
    _, context = cell.new_context()
    q = plan.trajectory.q_pre
    centre, _ = plan.robot.object_state(q, np.zeros(7))
    radius = plan.robot.ball.radius
    cell.pose(context, q, np.full(2, radius), centre)
    gaps = cell.ball_gaps(context)
    # The ball touches both finger faces and keeps 110 − 36 − 40 mm from the palm's box.
    assert gaps["wsg_left_finger"] == pytest.approx(0.0, abs=1e-9)
    assert gaps["wsg_right_finger"] == pytest.approx(0.0, abs=1e-9)
    assert gaps["wsg_body"] == pytest.approx(0.110 - 0.036 - radius, abs=1e-9)
    for result in both:
        report = exit_report(plan, result, cell)
        assert report.touched == "" and math.isnan(report.touched_at)
        assert report.closest_finger > 0 and report.finger_opening_later > 0
        assert report.separation_delay == pytest.approx(result.release_time_error)
        assert report.exit_margin == pytest.approx(plan.checks.release_exit_margin)
        # On the plan's own way out the ball is between the fingers 5 ms on: no further from the nearer one
        # than the fingers have opened (0.5 · 5 m/s² · (5 ms)²).
        assert 0 < report.planned_gap_later <= 0.5 * plan.robot.gripper["max_acceleration"] * 0.005**2 + 1e-9
        assert 0 < report.planned_share <= 1 + 1e-6


def test_the_same_plan_lands_within_a_centimetre_in_drake_and_of_mujoco(both) -> None:
    mujoco_result, drake_result = both
    assert drake_result.landed and drake_result.released
    assert drake_result.xy_error < 0.01
    assert float(np.linalg.norm(drake_result.landing[:2] - mujoco_result.landing[:2])) < 0.01
    assert abs(math.degrees(drake_result.angle_error)) < 0.5


def test_drake_throw_keeps_the_arm_on_its_reference_and_within_its_torque_limits(both) -> None:
    _, drake_result = both
    assert drake_result.tracking_error < 2e-3
    assert not drake_result.limit_violations()


def test_drake_rig_delay_is_its_own_and_the_ball_leaves_at_the_planned_instant(both) -> None:
    mujoco_result, drake_result = both
    # The compliant Drake pads let go later than MuJoCo's stiff ones: each engine's rig says so.
    assert drake_result.opening_delay > mujoco_result.opening_delay + 1e-3
    # The effective release (command + delay) is the planned one, whatever the contact ends.
    assert drake_result.open_command_time + drake_result.opening_delay == pytest.approx(
        drake_result.planned_release_time, abs=1e-4)


def test_drake_result_carries_the_drake_step_and_the_recorded_motion(both) -> None:
    _, drake_result = both
    assert drake_result.release_timestep == DrakeSettings().time_step
    steps = np.diff(drake_result.joint_times)
    np.testing.assert_allclose(steps, DrakeSettings().time_step, rtol=1e-6)
    assert drake_result.joint_positions.shape[1] == 7


def test_seed_release_in_drake_commands_on_the_grippers_20_hz_clock(plan, pydrake) -> None:
    result = simulate(plan, engine="drake", release="seed", threshold_deg=0.0)
    assert result.released and result.landed
    ticks = result.open_command_time / 0.05
    assert ticks == pytest.approx(round(ticks), abs=1e-6)
    assert math.isnan(result.opening_delay)


@pytest.mark.slow
def test_a_late_gripper_moves_the_landing_alike_in_both_engines(plan, both) -> None:
    late = Perturbation(opening_delay=0.01)
    mujoco_late, drake_late = simulate(plan, perturbation=late), simulate(plan, engine="drake", perturbation=late)
    mujoco_result, drake_result = both
    # 10 ms late at the throw's hand acceleration is several centimetres, in each engine the same way.
    shifts = [late.landing[:2] - nominal.landing[:2] for late, nominal in
              ((mujoco_late, mujoco_result), (drake_late, drake_result))]
    assert float(np.linalg.norm(shifts[0])) > 0.03
    assert float(np.linalg.norm(shifts[0] - shifts[1])) < 0.01
