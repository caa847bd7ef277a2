"""The compiled inverse dynamics used by the plan checks, against Pinocchio itself."""

import numpy as np
import pinocchio as pin
import pytest

import tossopt
from tossopt.dynamics import BLOCK, LineSamples, SampledDynamics, sampled_dynamics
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


def test_the_compiled_pass_over_a_trajectory_equals_the_sampled_checks():
    """The one compiled pass over a throw's 1 ms samples (times, path, torques, heights, and what
    the checks keep of them) gives the numbers NumPy sampling and the blocked line dynamics give,
    bit for bit, on strokes of every kind (a release on a sample, an uneven end)."""
    robot = load_robot("iiwa7")
    dynamics = sampled_dynamics(robot.model, robot.object_frame)
    if not dynamics.wait_compiled(900) or dynamics.along_trajectory(
            tossopt.plan((1.8, 0.6, 0.0), -0.785).trajectory, robot.limits.effort, 1e-3) is None:
        pytest.skip("no C compiler on this machine")
    rng = np.random.default_rng(9)
    for k in range(30):
        q_pre = rng.uniform(robot.limits.position_lower, robot.limits.position_upper) * 0.8
        q_post = np.clip(q_pre + rng.normal(0.0, 0.8, 7), robot.limits.position_lower, robot.limits.position_upper)
        trajectory = ThrowTrajectory.build(q_pre, q_post, rng.uniform(0.1, 0.9), rng.uniform(0.3, 3.0), robot.limits)
        dt = 1e-3 if k % 3 else trajectory.release_time / 317  # the release on a sample
        compiled = dynamics.along_trajectory(trajectory, robot.limits.effort, dt)
        path = trajectory.sample_path(trajectory.times(dt))
        torques, heights = dynamics.along_line(trajectory.q_pre, trajectory.stroke, *path[:3])
        sampled = LineSamples.from_samples(path, torques, heights, robot.limits.effort)
        assert compiled.count == sampled.count == trajectory.times(dt).size
        for field in ("path_range", "path_peaks", "lowest", "peaks"):
            assert np.array_equal(getattr(compiled, field), getattr(sampled, field)), field
