"""The compiled inverse dynamics used by the plan checks, against Pinocchio itself."""

import numpy as np
import pinocchio as pin
import pytest

from tossopt.dynamics import BLOCK, SampledDynamics, sampled_dynamics
from tossopt.robot import load_robot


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
