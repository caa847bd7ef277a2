"""Every shipped arm plans, checks, simulates and plays back; the assumed limits follow their stated rule."""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from PIL import Image
from scipy.stats import qmc

import tossopt
from tossopt.gripper import Gripper
from tossopt.robot import ROBOT_NAMES, robots_dir

NEW_ARMS = ("panda", "ur5", "xarm7")
CHECKOUT = Path(__file__).resolve().parents[1]


def facts() -> dict:
    return json.loads((robots_dir() / "limits.json").read_text())


@pytest.mark.parametrize("name", NEW_ARMS)
def test_each_arm_is_a_shipped_name_with_the_grasp_convention(name):
    assert name in ROBOT_NAMES
    robot = tossopt.load_robot(name)
    assert robot.nq == (6 if name == "ur5" else 7)
    assert isinstance(robot.gripper, Gripper)
    # The ball frame's x is the closing axis: the two finger joints move the pads along it.
    full, data = robot.full_model, robot.full_model.createData()
    q = robot.grip_configuration()
    pin.framesForwardKinematics(full, data, q)
    centre = data.oMf[full.getFrameId(robot.object_frame)]
    for joint in robot.gripper.finger_joints:
        jid = full.getJointId(joint)
        dq = np.zeros(full.nv)
        dq[full.joints[jid].idx_v] = 1.0
        pin.forwardKinematics(full, data, q, dq)
        axis = data.oMi[jid].rotation @ pin.getVelocity(full, data, jid).linear
        assert abs(abs(axis @ centre.rotation[:, 0]) - 1.0) < 1e-9


@pytest.mark.parametrize("name", NEW_ARMS)
def test_every_profile_names_a_source_for_each_limit(name):
    datasheet = facts()["robots"][name]["limits"]["datasheet"]
    assert set(datasheet["sources"]) == {"position", "velocity", "acceleration", "jerk", "effort"}
    for key, text in datasheet["sources"].items():
        if name != "panda" and key in ("acceleration", "jerk"):
            assert "ASSUMED" in text  # neither maker publishes them


@pytest.mark.parametrize("name", ["ur5", "xarm7"])
def test_assumed_accelerations_follow_the_torque_rule_stated_beside_them(name):
    """(effort − |gravity|) / M_jj at its worst over the ranges, capped at 20 rad/s², rounded down."""
    robot = tossopt.load_robot(name)
    model, data = robot.model, robot.model.createData()
    points = qmc.Sobol(model.nq, seed=0).random(4096)
    qs = robot.limits.position_lower + points * (robot.limits.position_upper - robot.limits.position_lower)
    inertia = np.max([np.diag(pin.crba(model, data, q)) for q in qs], axis=0)
    gravity = np.max([np.abs(pin.computeGeneralizedGravity(model, data, q)) for q in qs], axis=0)
    expected = np.floor(np.minimum((robot.limits.effort - gravity) / inertia, 20.0) * 10) / 10
    assert np.allclose(robot.limits.acceleration, expected)
    assert np.allclose(robot.limits.jerk, 10 * robot.limits.acceleration)


def test_the_ur5_carries_the_projects_wsg50_like_gripper():
    ur5 = tossopt.load_robot("ur5")
    assert ur5.gripper == tossopt.load_robot("iiwa7").gripper
    assert ur5.full_model.existFrame("wsg_body") and ur5.full_model.nq == 8


@pytest.mark.parametrize("name", ["ur5", "xarm7"])
def test_a_throw_plans_lands_and_simulates_within_a_centimetre(name):
    plan = tossopt.plan((1.5, 0.4, 0.0), approach_angle=math.radians(-45), robot=name)
    position, velocity = plan.robot.object_state(plan.release.q, plan.release.dq)
    t = plan.flight_time
    landing = position + velocity * t + np.array([0.0, 0.0, -0.5 * tossopt.ballistics.GRAVITY]) * t**2
    assert np.linalg.norm(landing - [1.5, 0.4, 0.0]) < 1e-3
    result = tossopt.simulate(plan)
    assert result.landed and result.xy_error < 0.01
    assert result.limit_violations() == []


def test_a_users_urdf_with_a_mounted_gripper_loads_by_path(tmp_path):
    """The bring-your-own path: a URDF file, its limits and gripper as plain mappings."""
    ur5 = tossopt.load_robot("ur5")
    copy = tmp_path / "my_arm.urdf"
    copy.write_text(ur5.urdf_path.read_text())
    limits = {k: getattr(ur5.limits, k) for k in ("position_lower", "position_upper", "velocity", "acceleration",
                                                  "jerk", "effort")}
    robot = tossopt.Robot.from_urdf(copy, limits=limits, gripper=dict(ur5.gripper), ball=ur5.ball)
    assert robot.name == "my_arm" and robot.nq == 6
    q = np.linspace(-1, 1, 6)
    assert robot.object_placement(q).isApprox(ur5.object_placement(q), 1e-12)


def test_limits_for_another_number_of_joints_are_refused():
    ur5 = tossopt.load_robot("ur5")
    seven = tossopt.load_robot("panda").limits
    with pytest.raises(tossopt.InvalidRequest, match="6 joints"):
        tossopt.Robot.from_urdf(ur5.urdf_path, limits=seven, gripper=ur5.gripper)


def _screenshot(html: Path, out: Path) -> np.ndarray:
    with tempfile.TemporaryDirectory() as profile:
        subprocess.run(["chromium", "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                        "--disable-component-update", "--disable-sync", "--no-first-run",
                        f"--user-data-dir={profile}", "--enable-unsafe-swiftshader", "--window-size=800,600",
                        "--virtual-time-budget=2500", f"--screenshot={out}", html.as_uri()],
                       capture_output=True, timeout=120, check=False)
    return np.asarray(Image.open(out).convert("HSV"), dtype=float) / 255


@pytest.mark.slow
@pytest.mark.parametrize("name", NEW_ARMS)
def test_a_browser_renders_each_arms_playback(name, tmp_path):
    """The self-contained playback of each arm is drawn: light, unsaturated robot pixels on meshcat's blue."""
    if shutil.which("chromium") is None:
        pytest.skip("chromium is not installed (apt-get install -y chromium)")
    from tossopt.viz import save_html

    plan = tossopt.plan((1.5, 0.4, 0.0), approach_angle=math.radians(-45), robot=name)
    html = save_html(plan, tmp_path / f"{name}.html")
    assert html.stat().st_size <= 3_000_000
    hsv = _screenshot(html, tmp_path / f"{name}.png")
    robot_like = (hsv[..., 1] < 0.15) & (hsv[..., 2] > 0.55)
    assert robot_like.mean() > 0.01
