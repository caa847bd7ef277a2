import json
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import tossopt
from tossopt.robot import load_robot, robots_dir

CHECKOUT = Path(__file__).resolve().parents[1]
"""The source checkout these tests belong to (the package itself may be installed elsewhere)."""
GENERATOR = CHECKOUT / "scripts" / "make_robots.py"


def test_robot_files_are_what_the_generator_writes():
    import importlib.util

    spec = importlib.util.spec_from_file_location("make_robots", GENERATOR)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    for name, text in module.render().items():
        assert (robots_dir() / name).read_text() == text, f"{name} is stale: run scripts/make_robots.py"


@pytest.mark.parametrize("name", ["iiwa7", "iiwa14"])
def test_urdf_limits_agree_with_limits_json(name):
    robot = load_robot(name)
    facts = json.loads((robots_dir() / "limits.json").read_text())["robots"][name]["limits"]["datasheet"]
    model = robot.model
    assert np.allclose(model.velocityLimit, facts["velocity"])
    assert np.allclose(model.effortLimit, facts["effort"])
    assert np.allclose(model.upperPositionLimit, facts["position_upper"])


def test_iiwa7_datasheet_limits_are_the_real_ones():
    lim = load_robot("iiwa7").limits
    assert np.allclose(np.degrees(lim.velocity), [98, 98, 100, 130, 140, 180, 180])
    assert np.allclose(lim.effort, [176, 176, 110, 110, 110, 40, 40])
    assert np.allclose(np.degrees(lim.position_upper), [170, 120, 170, 120, 170, 120, 175], atol=1e-4)


def test_ball_centre_sits_on_the_tool_axis_at_the_seed_offset():
    robot = load_robot("iiwa7")
    placement = robot.object_placement(np.zeros(7))
    # A7 at 1.2205 m, gripper 0.114 m along link 7, ball 0.11 m along the gripper's approach axis.
    assert np.allclose(placement.translation, [0, 0, 1.2205 + 0.114 + 0.11], atol=1e-12)
    # Gripper +y (approach) is world +z at q = 0; fingers close along world y.
    assert np.allclose(placement.rotation[:, 1], [0, 0, 1], atol=1e-12)
    assert np.allclose(placement.rotation[:, 0], [0, 1, 0], atol=1e-12)


def test_planning_model_carries_the_ball_mass():
    robot = load_robot("iiwa7")
    full_mass = sum(i.mass for i in robot.full_model.inertias)
    assert sum(i.mass for i in robot.model.inertias) == pytest.approx(full_mass + robot.ball.mass)


def test_iiwa14_has_the_longer_upper_arm():
    z7 = load_robot("iiwa7").object_placement(np.zeros(7)).translation[2]
    z14 = load_robot("iiwa14").object_placement(np.zeros(7)).translation[2]
    assert z14 - z7 == pytest.approx((0.2025 + 0.2045 + 0.1845) - (0.183 + 0.184 + 0.184), abs=1e-12)


@pytest.mark.parametrize("name,limits", [("iiwa9", "datasheet"), ("iiwa7", "fast"), ("", "seed")])
def test_unknown_names_raise_a_typed_error_naming_the_choices(name, limits):
    with pytest.raises(tossopt.UnknownRobot, match="choose one of"):
        load_robot(name, limits)


def test_seed_profile_is_documented_as_not_physical():
    lim = load_robot("iiwa7", "seed").limits
    assert "NOT PHYSICAL" in lim.note
    assert np.all(lim.velocity > load_robot("iiwa7").limits.velocity)


def test_gravity_torque_at_the_horizontal_arm_is_within_the_effort_limits():
    robot = load_robot("iiwa7")
    q = np.array([0, math.pi / 2, 0, 0, 0, 0, 0])
    tau = pin.rnea(robot.model, robot.model.createData(), q, np.zeros(7), np.zeros(7))
    assert np.all(np.abs(tau) <= robot.limits.effort)
    assert abs(tau[1]) > 50  # a real arm's weight, not a placeholder


def test_gripper_geometry_in_limits_json_matches_the_urdf_generator():
    import importlib.util

    spec = importlib.util.spec_from_file_location("make_robots", GENERATOR)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    gripper = load_robot().gripper
    palm, finger = gripper["palm_box"], gripper["finger_box"]
    assert palm["center"][1] == pytest.approx(-module.OBJECT_Y)
    assert np.allclose(palm["half_size"], np.array(module.PALM_SIZE) / 2)
    assert finger["center_y"] == pytest.approx(module.FINGER_BASE_Y + module.FINGER_SIZE[1] / 2 - module.OBJECT_Y)
    assert np.allclose(finger["half_size"], np.array(module.FINGER_SIZE) / 2)


def test_an_installed_package_finds_its_robot_files(tmp_path):
    """Build a wheel-like install in a temporary folder and import it from elsewhere."""
    import shutil
    import subprocess
    import sys

    root = CHECKOUT
    target = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q",
                    "--target", str(target), str(root)], check=True, capture_output=True, timeout=300)
    code = "import tossopt.robot as r; print(r.robots_dir()); r.load_robot('iiwa7')"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path,
                         env={"PYTHONPATH": str(target), "PATH": "/usr/bin:/bin"}, timeout=120)
    assert out.returncode == 0, out.stderr
    assert str(target) in out.stdout
    shutil.rmtree(target)


def test_many_threads_get_the_same_kinematics_and_torques_as_one():
    """Each thread fills a Pinocchio workspace of its own: eight threads at once agree with one."""
    import sys
    from concurrent.futures import ThreadPoolExecutor

    robot = load_robot("iiwa7")
    rng = np.random.default_rng(11)
    states = [tuple(rng.uniform(-1.0, 1.0, (3, 7))) for _ in range(64)]

    def evaluate(state):
        q, dq, ddq = state
        position, velocity = robot.object_state(q, dq)
        return np.concatenate([position, velocity, robot.torques(q, dq, ddq)[0], robot.object_placement(q).translation])

    alone = [evaluate(state) for state in states]
    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)  # threads take turns between almost every two calls
    try:
        with ThreadPoolExecutor(8) as pool:
            together = list(pool.map(evaluate, states * 20))
    finally:
        sys.setswitchinterval(interval)
    assert all(np.array_equal(a, b) for a, b in zip(together, alone * 20))


def test_a_pickled_robot_gets_a_workspace_of_its_own():
    import pickle

    robot = load_robot("iiwa7")
    again = pickle.loads(pickle.dumps(robot))
    q = np.array([0.3, 0.8, -0.2, -1.2, 0.4, 0.9, 0.1])
    assert np.array_equal(again.object_state(q, q)[1], robot.object_state(q, q)[1])
    assert again._data is not robot._data


def test_threads_loading_a_robot_at_once_get_the_same_one():
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(8) as pool:
        robots = list(pool.map(lambda _: load_robot("iiwa14", "seed"), range(16)))
    assert all(robot is robots[0] for robot in robots)


def _six_joint_limits(**changes):
    values = {"position_lower": [-2.9] * 6, "position_upper": [2.9] * 6, "velocity": [2.0] * 6,
              "acceleration": [10.0] * 6, "jerk": [500.0] * 6, "effort": [50.0] * 6}
    return tossopt.Limits(**(values | changes))


def test_limits_take_any_number_of_joints_one_value_per_joint_in_each():
    limits = _six_joint_limits()
    assert limits.n_joints == 6 and limits.velocity.shape == (6,) and not limits.velocity.flags.writeable
    with pytest.raises(tossopt.InvalidRequest, match="one value per joint, got 6 for position_lower.* 7 for jerk"):
        _six_joint_limits(jerk=[500.0] * 7)
    for bad in ([], [[2.0] * 6], [2.0] * 5 + [math.nan]):
        with pytest.raises(tossopt.InvalidRequest, match="velocity must be one finite number per joint"):
            _six_joint_limits(velocity=bad)
    with pytest.raises(tossopt.InvalidRequest, match=r"position_lower must lie below position_upper \(not at A3\)"):
        _six_joint_limits(position_lower=[-2.9, -2.9, 3.0, -2.9, -2.9, -2.9])
    with pytest.raises(tossopt.InvalidRequest, match="effort must be positive"):
        _six_joint_limits(effort=[50.0] * 5 + [0.0])


def test_a_robot_whose_limits_are_not_for_its_joints_is_refused():
    from dataclasses import replace

    robot = load_robot("iiwa7")
    with pytest.raises(tossopt.InvalidRequest, match="give 6 values per joint, but robot 'iiwa7' has 7 joints"):
        replace(robot, limits=_six_joint_limits())
