"""The Franka Emika Panda of example-robot-data with its hand: files, limits, grasp, plan, checks, physics, playback."""

from __future__ import annotations

import importlib.metadata
import json
import math

import coal
import numpy as np
import pinocchio as pin
import pytest

import tossopt
from tossopt.checks import safety_checker
from tossopt.description import example_robot_data_dir, example_robot_file
from tossopt.robot import robots_dir

TARGET = (1.5, 0.4, 0.0)
ANGLE = math.radians(-45)


@pytest.fixture(scope="module")
def panda() -> tossopt.Robot:
    return tossopt.load_robot("panda")


@pytest.fixture(scope="module")
def panda_plan() -> tossopt.Plan:
    return tossopt.plan(TARGET, approach_angle=ANGLE, robot="panda")


def test_the_urdf_comes_from_the_installed_example_robot_data_not_a_fixed_path(panda):
    share = example_robot_data_dir()
    dist = importlib.metadata.distribution("example-robot-data")
    assert str(share).startswith(str(dist.locate_file("")))
    assert panda.srdf_path == example_robot_file("robots/panda_description/srdf/panda.srdf")
    text = panda.urdf_path.read_text()
    assert "package://" not in text and str(share) in text  # meshes resolved to the installed files


def test_a_missing_distribution_is_named_with_the_command_that_installs_it(monkeypatch):
    def missing(name):
        raise importlib.metadata.PackageNotFoundError(name)

    monkeypatch.setattr(importlib.metadata, "distribution", missing)
    with pytest.raises(tossopt.errors.RobotFilesMissing, match="pip install example-robot-data"):
        example_robot_data_dir()


def test_a_missing_file_of_the_package_names_the_file():
    with pytest.raises(tossopt.errors.RobotFilesMissing, match="robots/no_such_arm/arm.urdf"):
        example_robot_file("robots/no_such_arm/arm.urdf")


def test_limits_are_frankas_published_figures_with_a_source_for_each(panda):
    lim = panda.limits
    assert lim.n_joints == 7
    assert np.allclose(lim.position_upper, [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973])
    assert np.allclose(lim.position_lower, [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973])
    assert np.allclose(lim.velocity, [2.175] * 4 + [2.61] * 3)
    assert np.allclose(lim.acceleration, [15, 7.5, 10, 12.5, 15, 20, 20])
    assert np.allclose(lim.jerk, [7500, 3750, 5000, 6250, 7500, 10000, 10000])
    assert np.allclose(lim.effort, [87] * 4 + [12] * 3)
    entry = json.loads((robots_dir() / "limits.json").read_text())["robots"]["panda"]
    sources = entry["limits"]["datasheet"]["sources"]
    assert set(sources) == {"position", "velocity", "acceleration", "jerk", "effort"}


def test_the_urdf_ranges_agree_with_the_published_ones(panda):
    assert np.allclose(panda.model.upperPositionLimit, panda.limits.position_upper)
    assert np.allclose(panda.model.lowerPositionLimit, panda.limits.position_lower)
    assert np.allclose(panda.model.effortLimit, panda.limits.effort)


def test_the_hand_is_the_franka_hand_with_its_real_speed_and_force(panda):
    hand = panda.gripper
    assert hand.finger_joints == ("panda_finger_joint1", "panda_finger_joint2")
    assert hand.max_speed == pytest.approx(0.05)  # per finger: 0.1 m/s of width
    assert hand.max_force == pytest.approx(70.0)
    assert hand.max_speed < tossopt.load_robot("iiwa7").gripper.max_speed / 5  # far slower than the WSG 50


def test_the_ball_fits_the_hand_and_sits_between_the_pads(panda):
    """The 5 cm ball: each pad's rubber tip touches it at the grip, the palm keeps clear of it."""
    ball = panda.ball
    assert 2 * ball.radius < 2 * panda.gripper.stroke_per_finger
    full = panda.full_model
    geometry = pin.buildGeomFromUrdf(full, str(panda.urdf_path), pin.GeometryType.COLLISION)
    data, gdata = full.createData(), pin.GeometryData(geometry)
    q = panda.grip_configuration()
    q[: panda.nq] = np.clip(0.0, panda.limits.position_lower, panda.limits.position_upper)
    pin.framesForwardKinematics(full, data, q)
    pin.updateGeometryPlacements(full, data, geometry, gdata)
    centre = data.oMf[full.getFrameId(panda.object_frame)]
    sphere, placed = coal.Sphere(ball.radius), coal.Transform3s(centre.rotation, centre.translation)

    def gap(link: str) -> float:
        found = []
        for k, g in enumerate(geometry.geometryObjects):
            if full.frames[g.parentFrame].name == link:
                request, result = coal.DistanceRequest(), coal.DistanceResult()
                oMg = gdata.oMg[k]
                found.append(coal.distance(g.geometry, coal.Transform3s(oMg.rotation, oMg.translation), sphere,
                                           placed, request, result))
        return min(found)

    assert abs(gap("panda_leftfinger")) < 1e-3 and abs(gap("panda_rightfinger")) < 1e-3
    assert gap("panda_hand") > 5e-3
    # The frame's x is the closing axis (pads on either side), y points out of the palm.
    fingers = [data.oMf[full.getFrameId(n)].translation for n in ("panda_leftfinger", "panda_rightfinger")]
    assert abs(centre.rotation[:, 0] @ (fingers[0] - fingers[1])) == pytest.approx(2 * ball.radius, abs=1e-9)
    hand = data.oMf[full.getFrameId("panda_hand")].translation
    assert centre.rotation[:, 1] @ (centre.translation - hand) == pytest.approx(0.1034, abs=1e-9)


def test_from_urdf_builds_the_same_robot_from_the_packages_own_file(panda):
    from tossopt.description import Placement

    robot = tossopt.Robot.from_urdf(
        example_robot_file("robots/panda_description/urdf/panda.urdf"), limits=panda.limits, gripper=panda.gripper,
        ball=panda.ball, package_dirs=[example_robot_data_dir()], name="my_panda",
        object_placement=Placement("panda_hand", (0.0, 0.0, 0.1034), (math.pi / 2, 0.0, math.pi / 2)))
    q = np.random.default_rng(3).uniform(panda.limits.position_lower, panda.limits.position_upper)
    assert robot.object_placement(q).isApprox(panda.object_placement(q), 1e-12)
    assert np.allclose(robot.torques(q, q, q), panda.torques(q, q, q))


def test_from_urdf_says_which_frame_or_joint_is_missing(panda):
    source = example_robot_file("robots/panda_description/urdf/panda.urdf")
    with pytest.raises(tossopt.InvalidRequest, match="no frame 'ball_center'"):
        tossopt.Robot.from_urdf(source, limits=panda.limits, gripper=panda.gripper,
                                package_dirs=[example_robot_data_dir()])
    with pytest.raises(tossopt.errors.RobotFilesMissing, match="package_dirs"):
        tossopt.Robot.from_urdf(source, limits=panda.limits, gripper=panda.gripper)


def test_a_planned_throw_lands_on_the_target_by_numeric_pinocchio(panda_plan):
    robot = panda_plan.robot
    position, velocity = robot.object_state(panda_plan.release.q, panda_plan.release.dq)
    t = panda_plan.flight_time
    landing = position + velocity * t + 0.5 * np.array([0.0, 0.0, -tossopt.ballistics.GRAVITY]) * t**2
    assert np.linalg.norm(landing - np.array(TARGET)) < 1e-3
    vz = velocity[2] - tossopt.ballistics.GRAVITY * t
    assert math.degrees(math.atan2(vz, np.hypot(*velocity[:2]))) == pytest.approx(-45.0, abs=0.1)
    assert np.all(panda_plan.release.q >= robot.limits.position_lower)
    assert np.all(panda_plan.release.q <= robot.limits.position_upper)


def test_self_collision_skips_the_pairs_the_srdf_disables_and_catches_a_folded_arm(panda):
    checker = safety_checker(panda)
    checked = {frozenset(checker.pair_name(k)) for group in checker.self_groups for k in group.pairs}
    assert frozenset(("panda_link5", "panda_link7")) not in checked  # "Default" in the SRDF
    assert frozenset(("panda_link2", "panda_link6")) in checked or frozenset(("panda_link1", "panda_link6")) in checked
    rng = np.random.default_rng(0)
    distances = [checker.self_distance(rng.uniform(panda.limits.position_lower, panda.limits.position_upper))[0]
                 for _ in range(200)]
    assert min(distances) < 0.0 < max(distances)  # convex hulls: signed distances, and some poses collide


def test_the_simulated_throw_lands_within_a_centimetre_with_the_hands_force(panda_plan):
    from tossopt.sim.rollout import scene_for
    from tossopt.sim.scene import SceneOptions

    scene = scene_for(panda_plan.robot, SceneOptions.for_robot(panda_plan.robot))
    assert np.allclose(scene.model.actuator_forcerange[scene.finger_actuators], [[-70.0, 70.0]] * 2)
    result = tossopt.simulate(panda_plan)
    assert result.landed and result.xy_error < 0.01
    assert result.limit_violations() == []


def test_the_playback_file_stays_under_three_megabytes(panda_plan, tmp_path):
    from tossopt.viz import save_html

    path = save_html(panda_plan, tmp_path / "panda.html")
    assert path.stat().st_size <= 3_000_000


def test_the_command_line_throws_with_the_panda(tmp_path, capsys):
    from tossopt.cli import main

    html = tmp_path / "panda.html"
    assert main(["throw", "1.5", "0.4", "0", "--approach-deg", "-45", "--robot", "panda", "--html", str(html)]) == 0
    out = capsys.readouterr().out
    assert "panda" in out and html.is_file()


def test_a_seed_profile_is_the_datasheets_ranges_with_relaxed_rates():
    seed = tossopt.load_robot("panda", "seed").limits
    data = tossopt.load_robot("panda").limits
    assert "NOT PHYSICAL" in seed.note
    assert np.array_equal(seed.position_lower, data.position_lower)
    assert np.all(seed.velocity > data.velocity)
