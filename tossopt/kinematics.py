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


def _axis_and_kind(joint: pin.JointModel) -> tuple[np.ndarray, str]:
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


def _rotation(axis: np.ndarray, angle: ca.SX) -> ca.SX:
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
    axis, kind = _axis_and_kind(joint)
    angle = q[joint.idx_q]
    if kind == "revolute":
        rotation = rotation @ _rotation(axis, angle)
    else:
        translation = translation + rotation @ (ca.DM(axis) * angle)
    return rotation, translation


def frame_placement(model: pin.Model, frame: str, q: ca.SX) -> tuple[ca.SX, ca.SX]:
    """World rotation (3, 3) and translation (3,) of ``frame`` as CasADi expressions of ``q``."""
    frame_id = model.getFrameId(frame)
    if frame_id >= len(model.frames):
        raise KeyError(f"model has no frame {frame!r}")
    target = model.frames[frame_id]
    chain = []
    joint_id = target.parentJoint
    while joint_id > 0:
        chain.append(joint_id)
        joint_id = model.parents[joint_id]
    rotation: ca.SX = ca.SX.eye(3)
    translation: ca.SX = ca.SX.zeros(3)
    for joint_id in reversed(chain):
        rotation, translation = _through_joint(model, joint_id, rotation, translation, q)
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


@dataclass(frozen=True)
class FrameKinematics:
    """CasADi functions of one frame of a model.

    Attributes:
        position: ``q (nq,) -> p (3,)`` world position [m].
        rotation: ``q -> R (3, 3)`` world orientation.
        jacobian: ``q -> J (3, nq)`` with ``v = J q̇`` the frame origin's world velocity [m/s].
        velocity: ``(q, dq) -> v (3,)``.
        centripetal: ``(q, dq) -> J̇ q̇ (3,)``, the origin's acceleration when ``q̈ = 0`` [m/s²].
    """

    position: ca.Function
    rotation: ca.Function
    jacobian: ca.Function
    velocity: ca.Function
    centripetal: ca.Function
    nq: int


def frame_kinematics(model: pin.Model, frame: str) -> FrameKinematics:
    """Build the CasADi kinematics of ``frame`` from ``model``."""
    q = ca.SX.sym("q", model.nq)
    dq = ca.SX.sym("dq", model.nq)
    rotation, position = frame_placement(model, frame, q)
    jacobian = ca.jacobian(position, q)
    velocity = jacobian @ dq
    centripetal = ca.jtimes(velocity, q, dq)
    return FrameKinematics(
        position=ca.Function("position", [q], [position], ["q"], ["p"]),
        rotation=ca.Function("rotation", [q], [rotation], ["q"], ["R"]),
        jacobian=ca.Function("jacobian", [q], [jacobian], ["q"], ["J"]),
        velocity=ca.Function("velocity", [q, dq], [velocity], ["q", "dq"], ["v"]),
        centripetal=ca.Function("centripetal", [q, dq], [centripetal], ["q", "dq"], ["a"]),
        nq=int(model.nq),
    )
