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


def test_velocity_and_the_local_motion_equal_pinocchio_to_1e12(setup):
    """The velocity and centripetal acceleration carried along the chain, in the world and in the
    frame's own axes, against Pinocchio's frame velocity and classical acceleration (q̈ = 0)."""
    robot, kin = setup
    model, data = robot.model, robot.model.createData()
    rng = np.random.default_rng(5)
    frame = robot.object_frame_id
    for _ in range(20):
        q = rng.uniform(robot.limits.position_lower, robot.limits.position_upper)
        dq = rng.uniform(-robot.limits.velocity, robot.limits.velocity)
        pin.forwardKinematics(model, data, q, dq, np.zeros(model.nv))
        pin.updateFramePlacements(model, data)
        for ref, velocity, centripetal in ((pin.LOCAL_WORLD_ALIGNED, kin.velocity, kin.centripetal),
                                           (pin.LOCAL, kin.local_velocity, kin.local_centripetal)):
            v = pin.getFrameVelocity(model, data, frame, ref).linear
            a = pin.getFrameClassicalAcceleration(model, data, frame, ref).linear
            assert np.max(np.abs(np.array(velocity(q, dq)).ravel() - v)) < 1e-12
            assert np.max(np.abs(np.array(centripetal(q, dq)).ravel() - a)) < 1e-12 * (1 + np.abs(a).max())


def test_local_motion_through_a_prismatic_joint_equals_pinocchio():
    """A chain with a slide between two turning joints (and turned, offset joint placements):
    the slide's own motion and its Coriolis term are carried like Pinocchio's."""
    model = pin.Model()
    rot = pin.rpy.rpyToMatrix(0.3, -0.2, 0.5)
    j1 = model.addJoint(0, pin.JointModelRZ(), pin.SE3(rot, np.array([0.1, 0.0, 0.3])), "a")
    j2 = model.addJoint(j1, pin.JointModelPX(), pin.SE3(rot.T, np.array([0.0, 0.2, 0.1])), "b")
    j3 = model.addJoint(j2, pin.JointModelRY(), pin.SE3(rot, np.array([0.3, -0.1, 0.0])), "c")
    for j in (j1, j2, j3):
        model.appendBodyToJoint(j, pin.Inertia.Random(), pin.SE3.Identity())
    model.addFrame(pin.Frame("tip", j3, 0, pin.SE3(rot, np.array([0.0, 0.1, 0.2])), pin.FrameType.OP_FRAME))
    kin = frame_kinematics(model, "tip")
    data = model.createData()
    rng = np.random.default_rng(6)
    for _ in range(10):
        q, dq = rng.uniform(-1, 1, 3), rng.uniform(-2, 2, 3)
        pin.forwardKinematics(model, data, q, dq, np.zeros(3))
        pin.updateFramePlacements(model, data)
        tip = model.getFrameId("tip")
        assert np.max(np.abs(np.array(kin.position(q)).ravel() - data.oMf[tip].translation)) < 1e-12
        for ref, velocity, centripetal in ((pin.LOCAL_WORLD_ALIGNED, kin.velocity, kin.centripetal),
                                           (pin.LOCAL, kin.local_velocity, kin.local_centripetal)):
            v = pin.getFrameVelocity(model, data, tip, ref).linear
            a = pin.getFrameClassicalAcceleration(model, data, tip, ref).linear
            assert np.max(np.abs(np.array(velocity(q, dq)).ravel() - v)) < 1e-12
            assert np.max(np.abs(np.array(centripetal(q, dq)).ravel() - a)) < 1e-12
