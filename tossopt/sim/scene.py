"""The MuJoCo scene: the planner's own URDF, torque-driven arm, position-driven fingers, a free ball.

The scene is compiled from the same URDF as the Pinocchio model (``Robot.urdf_path``) with
``MjSpec``, so the arm's kinematics and inertias are the planner's. What the URDF cannot say is
added here: motors on the arm joints, force-limited position servos on the two fingers, the
ball as a free body, contact parameters and the timestep. There is no floor: the ball must be
free to fly down to a target below the robot's base.

Only the ball collides with the robot (robot–robot contacts are switched off, as the planner
does not reason about self-collision and the seed's ``iiwa7_no_collision`` had none either).

**Stiction.** MuJoCo's friction is a velocity-level soft constraint: it has no memory of where
the contact stuck, so a ball held by friction alone in a gripper that turns at several rad/s
drifts by first-order integration error (about ``a·dt/2``: ~15 mm/s at 1 ms under the throw's
30 m/s² centripetal acceleration; noslip iterations do not remove it, a 0.1 ms step shrinks it
tenfold). A real ball in a 40 N grip with μ = 1 does not move: the throw asks for about 1 N of
the 80 N the pads can hold. The scene therefore has a *grip lock*, a weld between the ball and
the grasp frame, active while the gripper holds, standing for static friction; the contacts
stay on (they carry the grip force and do all the work once the lock lets go). The lock is
released when the gripper starts to open, or as soon as the throw needs more tangential force
than ``μ × (sum of the pads' normal forces)`` (then the ball slips, in MuJoCo's own contact model).
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import mujoco
import numpy as np

from ..ballistics import GRAVITY
from ..errors import InvalidRequest
from ..robot import Robot
from ..validation import finite_number

ARM_JOINTS = tuple(f"iiwa_joint_{k}" for k in range(1, 8))
"""The iiwa's arm joints (any robot's: :func:`arm_joint_names`)."""
BALL_SITE = "ball_center_site"
_ROBOT_CONTYPE, _BALL_CONTYPE = 2, 1


@dataclass(frozen=True)
class SceneOptions:
    """Physical and numerical settings of the scene.

    Attributes:
        timestep: physics step [s]; the seed used 1 ms.
        friction: ball–finger sliding, torsional [m] and rolling [m] friction coefficients.
        condim: contact dimensionality of the ball (4: sliding plus torsional friction).
        solref: contact time constant [s] and damping ratio; ``None`` uses twice the finest
            step (``fine_timestep``): the stiffest contact MuJoCo integrates stably there. At a
            coarser step MuJoCo itself stretches the time constant to two steps (its ``refsafe``
            rule), so the contact is as stiff as each step allows: a 40 N grip sinks 0.07 mm
            at 1 ms, under 0.01 mm in the 0.1 ms release window, and the ball leaves the
            fingers within 0.2 ms of the open command instead of floating loosely for ~3 ms.
        fine_timestep: the finest step the simulation will take [s] (the release window's);
            ``None``: ``timestep``.
        solimp: contact impedance (MuJoCo's five numbers).
        impratio: frictional-to-normal impedance ratio; above 1 it keeps the held ball from creeping.
        finger_kp: finger servo stiffness [N/m] (Drake's WSG 50 model uses 2000).
        finger_kv: finger servo damping [N·s/m]; 20 makes the 0.05 kg finger critically damped.
        finger_force: finger force limit [N] (the WSG 50's 40 N; :meth:`for_robot` takes the
            robot's gripper's, which :func:`build_scene` does when given no options).
        grip_lock: model static friction in the grip with a weld (see the module docstring);
            ``False`` leaves the held ball to MuJoCo's velocity-level friction alone.
    """

    timestep: float = 1e-3
    fine_timestep: float | None = None
    friction: tuple[float, float, float] = (1.0, 0.005, 0.0001)
    condim: int = 4
    solref: tuple[float, float] | None = None
    solimp: tuple[float, float, float, float, float] = (0.99, 0.999, 0.001, 0.5, 2.0)
    impratio: float = 10.0
    finger_kp: float = 2000.0
    finger_kv: float = 20.0
    finger_force: float = 40.0
    grip_lock: bool = True

    def __post_init__(self) -> None:
        timestep = finite_number(self.timestep, "timestep", expected="a number [s]")
        if not 0 < timestep <= 0.01:
            raise InvalidRequest(f"timestep must lie in (0, 0.01] s, got {timestep:g}")
        object.__setattr__(self, "timestep", timestep)
        if self.fine_timestep is not None:
            fine = finite_number(self.fine_timestep, "fine_timestep", expected="a number [s] or None")
            if not 0 < fine <= timestep:
                raise InvalidRequest(f"fine_timestep must lie in (0, timestep = {timestep:g}] s, got {fine:g}")
            object.__setattr__(self, "fine_timestep", fine)
        if self.condim not in (1, 3, 4, 6):
            raise InvalidRequest(f"condim must be 1, 3, 4 or 6, got {self.condim!r}")
        for name in ("impratio", "finger_kp", "finger_kv", "finger_force"):
            value = finite_number(getattr(self, name), name)
            if value < 0 or (value == 0 and name != "finger_kv"):
                raise InvalidRequest(f"{name} must be {'0 or more' if name == 'finger_kv' else 'positive'}, "
                                     f"got {value:g}")
        for name, size in (("friction", 3), ("solimp", 5), ("solref", 2)):
            value = getattr(self, name)
            if value is None and name == "solref":
                continue
            numbers = np.asarray(value, dtype=float) if isinstance(value, (tuple, list, np.ndarray)) else None
            if numbers is None or numbers.shape != (size,) or not np.all(np.isfinite(numbers)):
                raise InvalidRequest(f"{name} must be {size} finite numbers, got {value!r}")
            object.__setattr__(self, name, tuple(float(x) for x in numbers))  # hashable: scenes are cached

    @classmethod
    def for_robot(cls, robot: Robot, **changes: object) -> SceneOptions:
        """The default options with the finger force limit of ``robot``'s gripper (its ``max_force``)."""
        return cls(**{"finger_force": float(robot.gripper.max_force), **changes})  # type: ignore[arg-type]

    @property
    def contact_solref(self) -> tuple[float, float]:
        """The contact ``solref`` in use: ``(time constant [s], damping ratio)``."""
        fine = self.timestep if self.fine_timestep is None else self.fine_timestep
        return self.solref if self.solref is not None else (2 * fine, 1.0)


@dataclass(frozen=True, eq=False)
class Scene:
    """A compiled scene and the indices the controllers need.

    Attributes:
        robot: the planner's robot (its limits decide whether torques are clipped).
        model: the compiled ``mujoco.MjModel``.
        options: the settings it was built with.
        arm_qpos, arm_dof: (nq,) qpos / dof addresses of the arm joints.
        finger_qpos, finger_dof: (2,) addresses of the finger joints.
        arm_actuators, finger_actuators: actuator indices (motors, servos).
        ball_qpos: address of the ball's free joint (3 position + 4 quaternion).
        ball_dof: address of its 6 velocities (3 linear, world frame, then 3 angular).
        ball_geom: the ball's geom index. finger_geoms: the finger geoms' indices.
        ball_site: the site at the grasped ball's centre (the URDF's ``ball_center``).
        torque_limited: whether arm torques are clipped at ``robot.limits.effort``.
        grip_lock: index of the ball–grasp weld (the stiction lock), or -1 if the scene has none.
        grasp_body: the body of the grasp frame (the ball site's body).
    """

    robot: Robot
    model: mujoco.MjModel
    options: SceneOptions
    arm_qpos: np.ndarray
    arm_dof: np.ndarray
    finger_qpos: np.ndarray
    finger_dof: np.ndarray
    arm_actuators: np.ndarray
    finger_actuators: np.ndarray
    ball_qpos: int
    ball_dof: int
    ball_geom: int
    finger_geoms: frozenset[int]
    ball_site: int
    torque_limited: bool
    grip_lock: int = -1
    grasp_body: int = -1

    def __repr__(self) -> str:
        fine = self.options.fine_timestep
        return (f"Scene({self.robot.name}, {self.robot.limits.name} limits, step {self.timestep * 1e3:g} ms"
                f"{'' if fine is None else f', release step {fine * 1e3:g} ms'}, "
                f"grip lock {'on' if self.grip_lock >= 0 else 'off'}, "
                f"torques {'clipped' if self.torque_limited else 'unclipped'})")

    @property
    def timestep(self) -> float:
        """Physics step [s]."""
        return float(self.model.opt.timestep)

    def make_data(self) -> mujoco.MjData:
        """A fresh ``MjData`` for this scene."""
        return mujoco.MjData(self.model)

    def place(self, data: mujoco.MjData, q: np.ndarray, finger_opening: float | None = None) -> None:
        """Put the arm at rest at ``q`` (nq,) [rad], the fingers on the ball and the ball in the grasp.

        Args:
            data: the simulation state to overwrite.
            q: arm joint positions [rad].
            finger_opening: finger joint value [m]; default: touching the ball (its radius).
        """
        opening = self.robot.ball.radius if finger_opening is None else finger_opening
        mujoco.mj_resetData(self.model, data)
        data.qpos[self.arm_qpos] = q
        data.qpos[self.finger_qpos] = opening
        data.ctrl[self.finger_actuators] = opening
        mujoco.mj_kinematics(self.model, data)
        data.qpos[self.ball_qpos : self.ball_qpos + 3] = data.site_xpos[self.ball_site]
        # Oriented like the grasp frame, so that the grip lock starts without error.
        mujoco.mju_mat2Quat(data.qpos[self.ball_qpos + 3 : self.ball_qpos + 7],
                            data.site_xmat[self.ball_site])
        mujoco.mj_forward(self.model, data)

    def private_model(self) -> mujoco.MjModel:
        """A copy of the model for one simulation (the grip lock edits the ball's contact model)."""
        return copy.copy(self.model)

    def set_grip_lock(self, model: mujoco.MjModel, data: mujoco.MjData, locked: bool) -> None:
        """Engage or release the stiction lock (no-op in a scene without one).

        While locked the ball's contacts are frictionless (``condim`` 1): the weld carries the
        tangential load, the contacts the normal one. Two constraints on the same motion would
        fight, since the weld holds positions and MuJoCo's friction velocities, and their
        first-order integration errors differ. Released, the contacts get their friction back.

        Args:
            model: the simulation's own model (from :meth:`private_model`), not ``self.model``.
        """
        if self.grip_lock < 0:
            return
        if model is self.model:
            raise ValueError("set_grip_lock edits the model: pass a private_model() copy")
        data.eq_active[self.grip_lock] = 1 if locked else 0
        model.geom_condim[self.ball_geom] = 1 if locked else self.options.condim

    def grip_locked(self, data: mujoco.MjData) -> bool:
        """Whether the stiction lock holds the ball in ``data``."""
        return self.grip_lock >= 0 and bool(data.eq_active[self.grip_lock])

    def grip_friction_use(self, data: mujoco.MjData, model: mujoco.MjModel | None = None) -> float:
        """Tangential force the held ball needs over what friction can give, after a step.

        The ball's acceleration (``data.qacc``) times its mass, less gravity, is the force the
        fingers exert on it; its part along the pads (the grasp frame's y and z, the pads'
        normal being x) must stay within ``μ × (sum of the finger contacts' normal forces)``.

        Args:
            model: the simulation's own model (its ball mass and friction); default ``self.model``.

        Returns:
            The ratio (0 when the ball is free, ``inf`` if it needs a force with no grip).
        """
        model = self.model if model is None else model
        normal = 0.0
        force = np.zeros(6)
        for i in range(data.ncon):
            geoms = data.contact.geom[i]
            if self.ball_geom in geoms and (int(geoms[0]) in self.finger_geoms or int(geoms[1]) in self.finger_geoms):
                mujoco.mj_contactForce(model, data, i, force)
                normal += force[0]
        mass = float(model.body_mass[model.geom_bodyid[self.ball_geom]])
        acc = data.qacc[self.ball_dof : self.ball_dof + 3] - model.opt.gravity
        rotation = data.site_xmat[self.ball_site].reshape(3, 3)
        tangential = mass * float(np.linalg.norm((rotation.T @ acc)[1:]))
        capacity = float(model.geom_friction[self.ball_geom, 0]) * normal
        if tangential == 0.0:
            return 0.0
        return tangential / capacity if capacity > 0 else math.inf

    def ball_touches(self, data: mujoco.MjData) -> tuple[bool, bool]:
        """Whether the ball touches (a finger, any other robot geom) in the current state."""
        if data.ncon == 0:
            return False, False
        geoms = data.contact.geom[: data.ncon]
        touching = np.any(geoms == self.ball_geom, axis=1)
        other = geoms[touching].sum(axis=1) - self.ball_geom
        on_finger = np.isin(other, list(self.finger_geoms))
        return bool(np.any(on_finger)), bool(np.any(~on_finger))


def rest_configuration(robot: Robot) -> np.ndarray:
    """The zero configuration moved into the joint ranges (nq,) [rad]: the rig's default pose."""
    return np.clip(np.zeros(robot.nq), robot.limits.position_lower, robot.limits.position_upper)


def arm_joint_names(robot: Robot) -> tuple[str, ...]:
    """The arm joints of ``robot`` (those of its planning model), base first."""
    return tuple(str(n) for n in list(robot.model.names)[1:])


def build_scene(robot: Robot, options: SceneOptions | None = None) -> Scene:
    """Compile the MuJoCo scene for ``robot`` from its own URDF.

    Arm joints get torque motors, clipped at ``robot.limits.effort`` under the ``"datasheet"``
    profile and unclipped under ``"seed"`` (the seed's Drake setup ignored effort limits). The
    fingers get position servos limited to ``options.finger_force``; their speed and
    acceleration limits are enforced by the gripper controller (:mod:`tossopt.sim.gripper`),
    since a MuJoCo actuator cannot limit them.

    Args:
        robot: from :func:`tossopt.load_robot`.
        options: scene settings; defaults to :meth:`SceneOptions.for_robot`.

    Returns:
        The compiled :class:`Scene`.

    Raises:
        InvalidRequest: ``robot`` is not a :class:`~tossopt.Robot` or ``options`` not a
            :class:`SceneOptions`.
    """
    if not isinstance(robot, Robot):
        raise InvalidRequest(f"build_scene() takes a tossopt.Robot (tossopt.load_robot()), got {type(robot).__name__}")
    if options is not None and not isinstance(options, SceneOptions):
        raise InvalidRequest(f"options must be a SceneOptions or None, got {type(options).__name__}")
    options = options or SceneOptions.for_robot(robot)
    arm_joints_named = arm_joint_names(robot)
    spec = mujoco.MjSpec.from_file(str(robot.urdf_path))
    spec.compiler.fusestatic = False  # keep the ball_center frame as a body
    spec.option.timestep = options.timestep
    spec.option.gravity = (0.0, 0.0, -GRAVITY)
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = options.impratio
    solref = options.contact_solref

    for geom in spec.geoms:
        geom.contype, geom.conaffinity = _ROBOT_CONTYPE, _BALL_CONTYPE
        geom.friction = options.friction
        geom.solref, geom.solimp = solref, options.solimp
        geom.condim = options.condim

    torque_limited = robot.limits.name == "datasheet"
    for name, effort in zip(arm_joints_named, robot.limits.effort):
        joint = spec.joint(name)
        # A URDF's <dynamics> damping and friction (simulator tuning: 10 N·m·s/rad on the xArm's
        # shoulder) are not in the planner's model, whose torques the controller commands.
        joint.damping = [0.0, 0.0, 0.0]
        joint.frictionloss = 0.0
        # The URDF's effort attribute becomes a joint force limit; it must follow the profile.
        joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_TRUE if torque_limited else mujoco.mjtLimited.mjLIMITED_FALSE
        joint.actfrcrange = (-effort, effort)
        motor = spec.add_actuator(name=f"{name}_motor", target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        motor.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE if torque_limited else mujoco.mjtLimited.mjLIMITED_FALSE
        motor.ctrlrange = (-effort, effort)

    finger_names = robot.gripper.finger_joints
    for name in finger_names:
        joint = spec.joint(name)
        joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_FALSE
        servo = spec.add_actuator(name=f"{name}_servo", target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        servo.set_to_position(kp=options.finger_kp, kv=options.finger_kv)
        servo.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        servo.forcerange = (-options.finger_force, options.finger_force)

    # A parallel gripper drives both fingers together: couple them, or a sideways load (gravity,
    # the throw's inertia) slides the gripped ball and both fingers together across the palm.
    spec.add_equality(
        type=mujoco.mjtEq.mjEQ_JOINT, name1=finger_names[0], name2=finger_names[1],
        objtype=mujoco.mjtObj.mjOBJ_JOINT, data=[0.0, 1.0] + [0.0] * 10,
        solref=solref,
    )

    spec.body(robot.object_frame).add_site(name=BALL_SITE, pos=(0.0, 0.0, 0.0))

    ball = spec.worldbody.add_body(name="ball")
    ball.add_freejoint(name="ball_free")
    ball.add_geom(
        name="ball_geom",
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=(robot.ball.radius, 0.0, 0.0),
        mass=robot.ball.mass,
        friction=options.friction,
        condim=options.condim,
        solref=solref,
        solimp=options.solimp,
        contype=_BALL_CONTYPE,
        conaffinity=_ROBOT_CONTYPE,
        priority=1,  # its contact settings win, so the grip lock can switch friction on the ball alone
    )

    if options.grip_lock:
        # The ball's centre at the grasp frame's origin, same orientation (where place() puts
        # it and where the fingers close on it); torquescale 1 locks its spin too.
        spec.add_equality(
            type=mujoco.mjtEq.mjEQ_WELD, name="grip_lock", name1="ball", name2=robot.object_frame,
            objtype=mujoco.mjtObj.mjOBJ_BODY, data=[0.0] * 6 + [1.0, 0.0, 0.0, 0.0, 1.0, 0.0],
            solref=solref, active=False,  # engaged by Gripper.grip on a private model
        )

    model = spec.compile()
    arm_joints = [model.joint(n).id for n in arm_joints_named]
    finger_joints = [model.joint(n).id for n in finger_names]
    ball_joint = model.joint("ball_free").id
    finger_bodies = {model.joint(j).bodyid[0] for j in finger_joints}
    finger_geoms = frozenset(int(g) for g in range(model.ngeom) if model.geom_bodyid[g] in finger_bodies)

    def ids(values: list[int]) -> np.ndarray:
        array = np.array(values, dtype=int)
        array.setflags(write=False)
        return array

    return Scene(
        robot=robot,
        model=model,
        options=options,
        arm_qpos=ids([model.jnt_qposadr[j] for j in arm_joints]),
        arm_dof=ids([model.jnt_dofadr[j] for j in arm_joints]),
        finger_qpos=ids([model.jnt_qposadr[j] for j in finger_joints]),
        finger_dof=ids([model.jnt_dofadr[j] for j in finger_joints]),
        arm_actuators=ids([model.actuator(f"{n}_motor").id for n in arm_joints_named]),
        finger_actuators=ids([model.actuator(f"{n}_servo").id for n in finger_names]),
        ball_qpos=int(model.jnt_qposadr[ball_joint]),
        ball_dof=int(model.jnt_dofadr[ball_joint]),
        ball_geom=int(model.geom("ball_geom").id),
        finger_geoms=finger_geoms,
        ball_site=int(model.site(BALL_SITE).id),
        torque_limited=torque_limited,
        grip_lock=int(model.equality("grip_lock").id) if options.grip_lock else -1,
        grasp_body=int(model.site_bodyid[model.site(BALL_SITE).id]),
    )
