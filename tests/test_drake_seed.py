"""The seed's own Drake cell (tossopt.drake.seed_cell, seed_throw) and the Drake engine on other arms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tossopt import InvalidRequest, load_robot
from tossopt.baselines.seed_sim import plan_seed_throw


@pytest.fixture(scope="module")
def pydrake():
    return pytest.importorskip("pydrake")


@pytest.fixture(scope="module")
def seed_throw():
    return plan_seed_throw(np.array([-2.0, 2.0, 0.0]))


def test_seed_cell_options_refuse_an_unknown_choice_saying_what_is_allowed() -> None:
    from tossopt.drake.seed_cell import SeedCellOptions

    with pytest.raises(InvalidRequest, match="'wsg', 'profile'"):
        SeedCellOptions(gripper="robotiq")
    with pytest.raises(InvalidRequest, match="time_step"):
        SeedCellOptions(time_step=1.0)
    with pytest.raises(InvalidRequest, match="'urdf', 'wsg_sdf'"):
        SeedCellOptions(finger_geometry="robotiq")
    with pytest.raises(InvalidRequest, match="ball_offset must be three values within"):
        SeedCellOptions(ball_offset=(0.0, 0.02, 0.0))
    with pytest.raises(InvalidRequest, match="ball_offset"):
        SeedCellOptions(ball_offset=(0.0, 0.01))  # type: ignore[arg-type]
    with pytest.raises(InvalidRequest, match="'urdf', 'station'"):
        SeedCellOptions(models="iiwa14")
    with pytest.raises(InvalidRequest, match="gripper must be 'wsg'"):
        SeedCellOptions(models="station", gripper="profile")
    assert SeedCellOptions(ball_offset=[0, 0.01, 0]).ball_offset == (0.0, 0.01, 0.0)  # type: ignore[arg-type]


def test_the_wsg_sdf_fingers_are_its_boxes_with_their_inner_faces_where_the_urdfs_are() -> None:
    import xml.etree.ElementTree as ElementTree

    from tossopt.drake.seed_parts import WSG_SDF_FINGER_SIZE, wsg_finger_urdf

    robot = load_robot("iiwa7")
    links = {link.get("name"): link for link in ElementTree.fromstring(wsg_finger_urdf(robot)).iter("link")}
    originals = {link.get("name"): link for link in ElementTree.parse(robot.urdf_path).getroot().iter("link")}
    for name in ("wsg_left_finger", "wsg_right_finger"):
        for new, old in zip(links[name].findall("collision"), originals[name].findall("collision"), strict=True):
            size = [float(v) for v in new.find("geometry/box").get("size").split()]
            x, y, _ = (float(v) for v in new.find("origin").get("xyz").split())
            old_x = float(old.find("origin").get("xyz").split()[0])
            old_half = float(old.find("geometry/box").get("size").split()[0]) / 2
            assert size == pytest.approx(WSG_SDF_FINGER_SIZE)
            assert abs(x) - size[0] / 2 == pytest.approx(abs(old_x) - old_half, abs=1e-12)  # the inner face
            assert y + size[1] / 2 == pytest.approx(0.118, abs=1e-3)  # the SDF's fingertip, 8 mm past the ball's centre


def test_seed_command_is_the_seeds_knots_through_drakes_shape_preserving_cubic(pydrake, seed_throw) -> None:
    from tossopt.drake.seed_throw import HOLD, seed_command

    q_traj, t0 = seed_command(seed_throw)
    stroke = seed_throw.trajectory
    assert t0 == HOLD
    np.testing.assert_allclose(q_traj.value(0.0).ravel(), stroke.q_pre, atol=1e-12)
    np.testing.assert_allclose(q_traj.value(HOLD + stroke.throw_time).ravel(), stroke.q_post, atol=1e-12)
    # Mid-stroke the command is the constant-velocity line; it starts from rest (shape preserving).
    middle = HOLD + 0.5 * stroke.throw_time
    np.testing.assert_allclose(q_traj.value(middle).ravel(), stroke.q_pre + 0.5 * stroke.stroke, atol=1e-9)
    np.testing.assert_allclose(q_traj.MakeDerivative(1).value(middle).ravel(), stroke.stroke / stroke.throw_time,
                               atol=1e-9)
    np.testing.assert_allclose(q_traj.MakeDerivative(1).value(HOLD).ravel(), 0.0, atol=1e-9)


def test_the_seed_release_opens_after_the_planned_instant_later_for_a_larger_threshold(pydrake, seed_throw) -> None:
    from tossopt.drake.seed_throw import simulate_seed_drake

    results = [simulate_seed_drake(seed_throw, threshold) for threshold in (0.0, 6.0)]
    for result in results:
        assert result.released and result.landed
        assert abs(result.heading_error) < math.radians(0.1)
        assert result.xy_error < 1.5  # the seed's misses are tens of centimetres, not metres
        assert abs(result.range_error) == pytest.approx(result.xy_error, abs=1e-6)
    assert results[1].decision_delay > results[0].decision_delay > -0.01


def test_the_seed_decision_on_the_20_hz_tick_opens_no_earlier_than_straight_through(pydrake, seed_throw) -> None:
    from tossopt.drake.seed_cell import SeedCellOptions
    from tossopt.drake.seed_throw import simulate_seed_drake

    through = simulate_seed_drake(seed_throw, 3.0)
    ticked = simulate_seed_drake(seed_throw, 3.0, SeedCellOptions(command_on_tick=True))
    # On the tick the release system is read only by the hold, 20 times a second.
    assert through.decision_delay - 1e-9 <= ticked.decision_delay <= through.decision_delay + 0.05 + 1e-3
    assert ticked.landed and through.landed
    assert ticked.range_error != pytest.approx(through.range_error, abs=1e-4)


def test_the_ball_offset_seats_the_ball_there_in_the_grasp_and_moves_the_landing(pydrake, seed_throw) -> None:
    from tossopt.drake.seed_cell import SeedCellOptions
    from tossopt.drake.seed_throw import simulate_seed_drake

    nominal = simulate_seed_drake(seed_throw, 3.0)
    offset = (0.0, 0.01, -0.005)
    seated = simulate_seed_drake(seed_throw, 3.0, SeedCellOptions(ball_offset=offset))
    assert seated.landed and nominal.landed
    # The release reads the arm, not the ball: it decides at the same instant, and the ball,
    # 10 mm farther out on the same stroke, leaves faster and lands elsewhere.
    assert seated.decision_delay == pytest.approx(nominal.decision_delay, abs=1e-9)
    assert abs(seated.range_error - nominal.range_error) > 0.01
    assert seated.slip < 0.01  # it stays where it was seated


def test_the_ball_offset_is_where_the_cell_seats_the_ball_before_the_stroke(pydrake, seed_throw) -> None:
    from pydrake.systems.analysis import Simulator

    from tossopt.drake.seed_cell import SeedCellOptions, build_seed_cell
    from tossopt.drake.seed_throw import grasp_pose, seat_robot_and_ball, seed_command

    offset = np.array([0.0, -0.01, 0.01])
    q_traj, t0 = seed_command(seed_throw)
    cell = build_seed_cell(seed_throw.robot, q_traj, t0, 0.5, 0.0, SeedCellOptions(ball_offset=tuple(offset)))
    simulator = Simulator(cell.diagram)
    seat_robot_and_ball(cell, simulator.get_mutable_context(), seed_throw)
    simulator.Initialize()
    simulator.AdvanceTo(0.5)  # halfway through the hold, before the stroke
    plant_context = cell.plant.GetMyContextFromRoot(simulator.get_context())
    ball = cell.plant.EvalBodyPoseInWorld(plant_context, cell.ball_body).translation()
    rotation, origin = grasp_pose(seed_throw.robot, np.array([j.get_angle(plant_context) for j in cell.arm_joints]))
    np.testing.assert_allclose(rotation.T @ (ball - origin), offset, atol=5e-4)


def test_a_panda_plan_throws_in_the_drake_engine_with_its_own_joints_and_gripper_force(pydrake) -> None:
    import tossopt
    from tossopt.drake.cell import build_cell

    robot = load_robot("panda")
    cell = build_cell(robot)
    assert [j.name() for j in cell.arm_joints] == [f"panda_joint{k}" for k in range(1, 8)]
    assert cell.scene_options.finger_force == pytest.approx(robot.gripper.max_force)
    plan = tossopt.plan([1.5, 0.5, 0.0], robot=robot)
    result = tossopt.simulate(plan, engine="drake")
    assert result.landed
    assert result.xy_error < 0.02


@pytest.mark.parametrize("name", ["ur5", "xarm7"])
def test_an_arm_whose_urdf_fixes_its_base_to_a_world_link_throws_in_the_drake_engine(pydrake, name) -> None:
    import tossopt

    plan = tossopt.plan([1.5, 0.5, 0.0], robot=name)
    result = tossopt.simulate(plan, engine="drake")
    assert result.landed
    assert result.xy_error < 0.02


def test_the_papers_figures_are_read_from_data_with_their_source() -> None:
    from tossopt.baselines.seed_paper import paper_rows, paper_source

    rows = {r.threshold_deg: r for r in paper_rows()}
    assert sorted(rows) == [-3.0, 0.0, 3.0, 6.0]
    assert rows[3.0].rms_xy == pytest.approx(0.475) and rows[3.0].near_rms_xy == pytest.approx(0.187)
    assert rows[0.0].rms_xy == pytest.approx(0.497)
    assert "Fig. 5" in paper_source()


def test_eval_throws_the_seed_in_its_own_drake_cell_and_refuses_an_unknown_engine(pydrake, seed_throw) -> None:
    from tossopt.drake.seed_throw import SeedDrakeResult
    from tossopt.eval.run import simulate_throw

    assert isinstance(simulate_throw("seed", seed_throw, 0.0, engine="drake"), SeedDrakeResult)
    with pytest.raises(InvalidRequest, match="'mujoco', 'drake'"):
        simulate_throw("seed", seed_throw, 0.0, engine="bullet")
