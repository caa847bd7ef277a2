"""The compiled inverse dynamics used by the plan checks, against Pinocchio itself."""

import numpy as np
import pinocchio as pin
import pytest

from tossopt.checks.dynamics import BLOCK, LineSamples, SampledDynamics, sampled_dynamics
from tossopt.robot import load_robot
from tossopt.trajectory import ThrowTrajectory


@pytest.mark.parametrize("name", ["iiwa7", "iiwa14"])
def test_compiled_torques_and_frame_placements_equal_pinocchio_at_random_states(name):
    robot = load_robot(name)
    dynamics = SampledDynamics(robot.model, robot.object_frame)
    rng = np.random.default_rng(3)
    n = BLOCK + 17  # more than one block, the last one partly filled
    q = rng.uniform(robot.limits.position_lower, robot.limits.position_upper, (n, 7))
    dq = rng.uniform(-1, 1, (n, 7)) * robot.limits.velocity
    ddq = rng.uniform(-1, 1, (n, 7)) * robot.limits.acceleration
    torques, positions, rotations = dynamics.evaluate(q, dq, ddq)
    data = robot.model.createData()
    for k in range(n):
        assert np.allclose(torques[k], pin.rnea(robot.model, data, q[k], dq[k], ddq[k]), rtol=0, atol=1e-10)
        placement = robot.object_placement(q[k])
        assert np.allclose(positions[k], placement.translation, atol=1e-12)
        assert np.allclose(rotations[k], placement.rotation, atol=1e-12)


def test_the_ball_mass_is_in_the_compiled_torques():
    robot = load_robot("iiwa7")
    q = np.array([[0.3, 0.8, -0.2, -1.2, 0.4, 0.9, 0.1]])
    zeros = np.zeros_like(q)
    with_ball = sampled_dynamics(robot.model, robot.object_frame).evaluate(q, zeros, zeros)[0]
    lighter = robot.model.copy()
    frame = robot.model.frames[robot.object_frame_id]
    joint = frame.parentJoint
    ball = pin.Inertia.FromSphere(robot.ball.mass, robot.ball.radius)
    lighter.inertias[joint] = lighter.inertias[joint] - frame.placement.act(ball)
    without = SampledDynamics(lighter, robot.object_frame).evaluate(q, zeros, zeros)[0]
    # Holding 28 g half a metre or more out costs A2 at least 0.1 N·m against gravity.
    assert abs(with_ball[0, 1] - without[0, 1]) > 0.1


def test_the_shared_instance_is_built_once_per_model():
    robot = load_robot("iiwa7")
    assert sampled_dynamics(robot.model, robot.object_frame) is sampled_dynamics(robot.model, robot.object_frame)


def test_a_six_joint_arm_gets_pinocchios_torques_and_placements():
    """Nothing assumes seven joints: Pinocchio's sample manipulator (six) against Pinocchio."""
    model = pin.buildSampleModelManipulator()
    dynamics = SampledDynamics(model, "effector_body")
    rng = np.random.default_rng(6)
    q, dq, ddq = (rng.uniform(-2.0, 2.0, (40, model.nq)) for _ in range(3))
    torques, positions, rotations = dynamics.evaluate(q, dq, ddq)
    data, frame = model.createData(), model.getFrameId("effector_body")
    for k in range(q.shape[0]):
        assert np.allclose(torques[k], pin.rnea(model, data, q[k], dq[k], ddq[k]), rtol=0, atol=1e-10)
        pin.framesForwardKinematics(model, data, q[k])
        assert np.allclose(positions[k], data.oMf[frame].translation, atol=1e-12)
        assert np.allclose(rotations[k], data.oMf[frame].rotation, atol=1e-12)
    q_pre, u = rng.uniform(-1.0, 1.0, model.nq), rng.uniform(-1.0, 1.0, model.nq)
    s, ds, dds = rng.uniform(0.0, 1.0, 50), rng.uniform(-2.0, 2.0, 50), rng.uniform(-9.0, 9.0, 50)
    line_torques, heights = dynamics.along_line(q_pre, u, s, ds, dds)
    for k in range(s.size):
        q_k = q_pre + s[k] * u
        assert np.allclose(line_torques[k], pin.rnea(model, data, q_k, ds[k] * u, dds[k] * u), rtol=0, atol=1e-10)
        pin.framesForwardKinematics(model, data, q_k)
        assert heights[k] == pytest.approx(data.oMf[frame].translation[2], abs=1e-12)


def test_the_line_dynamics_along_random_strokes_equal_pinocchio():
    """The checks' own evaluation: from the trajectory's path samples straight to torques and ball
    heights on the stroke's line, against ``pinocchio.rnea`` and Pinocchio's frame placement."""
    robot = load_robot("iiwa7")
    dynamics = sampled_dynamics(robot.model, robot.object_frame)
    rng = np.random.default_rng(9)
    for _ in range(6):
        q_pre = rng.uniform(robot.limits.position_lower, robot.limits.position_upper) * 0.8
        q_post = np.clip(q_pre + rng.normal(0.0, 0.8, robot.nq), robot.limits.position_lower,
                         robot.limits.position_upper)
        trajectory = ThrowTrajectory.build(q_pre, q_post, rng.uniform(0.1, 0.9), rng.uniform(0.3, 3.0), robot.limits)
        times = trajectory.times(7e-3)
        path = trajectory.sample_path(times)
        torques, heights = dynamics.along_line(trajectory.q_pre, trajectory.stroke, *path[:3])
        q, dq, ddq, _ = trajectory.sample(times)
        assert np.allclose(torques, robot.torques(q, dq, ddq), rtol=0, atol=1e-9)
        assert np.allclose(heights, [robot.object_placement(qk).translation[2] for qk in q], rtol=0, atol=1e-12)


def test_line_samples_keep_each_joints_worst_sample_and_the_paths_extremes():
    rng = np.random.default_rng(2)
    path = tuple(rng.normal(size=40) for _ in range(4))
    torques, heights, effort = rng.normal(size=(40, 3)), rng.uniform(0.1, 1.0, 40), np.array([1.0, 2.0, 0.5])
    kept = LineSamples.from_samples(path, torques, heights, effort)
    assert kept.count == 40 and kept.lowest == heights.min()
    assert list(kept.path_range) == [path[0].min(), path[0].max()]
    assert list(kept.path_peaks) == [np.abs(x).max() for x in path[1:]]
    for joint in range(3):
        worst = int(np.argmax(np.abs(torques[:, joint]) / effort[joint]))
        assert kept.peaks[joint, 0] == abs(torques[worst, joint]) / effort[joint] and kept.peaks[joint, 1] == worst
        assert list(kept.peaks[joint, 2:6]) == [x[worst] for x in path]
        assert list(kept.peaks[joint, 6:]) == list(torques[worst])
