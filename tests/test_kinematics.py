import numpy as np
import pinocchio as pin
import pytest

from tossopt.kinematics import frame_kinematics
from tossopt.robot import load_robot


@pytest.fixture(scope="module", params=["iiwa7", "iiwa14"])
def setup(request):
    robot = load_robot(request.param)
    return robot, frame_kinematics(robot.model, robot.object_frame)


def test_symbolic_forward_kinematics_equals_pinocchio_to_1e12(setup):
    robot, kin = setup
    model, data = robot.model, robot.model.createData()
    rng = np.random.default_rng(1)
    for _ in range(50):
        q = rng.uniform(robot.limits.position_lower, robot.limits.position_upper)
        pin.framesForwardKinematics(model, data, q)
        placement = data.oMf[robot.object_frame_id]
        assert np.max(np.abs(np.array(kin.position(q)).ravel() - placement.translation)) < 1e-12
        assert np.max(np.abs(np.array(kin.rotation(q)) - placement.rotation)) < 1e-12


def test_symbolic_jacobian_equals_pinocchio_to_1e12(setup):
    robot, kin = setup
    model, data = robot.model, robot.model.createData()
    rng = np.random.default_rng(2)
    for _ in range(50):
        q = rng.uniform(robot.limits.position_lower, robot.limits.position_upper)
        pin.computeJointJacobians(model, data, q)
        pin.framesForwardKinematics(model, data, q)
        jac = pin.getFrameJacobian(model, data, robot.object_frame_id, pin.LOCAL_WORLD_ALIGNED)[:3]
        assert np.max(np.abs(np.array(kin.jacobian(q)) - jac)) < 1e-12


def test_jacobian_matches_finite_differences_of_the_position(setup):
    robot, kin = setup
    rng = np.random.default_rng(3)
    q = rng.uniform(-1, 1, 7)
    jac = np.array(kin.jacobian(q))
    h = 1e-6
    for i in range(7):
        e = np.zeros(7)
        e[i] = h
        fd = (np.array(kin.position(q + e)) - np.array(kin.position(q - e))).ravel() / (2 * h)
        assert np.allclose(jac[:, i], fd, atol=1e-8)


def test_centripetal_term_equals_pinocchio_classical_acceleration(setup):
    robot, kin = setup
    model, data = robot.model, robot.model.createData()
    rng = np.random.default_rng(4)
    q, dq = rng.uniform(-1, 1, 7), rng.uniform(-2, 2, 7)
    pin.forwardKinematics(model, data, q, dq, np.zeros(7))
    pin.updateFramePlacements(model, data)
    acc = pin.getFrameClassicalAcceleration(model, data, robot.object_frame_id, pin.LOCAL_WORLD_ALIGNED)
    assert np.max(np.abs(np.array(kin.centripetal(q, dq)).ravel() - acc.linear)) < 1e-12
