"""Symbolic forward kinematics and Jacobian of a frame, in CasADi, built from a Pinocchio model.

``pinocchio.casadi`` is not part of the PyPI wheels, so the kinematic chain is walked here:
each joint's placement in its parent, its motion about (or along) its axis, then the frame's
placement on its parent joint. Only 1-DOF revolute and prismatic joints are needed for the
iiwa and its gripper; anything else raises ``NotImplementedError``.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import pinocchio as pin

_AXES = {"X": np.array([1.0, 0.0, 0.0]), "Y": np.array([0.0, 1.0, 0.0]), "Z": np.array([0.0, 0.0, 1.0])}


def joint_axis_and_kind(joint: pin.JointModel) -> tuple[np.ndarray, str]:
    """The unit axis of a 1-DOF joint in its own frame and its kind, ``"revolute"`` or ``"prismatic"``."""
    name = joint.shortname()
    if name in ("JointModelRX", "JointModelRY", "JointModelRZ"):
        return _AXES[name[-1]], "revolute"
    if name in ("JointModelPX", "JointModelPY", "JointModelPZ"):
        return _AXES[name[-1]], "prismatic"
    if name == "JointModelRevoluteUnaligned":
        return np.asarray(joint.extract().axis, dtype=float), "revolute"
    if name == "JointModelPrismaticUnaligned":
        return np.asarray(joint.extract().axis, dtype=float), "prismatic"
    raise NotImplementedError(f"joint type {name} is not supported by tossopt.kinematics")


def axis_rotation(axis: np.ndarray, angle: ca.SX) -> ca.SX:
    """Rodrigues' formula for a unit ``axis`` and a symbolic ``angle``."""
    k = ca.DM(axis / np.linalg.norm(axis))
    kx = ca.skew(k)
    return ca.DM.eye(3) + ca.sin(angle) * kx + (1 - ca.cos(angle)) * (kx @ kx)


def _through_joint(model: pin.Model, joint_id: int, rotation: ca.SX, translation: ca.SX, q: ca.SX
                   ) -> tuple[ca.SX, ca.SX]:
    """The world placement of joint ``joint_id`` from its parent's (``rotation``, ``translation``)."""
    placement = model.jointPlacements[joint_id]
    translation = translation + rotation @ ca.DM(placement.translation)
    rotation = rotation @ ca.DM(placement.rotation)
    joint = model.joints[joint_id]
    axis, kind = joint_axis_and_kind(joint)
    angle = q[joint.idx_q]
    if kind == "revolute":
        rotation = rotation @ axis_rotation(axis, angle)
    else:
        translation = translation + rotation @ (ca.DM(axis) * angle)
    return rotation, translation


def _chain(model: pin.Model, frame: str) -> list[int]:
    """The joints from the base to ``frame``'s parent joint, base first."""
    frame_id = model.getFrameId(frame)
    if frame_id >= len(model.frames):
        raise KeyError(f"model has no frame {frame!r}")
    chain = []
    joint_id = model.frames[frame_id].parentJoint
    while joint_id > 0:
        chain.append(joint_id)
        joint_id = model.parents[joint_id]
    return chain[::-1]


def frame_placement(model: pin.Model, frame: str, q: ca.SX) -> tuple[ca.SX, ca.SX]:
    """World rotation (3, 3) and translation (3,) of ``frame`` as CasADi expressions of ``q``."""
    rotation: ca.SX = ca.SX.eye(3)
    translation: ca.SX = ca.SX.zeros(3)
    for joint_id in _chain(model, frame):
        rotation, translation = _through_joint(model, joint_id, rotation, translation, q)
    target = model.frames[model.getFrameId(frame)]
    translation = translation + rotation @ ca.DM(target.placement.translation)
    rotation = rotation @ ca.DM(target.placement.rotation)
    return rotation, translation


def joint_placements(model: pin.Model, q: ca.SX) -> list[tuple[ca.SX, ca.SX]]:
    """World rotation (3, 3) and translation (3,) of every joint of ``model`` (index 0: the
    universe), as CasADi expressions of ``q``; the same walk as :func:`frame_placement`."""
    placements: list[tuple[ca.SX, ca.SX]] = [(ca.SX.eye(3), ca.SX.zeros(3))]
    for joint_id in range(1, model.njoints):
        rotation, translation = placements[model.parents[joint_id]]
        placements.append(_through_joint(model, joint_id, rotation, translation, q))
    return placements


def frame_local_motion(model: pin.Model, frame: str, q: ca.SX, dq: ca.SX) -> tuple[ca.SX, ca.SX]:
    """Velocity (3,) and acceleration at ``q̈ = 0`` (3,) of ``frame``'s origin, both in the frame's
    own axes, as CasADi expressions of ``q, dq``.

    The velocities and accelerations are carried along the chain as the forward pass of the
    recursive Newton–Euler algorithm does (each body's angular velocity and acceleration, and
    those of a point, moved from joint to joint), in each body's own axes as Pinocchio's local
    frames are: a step turns the parent's vectors by one joint's rotation, a function of that
    joint's angle alone. Equal to ``rotation.T @`` differentiating the position once and twice
    (tests hold them to Pinocchio's), from a third of the expression: the planner's
    clean-release constraints, which look at the ball's motion in the gripper, and their second
    derivatives are about a third of the size they are through the world frame."""
    omega, alpha = ca.SX.zeros(3), ca.SX.zeros(3)
    velocity, acceleration = ca.SX.zeros(3), ca.SX.zeros(3)

    def carry(offset: ca.DM | ca.SX) -> tuple[ca.SX, ca.SX]:  # the point moved by ``offset`` on the same body
        return (velocity + ca.cross(omega, offset),
                acceleration + ca.cross(alpha, offset) + ca.cross(omega, ca.cross(omega, offset)))

    for joint_id in _chain(model, frame):
        placement = model.jointPlacements[joint_id]
        velocity, acceleration = carry(ca.DM(placement.translation))
        joint = model.joints[joint_id]
        axis, kind = joint_axis_and_kind(joint)
        turn: ca.DM | ca.SX = ca.DM(placement.rotation)
        if kind == "revolute":
            turn = turn @ axis_rotation(axis, q[joint.idx_q])
        velocity, acceleration, omega, alpha = (turn.T @ w for w in (velocity, acceleration, omega, alpha))
        rate, local_axis = dq[joint.idx_v], ca.DM(axis)
        if kind == "revolute":
            alpha = alpha + ca.cross(omega, local_axis) * rate
            omega = omega + local_axis * rate
        else:  # the joint frame's origin slides along the axis: carried there, plus the slide's own
            # velocity and its Coriolis term
            velocity, acceleration = carry(local_axis * q[joint.idx_q])
            velocity = velocity + local_axis * rate
            acceleration = acceleration + 2 * ca.cross(omega, local_axis) * rate
    target = model.frames[model.getFrameId(frame)]
    velocity, acceleration = carry(ca.DM(target.placement.translation))
    turn = ca.DM(target.placement.rotation)
    return turn.T @ velocity, turn.T @ acceleration


@dataclass(frozen=True)
class FrameKinematics:
    """CasADi functions of one frame of a model.

    Attributes:
        position: ``q (nq,) -> p (3,)`` world position [m].
        rotation: ``q -> R (3, 3)`` world orientation.
        jacobian: ``q -> J (3, nq)`` with ``v = J q̇`` the frame origin's world velocity [m/s].
        velocity: ``(q, dq) -> v (3,)`` (= ``J q̇``).
        centripetal: ``(q, dq) -> J̇ q̇ (3,)``, the origin's acceleration when ``q̈ = 0`` [m/s²].
        local_velocity, local_centripetal: ``(q, dq) ->`` the same two in the frame's own axes
            (:func:`frame_local_motion`; the world ones are these turned by ``rotation``).
    """

    position: ca.Function
    rotation: ca.Function
    jacobian: ca.Function
    velocity: ca.Function
    centripetal: ca.Function
    local_velocity: ca.Function
    local_centripetal: ca.Function
    nq: int


def frame_kinematics(model: pin.Model, frame: str) -> FrameKinematics:
    """Build the CasADi kinematics of ``frame`` from ``model``."""
    q = ca.SX.sym("q", model.nq)
    dq = ca.SX.sym("dq", model.nq)
    rotation, position = frame_placement(model, frame, q)
    jacobian = ca.jacobian(position, q)
    local_velocity, local_centripetal = frame_local_motion(model, frame, q, dq)
    velocity, centripetal = rotation @ local_velocity, rotation @ local_centripetal
    return FrameKinematics(
        position=ca.Function("position", [q], [position], ["q"], ["p"]),
        rotation=ca.Function("rotation", [q], [rotation], ["q"], ["R"]),
        jacobian=ca.Function("jacobian", [q], [jacobian], ["q"], ["J"]),
        velocity=ca.Function("velocity", [q, dq], [velocity], ["q", "dq"], ["v"]),
        centripetal=ca.Function("centripetal", [q, dq], [centripetal], ["q", "dq"], ["a"]),
        local_velocity=ca.Function("local_velocity", [q, dq], [local_velocity], ["q", "dq"], ["v"]),
        local_centripetal=ca.Function("local_centripetal", [q, dq], [local_centripetal], ["q", "dq"], ["a"]),
        nq=int(model.nq),
    )
