"""The Drake cell: the planner's own URDF in a discrete ``MultibodyPlant``, the fingers' servos, a free ball.

Built from the same URDF as the Pinocchio model and the MuJoCo scene (``Robot.urdf_path``), its
base welded to the world. What the URDF cannot say is added as in the MuJoCo scene
(:mod:`tossopt.sim.scene`): an actuator on each arm joint (torque, clipped by the arm controller
at the effort limits under ``"datasheet"``); on each finger a force-limited PD servo, stiffness,
damping and force limit those of the MuJoCo scene's servo (SAP integrates it implicitly, as
MuJoCo does); the two fingers coupled like the WSG 50's belt (a SAP coupler constraint); the ball
a free body. Only the ball collides with the robot, and there is no floor.

There is no grip lock: MuJoCo needs one because its velocity-level friction lets a held ball
drift, while SAP's friction holds the grasped ball at this cell's 0.1 ms step.

:func:`build_cell` is the one place that imports pydrake's plant; the rest of the engine
reads the :class:`DrakeCell`.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..ballistics import GRAVITY
from ..errors import EngineUnavailable
from ..robot import Robot
from ..sim.scene import SceneOptions, arm_joint_names
from .settings import DrakeSettings


def require_drake() -> None:
    """Import pydrake, or raise :class:`~tossopt.errors.EngineUnavailable` saying how to install it."""
    try:
        import pydrake.multibody.plant  # noqa: F401
    except ImportError as exc:
        raise EngineUnavailable(
            "engine='drake' needs Drake's Python bindings (pydrake), which are not installed: "
            "pip install 'tossopt[drake]' (or pip install drake), or use engine='mujoco'") from exc


@dataclass(frozen=True, eq=False)
class DrakeCell:
    """A built Drake diagram (plant and scene graph) and what the controllers need of it.

    Attributes:
        robot: the planner's robot. settings: the physics options. scene_options: the finger
            servo's stiffness, damping and force limit (those of the MuJoCo scene).
        diagram, plant, scene_graph: the pydrake systems.
        robot_instance: the robot's model instance. ball_body: the ball's rigid body.
        arm_joints, finger_joints: the joints, in the planner's order. grasp_frame: the
            ``ball_center`` frame. finger_bodies: indices of the two finger bodies.
        ball_geometry: the ball's collision geometry id. finger_geometries: the fingers'.
        torque_limited: whether the arm's torques are clipped at ``robot.limits.effort``.
    """

    robot: Robot
    settings: DrakeSettings
    scene_options: SceneOptions
    diagram: Any
    plant: Any
    scene_graph: Any
    robot_instance: Any
    ball_body: Any
    arm_joints: tuple[Any, ...]
    finger_joints: tuple[Any, ...]
    grasp_frame: Any
    finger_bodies: tuple[Any, ...]
    ball_geometry: Any
    finger_geometries: frozenset[Any]
    torque_limited: bool

    def __repr__(self) -> str:
        return f"DrakeCell({self.robot.name}, {self.robot.limits.name} limits, {self.settings.describe()})"

    def new_context(self) -> tuple[Any, Any]:
        """A fresh diagram context and the plant's context inside it."""
        context = self.diagram.CreateDefaultContext()
        return context, self.plant.GetMyMutableContextFromRoot(context)

    def place(self, plant_context: Any, q: np.ndarray) -> None:
        """The arm at rest at ``q`` (n,) [rad], the fingers on the ball, the ball in the grasp."""
        plant = self.plant
        for joint, value in zip(self.arm_joints, q):
            joint.set_angle(plant_context, float(value))
            joint.set_angular_rate(plant_context, 0.0)
        for joint in self.finger_joints:
            joint.set_translation(plant_context, self.robot.ball.radius)
            joint.set_translation_rate(plant_context, 0.0)
        pose = plant.CalcRelativeTransform(plant_context, plant.world_frame(), self.grasp_frame)
        plant.SetFreeBodyPose(plant_context, self.ball_body, pose)
        plant.SetFreeBodySpatialVelocity(plant_context, self.ball_body, _zero_velocity())

    def pose(self, plant_context: Any, q: np.ndarray, fingers: np.ndarray, ball_position: np.ndarray) -> None:
        """A recorded configuration, at rest: arm ``q`` (n,) [rad], ``fingers`` (2,) [m], the ball's centre (3,) [m].

        For looking at a recorded state again (:meth:`ball_gaps`), whichever engine recorded it.
        """
        for joint, value in zip(self.arm_joints, q):
            joint.set_angle(plant_context, float(value))
        for joint, value in zip(self.finger_joints, fingers):
            joint.set_translation(plant_context, float(value))
        from pydrake.math import RigidTransform

        translation: Any = np.asarray(ball_position, dtype=float)
        self.plant.SetFreeBodyPose(plant_context, self.ball_body, RigidTransform(translation))

    def ball_gaps(self, plant_context: Any, max_distance: float = 0.05) -> dict[str, float]:
        """The ball's signed distance [m] to each robot body within ``max_distance`` (negative: penetration).

        Drake's own sphere–box and sphere–cylinder distances, per body name (the nearest of its geometries).
        """
        query = self.plant.get_geometry_query_input_port().Eval(plant_context)
        inspector = query.inspector()
        gaps: dict[str, float] = {}
        for pair in query.ComputeSignedDistancePairwiseClosestPoints(max_distance):
            if self.ball_geometry not in (pair.id_A, pair.id_B):
                continue
            partner = pair.id_B if pair.id_A == self.ball_geometry else pair.id_A
            name = self.plant.GetBodyFromFrameId(inspector.GetFrameId(partner)).name()
            gaps[name] = min(gaps.get(name, math.inf), float(pair.distance))
        return gaps

    def arm_state(self, plant_context: Any) -> tuple[np.ndarray, np.ndarray]:
        """Arm joint positions (n,) [rad] and velocities (n,) [rad/s]."""
        q = np.array([j.get_angle(plant_context) for j in self.arm_joints])
        dq = np.array([j.get_angular_rate(plant_context) for j in self.arm_joints])
        return q, dq

    def finger_positions(self, plant_context: Any) -> np.ndarray:
        """The two finger joint values (2,) [m]."""
        return np.array([j.get_translation(plant_context) for j in self.finger_joints])

    def ball_state(self, plant_context: Any) -> tuple[np.ndarray, np.ndarray]:
        """The ball centre's world position (3,) [m] and velocity (3,) [m/s]."""
        pose = self.plant.EvalBodyPoseInWorld(plant_context, self.ball_body)
        velocity = self.plant.EvalBodySpatialVelocityInWorld(plant_context, self.ball_body)
        return np.array(pose.translation()), np.array(velocity.translational())

    def grasp_pose(self, plant_context: Any) -> tuple[np.ndarray, np.ndarray]:
        """The grasp frame's world rotation (3, 3) and origin (3,) [m]."""
        pose = self.plant.CalcRelativeTransform(plant_context, self.plant.world_frame(), self.grasp_frame)
        return np.array(pose.rotation().matrix()), np.array(pose.translation())

    def ball_touches(self, plant_context: Any) -> tuple[bool, bool]:
        """Whether the ball penetrates (a finger, any other robot geometry) in the current state."""
        query = self.plant.get_geometry_query_input_port().Eval(plant_context)
        on_finger = other = False
        for pair in query.ComputePointPairPenetration():
            if self.ball_geometry not in (pair.id_A, pair.id_B):
                continue
            partner = pair.id_B if pair.id_A == self.ball_geometry else pair.id_A
            if partner in self.finger_geometries:
                on_finger = True
            else:
                other = True
        return on_finger, other


DRAKE_MESHES = (".obj", ".vtk", ".gltf")
"""Mesh files Drake can make collision geometry from; a URDF's other collision meshes are left out."""


def urdf_for_drake(robot: Robot) -> str:
    """The robot's URDF text for Drake: no visuals, none of the collision meshes Drake cannot read,
    no ``<transmission>`` (the cell adds one actuator per arm joint and finger itself; the UR5's
    and xArm 7's URDFs declare one per arm joint, which Drake would add as well), and no joint
    ``<dynamics>`` (damping and friction, simulator tuning in the xArm 7's URDF, 10 N·m·s/rad on
    its shoulder, are not in the planner's model, whose torques the controller commands: the
    MuJoCo scene leaves them out too; with them an xArm 7 throw landed 4.8 cm off in Drake).

    Only the ball collides with the robot, and the fingers' pads are boxes on every shipped arm, so
    what is left out (e.g. the Panda's STL links) is arm and palm geometry the ball does not reach
    in a throw. The Drake cells draw nothing, and Drake parses no relative path from a string.
    """
    import xml.etree.ElementTree as ElementTree

    root = ElementTree.parse(robot.urdf_path).getroot()
    for transmission in list(root.findall("transmission")):
        root.remove(transmission)
    for joint in root.iter("joint"):
        for dynamics in list(joint.findall("dynamics")):
            joint.remove(dynamics)
    for link in root.iter("link"):
        for visual in list(link.findall("visual")):
            link.remove(visual)
        for collision in list(link.findall("collision")):
            mesh = collision.find("geometry/mesh")
            if mesh is not None and not str(mesh.get("filename", "")).lower().endswith(DRAKE_MESHES):
                link.remove(collision)
    return ElementTree.tostring(root, encoding="unicode")


def _zero_velocity() -> Any:
    from pydrake.multibody.math import SpatialVelocity
    zero: Any = np.zeros(3)  # pydrake's stubs ask for an array type numpy does not spell
    return SpatialVelocity(zero, zero)


def _contact_properties(settings: DrakeSettings, *, compliant_ball: bool = False, rigid: bool = False) -> Any:
    from pydrake.geometry import (
        AddCompliantHydroelasticProperties,
        AddContactMaterial,
        AddRigidHydroelasticProperties,
        ProximityProperties,
    )
    from pydrake.multibody.plant import CoulombFriction

    properties = ProximityProperties()
    AddContactMaterial(dissipation=None, point_stiffness=settings.point_stiffness,
                       friction=CoulombFriction(settings.friction, settings.friction), properties=properties)
    properties.AddProperty("material", "relaxation_time", settings.relaxation_time)
    if settings.contact_model != "point":
        if compliant_ball:
            AddCompliantHydroelasticProperties(resolution_hint=0.01,
                                               hydroelastic_modulus=settings.hydroelastic_modulus,
                                               properties=properties)
        elif rigid:
            AddRigidHydroelasticProperties(resolution_hint=0.01, properties=properties)
    return properties


def build_cell(robot: Robot, settings: DrakeSettings | None = None,
               scene_options: SceneOptions | None = None) -> DrakeCell:
    """Build the Drake cell for ``robot`` from its own URDF.

    Args:
        robot: from :func:`tossopt.load_robot`.
        settings: the physics options; default :class:`DrakeSettings()`.
        scene_options: the finger servo's stiffness, damping and force limit are read from it
            (the MuJoCo scene's; its MuJoCo-only contact settings are not used); default
            :meth:`tossopt.sim.SceneOptions.for_robot` (the robot's gripper force).

    Raises:
        EngineUnavailable: pydrake is not installed.
    """
    require_drake()
    from pydrake.geometry import CollisionFilterDeclaration, GeometrySet, RoleAssign, Sphere
    from pydrake.math import RigidTransform
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.multibody.tree import PdControllerGains, SpatialInertia
    from pydrake.systems.framework import DiagramBuilder

    settings = settings or DrakeSettings()
    scene_options = scene_options or SceneOptions.for_robot(robot)
    builder = DiagramBuilder()
    config = MultibodyPlantConfig(time_step=settings.time_step, contact_model=settings.contact_model,
                                  discrete_contact_approximation=settings.contact_solver)
    plant, scene_graph = AddMultibodyPlant(config, builder)
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -GRAVITY])
    instance = Parser(plant).AddModelsFromString(urdf_for_drake(robot), "urdf")[0]
    children = {plant.get_joint(j).child_body().index() for j in plant.GetJointIndices(instance)}
    roots = [plant.get_body(b) for b in plant.GetBodyIndices(instance) if b not in children]
    if roots:  # the URDF's base link, fixed as in MuJoCo (a URDF with a "world" link has fixed it already)
        plant.WeldFrames(plant.world_frame(), roots[0].body_frame())
    ball_instance = plant.AddModelInstance("ball")
    ball = plant.AddRigidBody("ball", ball_instance,
                              SpatialInertia.SolidSphereWithMass(robot.ball.mass, robot.ball.radius))
    ball_geometry = plant.RegisterCollisionGeometry(ball, RigidTransform(), Sphere(robot.ball.radius), "ball",
                                                    _contact_properties(settings, compliant_ball=True))
    # The arm's joints are the planning model's, in its order (its fingers are locked on the ball).
    arm = tuple(plant.GetJointByName(name, instance) for name in arm_joint_names(robot))
    fingers = tuple(plant.GetJointByName(name, instance) for name in robot.gripper["finger_joints"])
    torque_limited = robot.limits.name == "datasheet"
    for joint, effort in zip(arm, robot.limits.effort):
        plant.AddJointActuator(f"{joint.name()}_motor", joint, float(effort) if torque_limited else math.inf)
    for joint in fingers:
        servo = plant.AddJointActuator(f"{joint.name()}_servo", joint, scene_options.finger_force)
        servo.set_controller_gains(PdControllerGains(p=scene_options.finger_kp, d=scene_options.finger_kv))
    plant.AddCouplerConstraint(fingers[0], fingers[1], 1.0, 0.0)
    plant.Finalize()

    finger_bodies = tuple(j.child_body() for j in fingers)
    robot_geometries = []
    finger_geometries = set()
    for index in plant.GetBodyIndices(instance):
        body = plant.get_body(index)
        for geometry in plant.GetCollisionGeometriesForBody(body):
            robot_geometries.append(geometry)
            if body.index() in {b.index() for b in finger_bodies}:
                finger_geometries.add(geometry)
            scene_graph.AssignRole(plant.get_source_id(), geometry, _contact_properties(settings, rigid=True),
                                   RoleAssign.kReplace)
    scene_graph.collision_filter_manager().Apply(
        CollisionFilterDeclaration().ExcludeWithin(GeometrySet(robot_geometries)))
    diagram = builder.Build()
    return DrakeCell(robot=robot, settings=settings, scene_options=scene_options, diagram=diagram, plant=plant,
                     scene_graph=scene_graph, robot_instance=instance, ball_body=ball, arm_joints=arm,
                     finger_joints=fingers, grasp_frame=plant.GetFrameByName(robot.object_frame, instance),
                     finger_bodies=tuple(b.index() for b in finger_bodies), ball_geometry=ball_geometry,
                     finger_geometries=frozenset(finger_geometries), torque_limited=torque_limited)


@functools.lru_cache(maxsize=8)
def cell_for(robot: Robot, settings: DrakeSettings, scene_options: SceneOptions) -> DrakeCell:
    """:func:`build_cell`, built once per robot and options and reused (each throw makes its own context)."""
    return build_cell(robot, settings, scene_options)
