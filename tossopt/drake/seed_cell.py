"""The seed's own cell in Drake: its arm controller, its WSG gripper controller and its release, as Drake systems.

The seed ran its throws in Drake's ``ManipulationStation``. This module builds that cell's parts
from the same Drake systems, around the planner's URDF and the seed's ball:

* **Plant**: a discrete ``MultibodyPlant`` at 1 ms, point contact with Drake's TAMSI solver and
  its penalty defaults (stiffness and damping estimated from the 1 mm penetration allowance,
  1e-4 m/s stiction tolerance): the station's plant of 2020, which had no other solver. Only
  the ball collides, and only with the gripper (the seed's arm was ``iiwa7_no_collision``):
  the URDF's finger boxes, or those of the WSG's own SDF (:mod:`tossopt.drake.seed_parts`); or
  the station's own iiwa 7 and WSG 50 models (:mod:`tossopt.drake.seed_models`). No effort
  limits (the seed's Drake ignored them); the position ranges stay, as the seed's SDF had them.
* **Arm**: the joint-position command goes through a ``StateInterpolatorWithDiscreteDerivative``
  at the plant's step (the desired velocity is the command's backward difference) into Drake's
  ``InverseDynamicsController`` with kp 100, ki 1, kd 20 and no reference acceleration, on a
  controller plant of the arm with the fingers welded shut (the station's controller plant,
  which did not know the ball).
* **Gripper**: Drake's ``SchunkWsgPositionController`` (its defaults: 40 N, kp 200, kd 5,
  time step 0.05 s). Its desired width passes straight through to the PD law; only the
  desired *velocity* is a discrete derivative updated at 20 Hz. The seed commanded a width of
  0 (closed on the ball) and 0.5 m (open).
* **Release**: :class:`SeedReleaseSystem`, the seed's ``GripperControllerUsingIiwaStateV3``
  in its throw phase: from the measured joint positions and velocities it computes the ball's
  velocity and opens when ``atan2(|v_z|, |v_xy|)`` exceeds the planned launch angle plus the
  threshold, evaluated whenever the gripper controller reads it (every plant step).

:class:`SeedCellOptions` names each of these choices, so that the difference between this cell
and tossopt's own Drake cell, or the paper's, can be changed one piece at a time
(``benchmarks/seed_drake.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..ballistics import GRAVITY
from ..errors import InvalidRequest
from ..robot import Robot
from ..sim.gripper import GripperSettings
from ..sim.release import launch_angle
from .cell import require_drake
from .seed_models import MODELS, add_robot, arm_joints, controller_plant, finger_sides
from .seed_parts import FINGER_GEOMETRIES, GRIPPER_CLOSED, GRIPPER_OPEN, GRIPPERS, ProfileGripperSystem

CONTACT_SOLVERS = ("tamsi", "sap")
REST_SPEED = 0.01
"""Below this ball speed [m/s] the release does not read the launch angle: the direction of a ball
at rest is noise. The seed's state machine was armed during its 1 s hold at the pre-throw pose and
never opened there in its runs; here the arm's rest noise would open it at random."""
MAX_BALL_OFFSET = 0.015
"""The largest offset of the ball's seat from the grasp frame [m] per axis: half the URDF fingers'
thickness (30 mm), well inside their length, so the pads still hold the ball across its centre."""


@dataclass(frozen=True)
class SeedCellOptions:
    """The seed cell's choices; the defaults are the seed's.

    Attributes:
        time_step: plant and arm-controller step [s] (the seed's 1 ms).
        contact_solver: ``"tamsi"`` (the seed's Drake) or ``"sap"``.
        point_stiffness: contact stiffness [N/m]; ``None`` for the plant's penalty default
            (TAMSI) — with SAP, ``None`` means tossopt's Drake cell's 1e5 N/m and 1 ms relaxation.
        friction: ball–finger Coulomb friction.
        finger_geometry: one of :data:`FINGER_GEOMETRIES`.
        gripper: one of :data:`GRIPPERS`.
        gripper_period: the WSG controller's time step [s] (20 Hz).
        command_on_tick: the release decision reaches the gripper only on its 20 Hz clock
            (a zero-order hold), instead of passing straight through to the finger PD.
        velocity_estimate: ``"true"`` (the station's estimated velocity was the plant's) or
            ``"difference"`` (a backward difference of the measured positions over one step).
        analytic_reference: the arm tracks the stroke's own velocity and acceleration (as
            tossopt's controller does) instead of the command's backward difference.
        kp, ki, kd: the inverse-dynamics controller's gains.
        models: one of :data:`~tossopt.drake.seed_models.MODELS`: the planner's URDF, or the
            station's own iiwa 7 and WSG 50 (with Drake's WSG controller and its own fingers).
        ball_offset: the ball's centre from the grasp frame's origin, in that frame [m] (3,):
            where a pick-up left it; the seed's planner and release still assume the origin
            (0.11 m along the gripper's y), as the seed's did. Each component within
            ±:data:`MAX_BALL_OFFSET`.
    """

    time_step: float = 1e-3
    contact_solver: str = "tamsi"
    point_stiffness: float | None = None
    friction: float = 1.0
    finger_geometry: str = "urdf"
    gripper: str = "wsg"
    gripper_period: float = 0.05
    command_on_tick: bool = False
    velocity_estimate: str = "true"
    analytic_reference: bool = False
    kp: float = 100.0
    ki: float = 1.0
    kd: float = 20.0
    ball_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    models: str = "urdf"

    def __post_init__(self) -> None:
        if not 1e-5 <= self.time_step <= 1e-2:
            raise InvalidRequest(f"time_step must lie in [1e-5, 1e-2] s, got {self.time_step!r}")
        for name, allowed in (("contact_solver", CONTACT_SOLVERS), ("gripper", GRIPPERS),
                              ("finger_geometry", FINGER_GEOMETRIES),
                              ("velocity_estimate", ("true", "difference")), ("models", MODELS)):
            if getattr(self, name) not in allowed:
                raise InvalidRequest(f"{name} must be one of {', '.join(map(repr, allowed))}, "
                                     f"got {getattr(self, name)!r}")
        if not self.gripper_period > 0:
            raise InvalidRequest(f"gripper_period must be positive [s], got {self.gripper_period!r}")
        if self.models == "station" and (self.gripper, self.finger_geometry) != ("wsg", "urdf"):
            raise InvalidRequest("models='station' brings the WSG 50's own fingers under Drake's WSG controller: "
                                 f"gripper must be 'wsg' and finger_geometry 'urdf', got {self.gripper!r}, "
                                 f"{self.finger_geometry!r}")
        offset = tuple(float(v) for v in self.ball_offset)
        if len(offset) != 3 or not all(abs(v) <= MAX_BALL_OFFSET for v in offset):
            raise InvalidRequest(f"ball_offset must be three values within ±{MAX_BALL_OFFSET} m (x, y, z in the "
                                 f"grasp frame), got {self.ball_offset!r}")
        object.__setattr__(self, "ball_offset", offset)

    def changed(self, **changes: Any) -> SeedCellOptions:
        """These options with ``changes`` applied."""
        return replace(self, **changes)


class SeedReleaseSystem:
    """Factory of the seed's release LeafSystem (built lazily: pydrake is optional)."""

    @staticmethod
    def build(robot: Robot, planned_launch: float, threshold: float, start_time: float,
              arm_positions: list[int], arm_velocities: list[int], n_state: int) -> Any:
        """The LeafSystem: input the robot instance's state, output the commanded width (1,).

        Args:
            robot: gives the ball frame's kinematics (the seed used the plant's own Jacobian).
            planned_launch: the plan's launch angle [rad]. threshold: [rad].
            start_time: the stroke's start [s]: the seed's state machine was armed then.
            arm_positions, arm_velocities: indices of the arm's q and v in the state vector.
            n_state: the state vector's size.
        """
        from pydrake.systems.framework import BasicVector, LeafSystem

        class _Release(LeafSystem):  # type: ignore[misc]
            def __init__(self) -> None:
                super().__init__()
                self.state_port = self.DeclareVectorInputPort("robot_state", BasicVector(n_state))
                self.DeclareVectorOutputPort("wsg_position", BasicVector(1), self._calc)
                self.decided_at: float | None = None
                self.last_speed = 0.0

            def _calc(self, context: Any, output: Any) -> None:
                t = context.get_time()
                if self.decided_at is None and t >= start_time:
                    x: Any = self.state_port.Eval(context)
                    velocity = robot.object_state(x[arm_positions], x[arm_velocities])[1]
                    self.last_speed = float(np.linalg.norm(velocity))
                    if self.last_speed < REST_SPEED:
                        output.SetFromVector([GRIPPER_CLOSED])
                        return
                    # The seed's angle: |v_z| (it threw upwards only) over the horizontal speed.
                    angle = math.atan2(abs(float(velocity[2])), math.hypot(float(velocity[0]), float(velocity[1])))
                    if angle - planned_launch > threshold:
                        self.decided_at = t
                output.SetFromVector([GRIPPER_CLOSED if self.decided_at is None else GRIPPER_OPEN])

        return _Release()


@dataclass(frozen=True, eq=False)
class SeedCell:
    """A built seed cell: the diagram, its plant, and where to read what the measurement needs."""

    robot: Robot
    options: SeedCellOptions
    diagram: Any
    plant: Any
    release: Any
    ball_log: Any
    robot_log: Any
    robot_instances: tuple[Any, ...]
    ball_body: Any
    arm_joints: tuple[Any, ...]
    finger_joints: tuple[Any, ...]
    finger_closed: tuple[float, float]
    arm_positions: tuple[int, ...]
    grasp_frame: Any
    start_time: float


def _ball_properties(options: SeedCellOptions) -> Any:
    from pydrake.geometry import AddContactMaterial, ProximityProperties
    from pydrake.multibody.plant import CoulombFriction

    properties = ProximityProperties()
    stiffness = options.point_stiffness
    if options.contact_solver == "sap" and stiffness is None:
        stiffness = 1e5  # tossopt's Drake cell (tossopt.drake.DrakeSettings)
    AddContactMaterial(dissipation=None, point_stiffness=stiffness,
                       friction=CoulombFriction(options.friction, options.friction), properties=properties)
    if options.contact_solver == "sap":
        properties.AddProperty("material", "relaxation_time", 1e-3)
    return properties


def build_seed_cell(robot: Robot, q_traj: Any, start_time: float, planned_launch: float, threshold: float,
                    options: SeedCellOptions | None = None) -> SeedCell:
    """Build the seed's cell for one throw (its release system carries the plan's launch angle).

    Args:
        robot: the arm (its URDF, ball and gripper facts).
        q_traj: the arm's joint command, a pydrake ``PiecewisePolynomial`` (7 rows).
        start_time: when the stroke starts [s]. planned_launch, threshold: [rad].
        options: default :class:`SeedCellOptions()`, the seed's.

    Raises:
        EngineUnavailable: pydrake is not installed.
    """
    require_drake()
    from pydrake.geometry import CollisionFilterDeclaration, GeometrySet, RoleAssign, Sphere
    from pydrake.manipulation import SchunkWsgPositionController
    from pydrake.math import RigidTransform
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.multibody.tree import SpatialInertia
    from pydrake.systems.controllers import InverseDynamicsController
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import (
        MatrixGain,
        Multiplexer,
        StateInterpolatorWithDiscreteDerivative,
        TrajectorySource,
        VectorLogSink,
        ZeroOrderHold,
    )

    options = options or SeedCellOptions()
    h = options.time_step
    builder = DiagramBuilder()
    config = MultibodyPlantConfig(time_step=h, contact_model="point",
                                  discrete_contact_approximation=options.contact_solver)
    plant, scene_graph = AddMultibodyPlant(config, builder)
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -GRAVITY])
    instances, grasp_frame = add_robot(plant, robot, options.models, options.finger_geometry)
    ball = plant.AddRigidBody("ball", plant.AddModelInstance("ball"),
                              SpatialInertia.SolidSphereWithMass(robot.ball.mass, robot.ball.radius))
    plant.RegisterCollisionGeometry(ball, RigidTransform(), Sphere(robot.ball.radius), "ball",
                                    _ball_properties(options))
    arm, fingers = arm_joints(plant, robot, instances, options.models)
    if options.models == "urdf":
        for joint in (*arm, *fingers):
            plant.AddJointActuator(f"{joint.name()}_motor", joint, math.inf)  # no effort limits, as in the seed
    plant.Finalize()

    # Only the gripper (its palm and fingers) collides with the ball, as on iiwa7_no_collision.
    gripper_bodies = {j.child_body().index() for j in fingers} | {fingers[0].parent_body().index()}
    robot_geometries, arm_geometries = [], []
    for index in (b for instance in instances for b in plant.GetBodyIndices(instance)):
        for geometry in plant.GetCollisionGeometriesForBody(plant.get_body(index)):
            robot_geometries.append(geometry)
            if index not in gripper_bodies:
                arm_geometries.append(geometry)
            scene_graph.AssignRole(plant.get_source_id(), geometry, _ball_properties(options), RoleAssign.kReplace)
    filters = CollisionFilterDeclaration().ExcludeWithin(GeometrySet(robot_geometries))
    filters.ExcludeBetween(GeometrySet(arm_geometries), GeometrySet(plant.GetCollisionGeometriesForBody(ball)))
    scene_graph.collision_filter_manager().Apply(filters)

    # The robot's state as [arm q, finger q, arm v, finger v], from the plant's whole state.
    nq, n_state = len(arm), 2 * (len(arm) + len(fingers))
    arm_q, finger_q = list(range(nq)), [nq, nq + 1]
    arm_v, finger_v = [nq + 2 + i for i in range(nq)], [2 * nq + 2, 2 * nq + 3]
    rows = [j.position_start() for j in (*arm, *fingers)]
    rows += [plant.num_positions() + j.velocity_start() for j in (*arm, *fingers)]
    pick: Any = np.zeros((n_state, plant.num_multibody_states()))
    pick[np.arange(n_state), rows] = 1.0
    robot_state = builder.AddSystem(MatrixGain(pick))
    builder.Connect(plant.get_state_output_port(), robot_state.get_input_port())
    state = robot_state.get_output_port()

    def selector(rows: list[int], signs: list[float] | None = None) -> Any:
        matrix: Any = np.zeros((len(rows), n_state))
        for k, row in enumerate(rows):
            matrix[k, row] = 1.0 if signs is None else signs[k]
        return builder.AddSystem(MatrixGain(matrix))

    arm_state = selector(arm_q + arm_v)
    builder.Connect(state, arm_state.get_input_port())
    grip = robot.ball.radius
    left_side, right_side = finger_sides(options.models)
    kp, ki, kd = (np.full(nq, value) for value in (options.kp, options.ki, options.kd))
    make_idc: Any = InverseDynamicsController
    idc: Any = builder.AddSystem(make_idc(controller_plant(robot, grip, options.models), kp, ki, kd,
                                          options.analytic_reference))
    measured = arm_state
    if options.velocity_estimate == "difference":
        position_only = selector(arm_q)
        builder.Connect(state, position_only.get_input_port())
        measured = builder.AddSystem(StateInterpolatorWithDiscreteDerivative(nq, h, True))
        builder.Connect(position_only.get_output_port(), measured.get_input_port())
    builder.Connect(measured.get_output_port(), idc.get_input_port_estimated_state())
    if options.analytic_reference:
        velocity = q_traj.MakeDerivative(1)
        reference = builder.AddSystem(TrajectorySource(q_traj, output_derivative_order=1))
        acceleration = builder.AddSystem(TrajectorySource(velocity.MakeDerivative(1)))
        builder.Connect(reference.get_output_port(), idc.get_input_port_desired_state())
        builder.Connect(acceleration.get_output_port(), idc.get_input_port_desired_acceleration())
    else:
        source = builder.AddSystem(TrajectorySource(q_traj))
        interpolator = builder.AddSystem(StateInterpolatorWithDiscreteDerivative(nq, h, True))
        builder.Connect(source.get_output_port(), interpolator.get_input_port())
        builder.Connect(interpolator.get_output_port(), idc.get_input_port_desired_state())

    planned = float(planned_launch)
    release = builder.AddSystem(SeedReleaseSystem.build(robot, planned, threshold, start_time, arm_q, arm_v, n_state))
    builder.Connect(state, release.get_input_port())
    command = release.get_output_port()
    if options.command_on_tick:
        hold = builder.AddSystem(ZeroOrderHold(options.gripper_period, 1))
        builder.Connect(command, hold.get_input_port())
        command = hold.get_output_port()
    actuation = builder.AddSystem(Multiplexer([nq, 2]))
    builder.Connect(idc.get_output_port_control(), actuation.get_input_port(0))
    if options.gripper == "wsg":
        wsg: Any = builder.AddSystem(SchunkWsgPositionController(time_step=options.gripper_period))
        # Drake's WSG convention: width = q_right − q_left; the URDF opens both fingers positive.
        wsg_state = selector(finger_q + finger_v, [-left_side, right_side, -left_side, right_side])
        builder.Connect(state, wsg_state.get_input_port())
        builder.Connect(wsg_state.get_output_port(), wsg.get_state_input_port())
        builder.Connect(command, wsg.get_desired_position_input_port())
        flip_matrix: Any = np.diag([-left_side, right_side])
        flip = builder.AddSystem(MatrixGain(flip_matrix))
        builder.Connect(wsg.get_generalized_force_output_port(), flip.get_input_port())
        builder.Connect(flip.get_output_port(), actuation.get_input_port(1))
    else:
        finger_mass = float(fingers[0].child_body().default_mass())
        profile = builder.AddSystem(ProfileGripperSystem.build(
            GripperSettings.from_robot_facts(robot.gripper), grip - 0.002, finger_mass, finger_q, finger_v, n_state))
        builder.Connect(command, profile.get_input_port(0))
        builder.Connect(state, profile.get_input_port(1))
        builder.Connect(profile.get_output_port(), actuation.get_input_port(1))
    builder.Connect(actuation.get_output_port(), plant.get_actuation_input_port())
    ball_log = builder.AddSystem(VectorLogSink(13, 1e-3))
    builder.Connect(plant.get_state_output_port(plant.GetModelInstanceByName("ball")), ball_log.get_input_port())
    robot_log = builder.AddSystem(VectorLogSink(n_state, 1e-3))
    builder.Connect(state, robot_log.get_input_port())
    diagram = builder.Build()
    return SeedCell(robot=robot, options=options, diagram=diagram, plant=plant, release=release, ball_log=ball_log,
                    robot_log=robot_log, robot_instances=tuple(instances), ball_body=ball, arm_joints=arm,
                    finger_joints=fingers, finger_closed=(left_side * grip, right_side * grip),
                    arm_positions=tuple(arm_q), grasp_frame=grasp_frame,
                    start_time=float(start_time))


def planned_launch_angle(velocity: np.ndarray) -> float:
    """The plan's launch angle [rad] of its release velocity (3,) [m/s], as the seed's planner returned it."""
    return launch_angle(np.asarray(velocity, dtype=float))
