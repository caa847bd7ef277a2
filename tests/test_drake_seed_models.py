"""The models of the seed's Drake cell (tossopt.drake.seed_models): the planner's URDF or the station's SDFs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tossopt import InvalidRequest, load_robot


@pytest.fixture(scope="module")
def drake_models():
    """Skip where ``drake_models`` cannot be had (Drake downloads it on first use and caches it)."""
    pytest.importorskip("pydrake")
    from pydrake.multibody.parsing import PackageMap

    try:
        PackageMap().GetPath("drake_models")
    except RuntimeError as error:
        pytest.skip(f"drake_models is not available here: {str(error).splitlines()[0]}")


def _plant(models: str):
    from pydrake.multibody.plant import MultibodyPlant

    from tossopt.drake.seed_models import add_robot, arm_joints

    robot = load_robot("iiwa7")
    plant = MultibodyPlant(1e-3)
    instances, grasp = add_robot(plant, robot, models)
    arm, fingers = arm_joints(plant, robot, instances, models)
    plant.Finalize()
    return robot, plant, grasp, arm, fingers


def test_the_station_models_hold_the_ball_where_the_planners_urdf_does(drake_models) -> None:
    from tossopt.drake.seed_throw import grasp_pose

    robot, plant, grasp, arm, _ = _plant("station")
    context = plant.CreateDefaultContext()
    for q in np.random.default_rng(7).uniform(-2.0, 2.0, (5, 7)):
        for joint, value in zip(arm, q):
            joint.set_angle(context, float(value))
        pose = plant.CalcRelativeTransform(context, plant.world_frame(), grasp)
        rotation, origin = grasp_pose(robot, q)
        # The 2020 SDF's link rotations are rounded (1.5708, 3.14159): the ball's centre within a millimetre.
        np.testing.assert_allclose(pose.translation(), origin, atol=1e-3)
        np.testing.assert_allclose(pose.rotation().matrix(), rotation, atol=1e-4)


def test_the_station_fingers_close_on_the_balls_surface_from_either_side(drake_models) -> None:
    from tossopt.drake.seed_models import finger_sides

    robot, plant, grasp, _, fingers = _plant("station")
    context = plant.CreateDefaultContext()
    inner = []
    for joint, side in zip(fingers, finger_sides("station")):
        joint.set_translation(context, side * robot.ball.radius)
        finger = plant.CalcRelativeTransform(context, grasp, joint.child_body().body_frame())
        inner.append(finger.translation()[0] - math.copysign(0.006, finger.translation()[0]))  # the 12 mm box
    np.testing.assert_allclose(inner, [-robot.ball.radius, robot.ball.radius], atol=1e-9)


def test_the_station_iiwa_is_the_2020_model_unlimited_and_without_rotor_inertia(drake_models) -> None:
    from tossopt.drake.seed_models import INERTIA_2020

    _, plant, _, arm, _ = _plant("station")
    actuators = [plant.get_joint_actuator(i) for i in plant.GetJointActuatorIndices()]
    assert len(actuators) == 9
    assert all(a.effort_limit() == math.inf and a.default_rotor_inertia() == 0.0 for a in actuators)
    for link, values in INERTIA_2020.items():
        inertia = plant.GetBodyByName(link).default_rotational_inertia()
        moments = np.diag(inertia.ShiftToCenterOfMass(plant.GetBodyByName(link).default_mass(),
                                                     -plant.GetBodyByName(link).default_com()).CopyToFullMatrix3())
        np.testing.assert_allclose(moments, values, atol=1e-9)


def test_the_station_models_are_for_the_iiwa7_only() -> None:
    pytest.importorskip("pydrake")
    from pydrake.multibody.plant import MultibodyPlant

    from tossopt.drake.seed_models import add_robot

    with pytest.raises(InvalidRequest, match="use models='urdf'"):
        add_robot(MultibodyPlant(1e-3), load_robot("panda"), "station")
