"""Which pairs of a robot's collision geometry are checked, and which joints move each pair.

Self pairs are every pair of links that are neither one rigid body nor parent and child (those
touch at their joint at every angle), the grasped ball counting as part of the hand
(:func:`self_pairs`). A joint whose axis is the axis of a cylinder next to it (or runs through a
sphere's centre) turns that shape in place, so it does not move the pair (on the iiwa the twist
joints A1, A3, A5 and A7 turn the link cylinders about their own axes): :func:`moving_joints`.
How fast a distance can change along a stroke is bounded with each joint's reach
(:func:`joint_reach`).
"""

from __future__ import annotations

import math
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin

GRASPED_BALL = "ball (grasped)"
"""The name of the grasped ball in pair names."""
ON_AXIS = 1e-9
"""How far [m, or the sine of an angle] a shape may be off a joint's axis and still turn in place."""
NOT_ARM = ("floor", "ball_free")
"""The geometry objects that are no part of the robot: the base plane and the flying ball."""


def geometry_name(model: pin.Model, geometry: pin.GeometryObject) -> str:
    """The name of a geometry object in pair names: its frame's, or :data:`GRASPED_BALL`."""
    return GRASPED_BALL if geometry.name == "ball_grasped" else str(model.frames[geometry.parentFrame].name)


def srdf_disabled(model: pin.Model, geometry: pin.GeometryModel, srdf: Path) -> set[tuple[int, int]]:
    """The geometry pairs an SRDF's ``disable_collisions`` entries switch off (Pinocchio's
    ``removeCollisionPairs`` on a copy holding every pair)."""
    every = geometry.copy()
    every.addAllCollisionPairs()
    before = {(p.first, p.second) for p in every.collisionPairs}
    pin.removeCollisionPairs(model, every, str(srdf), False)
    return before - {(p.first, p.second) for p in every.collisionPairs}


def self_pairs(model: pin.Model, geometry: pin.GeometryModel,
               srdf: Path | None = None) -> tuple[list[tuple[int, int]], list[str]]:
    """The self-collision pairs (geometry indices), and the excluded ones with the reason.

    Excluded: two objects on one joint (link 7, the palm, the locked fingers and the grasped ball are
    one rigid body); parent and child links (their cylinders meet at the shared joint by
    construction, at every angle); pairs the arm's SRDF disables (its maker found them adjacent or
    never in contact). Every other pair is checked, the grasped ball with every link the palm is
    checked with.
    """
    keep, excluded = [], []
    disabled = srdf_disabled(model, geometry, srdf) if srdf is not None else set()
    robot = [i for i, g in enumerate(geometry.geometryObjects) if g.name not in NOT_ARM]
    for n, i in enumerate(robot):
        for j in robot[n + 1:]:
            a, b = geometry.geometryObjects[i], geometry.geometryObjects[j]
            names = f"{geometry_name(model, a)}–{geometry_name(model, b)}"
            if a.parentJoint == b.parentJoint:
                excluded.append(f"{names}: one rigid body")
            elif model.parents[max(a.parentJoint, b.parentJoint)] == min(a.parentJoint, b.parentJoint):
                excluded.append(f"{names}: parent and child, touching at their joint")
            elif (i, j) in disabled:
                excluded.append(f"{names}: disabled by the SRDF")
            else:
                keep.append((i, j))
    return keep, excluded


def _turns_in_place(shape: coal.CollisionGeometry, placement: pin.SE3, origin: np.ndarray,
                    axis: np.ndarray) -> bool:
    """Whether turning about the line through ``origin`` along ``axis`` (unit) leaves the shape at
    ``placement`` (all in one frame) where it was: a sphere centred on the line, a cylinder on it."""
    off_axis = np.cross(placement.translation - origin, axis)
    if np.linalg.norm(off_axis) > ON_AXIS:
        return False
    if isinstance(shape, coal.Sphere):
        return True
    return isinstance(shape, coal.Cylinder) and bool(np.linalg.norm(np.cross(placement.rotation[:, 2], axis))
                                                     <= ON_AXIS)


def moving_joints(model: pin.Model, proximal: pin.GeometryObject, distal: pin.GeometryObject) -> list[int]:
    """The joints (ids) that change the distance between two geometries of a chain, the proximal
    one on an ancestor of the distal one's joint: those between them, less the first if it turns
    the proximal shape in place and the last if it turns the distal shape in place."""
    a, b = int(proximal.parentJoint), int(distal.parentJoint)
    joints = [int(j) for j in model.supports[b] if j not in set(model.supports[a])]
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))

    def axis_of(joint: int) -> tuple[np.ndarray, np.ndarray] | None:
        subspace = np.asarray(data.joints[joint].S).ravel()  # (linear, angular) in the joint's frame
        if subspace.size != 6 or np.any(subspace[:3] != 0.0):
            return None  # a prismatic or multi-DOF joint moves everything beyond it
        return np.zeros(3), subspace[3:] / np.linalg.norm(subspace[3:])

    if joints and model.parents[joints[0]] == a and (turn := axis_of(joints[0])) is not None:
        placement = model.jointPlacements[joints[0]]  # the joint in the proximal body's frame
        if _turns_in_place(proximal.geometry, proximal.placement, placement.translation,
                           placement.rotation @ turn[1]):
            joints = joints[1:]
    if joints and joints[-1] == b and (turn := axis_of(b)) is not None and _turns_in_place(
            distal.geometry, distal.placement, *turn):
        joints = joints[:-1]
    return joints


def _size(shape: coal.CollisionGeometry) -> float:
    """The largest distance [m] of a point of ``shape`` from its frame's origin."""
    if isinstance(shape, coal.Sphere):
        return float(shape.radius)
    if isinstance(shape, coal.Cylinder):
        return math.hypot(shape.halfLength, shape.radius)
    if isinstance(shape, coal.Box):
        return float(np.linalg.norm(shape.halfSide))
    shape.computeLocalAABB()  # any other shape: the farthest corner of its bounding box
    box = shape.aabb_local
    return float(np.linalg.norm(np.maximum(np.abs(np.asarray(box.min_)), np.abs(np.asarray(box.max_)))))


def joint_reach(model: pin.Model, geometry: pin.GeometryModel) -> np.ndarray:
    """``ρ_i`` (nq,): a bound [m] on the distance from joint i's origin to any geometry beyond it.

    A point of the robot beyond joint i moves at most ``|q̇_i| ρ_i`` through that joint alone.
    """
    extent = np.zeros(model.njoints)  # farthest geometry point from each joint's origin, own body
    for g in geometry.geometryObjects:
        if g.name in NOT_ARM:
            continue  # not part of the arm
        joint = int(g.parentJoint)
        extent[joint] = max(extent[joint], np.linalg.norm(g.placement.translation) + _size(g.geometry))
    reach = extent.copy()
    for joint in range(model.njoints - 1, 0, -1):
        parent = model.parents[joint]
        if parent > 0:
            reach[parent] = max(reach[parent], np.linalg.norm(model.jointPlacements[joint].translation)
                                + reach[joint])
    return reach[1:]
