"""The robot models the seed's cell is built from: the planner's URDF, or the station's own iiwa 7 and WSG 50.

:class:`tossopt.drake.seed_cell.SeedCellOptions` names them: ``models="urdf"`` (the default) loads
the planner's URDF (its link inertias are estimates from solid cylinders and boxes);
``models="station"`` loads the models the seed's ``ManipulationStation`` loaded, from Drake's
``drake_models`` package (Drake downloads it on first use and keeps it in its cache):

* ``iiwa_description/sdf/iiwa7_no_collision.sdf`` as Drake shipped it in 2020, in its own tree:
  the same links and masses, but without the reflected rotor inertia added since (gear ratio 160,
  a few kg·m² seen at each joint), with links 2 and 4's inertia about their y and z axes as they
  were then (:data:`INERTIA_2020`), and without effort limits (the seed's Drake ignored them).
* ``wsg_50_description/sdf/schunk_wsg_50_no_tip.sdf`` (unchanged since): its finger boxes
  (12 × 82 × 20 mm), its joint convention (the left finger opens along −x), and its inertias
  (0.16 kg·m² about every axis for each 50 g finger, 0.163 for the 0.99 kg body).

The WSG is welded to link 7 as the station welded it, and the ball's frame is placed where the
planner's URDF has it, so the seed's planner and release read the same kinematics.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InvalidRequest
from ..robot import Robot
from .seed_parts import wsg_finger_urdf

MODELS = ("urdf", "station")
"""``"urdf"``: the planner's URDF. ``"station"``: the station's iiwa 7 and WSG 50 SDFs, as of 2020."""
IIWA_URL = "package://drake_models/iiwa_description/sdf/iiwa7_no_collision.sdf"
WSG_URL = "package://drake_models/wsg_50_description/sdf/schunk_wsg_50_no_tip.sdf"
STATION_FINGERS = ("left_finger_sliding_joint", "right_finger_sliding_joint")
"""The WSG SDF's finger joints; the left one opens towards negative values."""
INERTIA_2020 = {"iiwa_link_2": (0.0170, 0.0162, 0.0061), "iiwa_link_4": (0.017, 0.0162, 0.0061)}
"""(ixx, iyy, izz) [kg·m²] of the links whose inertia the model has changed since 2020 (its iyy and
izz were exchanged later); the other links are as they were."""
WSG_ROTATION = (math.pi / 2, 0.0, math.pi / 2)
"""The station's weld of the WSG's body to link 7: roll, pitch, yaw [rad], 0.114 m along link 7's z."""
WSG_OFFSET = 0.114


def iiwa7_sdf_2020(package_map: Any) -> str:
    """The text of ``iiwa7_no_collision.sdf`` as of 2020, from the package map's ``drake_models``."""
    text = Path(package_map.ResolveUrl(IIWA_URL)).read_text()
    text = re.sub(r"\s*<drake:(rotor_inertia|gear_ratio)>[^<]*</drake:\1>", "", text)
    for link, values in INERTIA_2020.items():
        start = text.index(f"<link name=\"{link}\">")
        end = text.index("</inertia>", start)
        block = text[start:end]
        for axis, value in zip(("ixx", "iyy", "izz"), values):
            block = re.sub(rf"<{axis}>[^<]*</{axis}>", f"<{axis}>{value}</{axis}>", block)
        text = text[:start] + block + text[end:]
    return text


def root_body(plant: Any, instance: Any) -> Any:
    """The body of ``instance`` that no joint of it moves (the arm's base)."""
    children = {plant.get_joint(j).child_body().index() for j in plant.GetJointIndices(instance)}
    return next(plant.get_body(b) for b in plant.GetBodyIndices(instance) if b not in children)


def add_robot(plant: Any, robot: Robot, models: str, finger_geometry: str = "urdf") -> tuple[list[Any], Any]:
    """Add the arm and its gripper to ``plant``, its base welded to the world, every actuator unlimited.

    Returns:
        The model instances (the arm's first) and the ball's frame (the grasp frame).
    """
    from pydrake.math import RigidTransform, RollPitchYaw
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.tree import FixedOffsetFrame

    parser = Parser(plant)
    if models == "urdf":
        if finger_geometry == "urdf":
            instance = parser.AddModels(Path(robot.urdf_path))[0]
        else:
            instance = parser.AddModelsFromString(wsg_finger_urdf(robot), "urdf")[0]
        plant.WeldFrames(plant.world_frame(), root_body(plant, instance).body_frame())
        return [instance], plant.GetFrameByName(robot.object_frame, instance)
    if models != "station":
        raise InvalidRequest(f"models must be one of {', '.join(map(repr, MODELS))}, got {models!r}")
    if robot.name != "iiwa7":
        raise InvalidRequest(f"models='station' loads the station's iiwa 7 and WSG 50; {robot.name} is not "
                             "that arm: use models='urdf'")
    arm = parser.AddModelsFromString(iiwa7_sdf_2020(parser.package_map()), "sdf")[0]
    add_models: Any = parser.AddModels
    wsg = add_models(url=WSG_URL)[0]
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("iiwa_link_0", arm))
    body = plant.GetFrameByName("body", wsg)
    mount: Any = np.array([0.0, 0.0, WSG_OFFSET])
    plant.WeldFrames(plant.GetFrameByName("iiwa_link_7", arm), body,
                     RigidTransform(RollPitchYaw(*WSG_ROTATION).ToRotationMatrix(), mount))
    placement: Any = np.asarray(_object_in_gripper(robot))
    grasp = plant.AddFrame(FixedOffsetFrame(robot.object_frame, body, RigidTransform(placement)))
    plant.RemoveAllJointActuatorEffortLimits()
    return [arm, wsg], grasp


def _object_in_gripper(robot: Robot) -> np.ndarray:
    """The ball's centre in the gripper body's frame [m] (3,), from the planner's URDF (the seed's 0.11 m along y)."""
    import pinocchio as pin

    model = robot.model
    data = model.createData()
    q: Any = pin.neutral(model)
    pin.framesForwardKinematics(model, data, q)
    ball = data.oMf[robot.object_frame_id]
    gripper = data.oMf[model.getFrameId(robot.gripper.links[0])]
    return np.asarray(gripper.actInv(ball).translation)


def arm_joints(plant: Any, robot: Robot, instances: list[Any], models: str) -> tuple[tuple[Any, ...], tuple[Any, ...]]:
    """The arm's joints (in the planner's order) and the two finger joints of a robot :func:`add_robot` added."""
    arm = tuple(plant.GetJointByName(name, instances[0]) for name in list(robot.model.names)[1:])
    names = robot.gripper["finger_joints"] if models == "urdf" else STATION_FINGERS
    fingers = tuple(plant.GetJointByName(name, instances[-1]) for name in names)
    return arm, fingers


def controller_plant(robot: Robot, grip: float, models: str) -> Any:
    """The arm with its fingers welded shut on the ball's width: the inverse-dynamics model (the station's
    controller plant, which did not know the ball)."""
    from pydrake.multibody.plant import MultibodyPlant

    plant = MultibodyPlant(0.0)
    instances, _ = add_robot(plant, robot, models)
    arm, fingers = arm_joints(plant, robot, instances, models)
    for joint, side in zip(fingers, finger_sides(models)):
        weld_closed(plant, joint, side * grip)
    if models == "urdf":
        for joint in arm:
            plant.AddJointActuator(f"{joint.name()}_motor", joint, math.inf)
    plant.Finalize()
    return plant


def finger_sides(models: str) -> tuple[float, float]:
    """The signs of the finger joints' values when the fingers close on a ball: (left, right)."""
    return (1.0, 1.0) if models == "urdf" else (-1.0, 1.0)


def weld_closed(plant: Any, joint: Any, value: float) -> None:
    """Replace a prismatic ``joint`` (and its actuator) by a weld at ``value`` [m] along its axis."""
    from pydrake.math import RigidTransform

    prismatic: Any = joint
    for index in plant.GetJointActuatorIndices():
        if plant.get_joint_actuator(index).joint().index() == joint.index():
            plant.RemoveJointActuator(plant.get_joint_actuator(index))
    parent, child = joint.frame_on_parent(), joint.frame_on_child()
    offset: Any = value * np.asarray(prismatic.translation_axis())
    plant.RemoveJoint(joint)
    plant.WeldFrames(parent, child, RigidTransform(offset))
