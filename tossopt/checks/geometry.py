"""A robot's collision geometry for the safety checks, and its distances (coal).

Pinocchio's COLLISION geometry of the URDF on the planning model, fingers closed, plus the
grasped ball on the last link, a free ball for the flight and the base plane z = 0; every
distance is coal's (through ``pinocchio.computeDistances``), for shapes of any kind. The pairs
(:mod:`tossopt.checks.pairs`) are evaluated in groups, each group with a coal workspace of its own
per thread:

* self: the self pairs, grouped by the first joint that moves them. A pair that only one joint
  moves (e.g. link 5 and link 7, moved by A6 alone) is swept once over that joint's range; it is
  dropped if it never comes near, otherwise kept as a :class:`JointTable` (on the iiwa only link
  5–link 7 remains: the primitive wrist cylinders meet for |A6| beyond about 105°);
* floor: every link from the second joint on, the hand and the grasped ball against the
  halfspace z <= 0 (the base link stands on it, the first link turns upright on it);
* ball: the flying ball against every link of the arm, and against the arm and the hand.

A model may be used from many threads at once: each thread has its own Pinocchio and coal
workspaces.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from ..robot import Robot
from .pairs import GRASPED_BALL, geometry_name, joint_reach, moving_joints, self_pairs

SELF_MARGIN = 5e-3
"""Smallest clearance [m] required between two links (and the grasped ball) along the stroke."""
TABLE_STEP = math.radians(0.5)
"""Angle step [rad] of the tables of pairs that only one joint moves."""


@dataclass(frozen=True)
class JointTable:
    """Distance [m] of a pair against the one joint that moves it, and the angle cells not certified."""

    pair: int
    joint: int
    angles: list[float]
    distances: list[float]
    unsafe: tuple[tuple[float, float], ...]


@dataclass(frozen=True, eq=False)
class PairGroup:
    """Pairs evaluated together (one coal workspace per thread with only them active), and the
    joints that move them (indices into q)."""

    pairs: tuple[int, ...]
    joints: np.ndarray

    @property
    def size(self) -> int:
        return len(self.pairs)


class Workspace:
    """One thread's Pinocchio data and coal data of each group."""

    def __init__(self, checker: CollisionModel) -> None:
        self.data = checker.model.createData()
        self._geometry = checker.geometry
        self._groups: dict[int, tuple[pin.GeometryData, object]] = {}

    def of(self, group: PairGroup) -> tuple[pin.GeometryData, object]:
        """The coal workspace with only ``group``'s pairs active, and its distance results."""
        found = self._groups.get(id(group))
        if found is None:
            data = pin.GeometryData(self._geometry)
            data.deactivateAllCollisionPairs()
            for k in group.pairs:
                data.activateCollisionPair(k)
            found = self._groups[id(group)] = (data, data.distanceResults)  # held: each read makes a proxy
        return found


def convex_hulls(geometry: pin.GeometryModel) -> None:
    """Replace every mesh of ``geometry`` by its convex hull (coal's), in place.

    coal's distance between two triangle soups is unsigned (0 once they overlap) and slow; between
    convex shapes it is GJK/EPA's signed distance, which the certificate of the stroke needs. The
    collision meshes of example-robot-data's arms are one convex-ish shell per link.
    """
    for obj in geometry.geometryObjects:
        shape = obj.geometry
        if isinstance(shape, coal.BVHModelBase):
            shape.buildConvexRepresentation(False)
            obj.geometry = shape.convex


class CollisionModel:
    """A robot's collision geometry, its pair groups and their distances at any configuration.

    Immutable once built; the mutable workspaces are per thread (:meth:`workspace`).
    """

    def __init__(self, robot: Robot) -> None:
        full = robot.full_model
        full_geometry = pin.buildGeomFromUrdf(full, str(robot.urdf_path), pin.GeometryType.COLLISION)
        convex_hulls(full_geometry)
        # The same reduction as robot.load_robot, with the geometry carried along.
        self.model, self.geometry = pin.buildReducedModel(full, full_geometry, robot.finger_joint_ids(),
                                                          robot.grip_configuration())
        if self.model.nq != robot.model.nq or list(self.model.names) != list(robot.model.names):
            raise RuntimeError("collision model disagrees with the planning model's joints")
        gm, radius, n_joints = self.geometry, robot.ball.radius, int(self.model.njoints)
        frame = self.model.frames[self.model.getFrameId(robot.object_frame)]
        gm.addGeometryObject(pin.GeometryObject("ball_grasped", frame.parentJoint, self.model.getFrameId(
            robot.object_frame), frame.placement, coal.Sphere(radius)))
        floor = gm.addGeometryObject(pin.GeometryObject("floor", 0, 0, pin.SE3.Identity(),
                                                        coal.Halfspace(np.array([0.0, 0.0, 1.0]), 0.0)))
        self.ball = gm.addGeometryObject(pin.GeometryObject("ball_free", 0, 0, pin.SE3.Identity(),
                                                            coal.Sphere(radius)))
        self.names = [geometry_name(self.model, g) for g in gm.geometryObjects]
        joint_of = [int(g.parentJoint) for g in gm.geometryObjects]
        self.reach = joint_reach(self.model, gm)
        pairs, self.excluded = self_pairs(self.model, gm, robot.srdf_path)
        # Self pairs grouped by the first joint that moves them (rates from it to the last joint).
        by_first: dict[int, list[int]] = {}
        one_joint: list[tuple[int, int]] = []
        for i, j in pairs:
            proximal, distal = sorted((gm.geometryObjects[i], gm.geometryObjects[j]), key=lambda g: g.parentJoint)
            # No joint moves a pair whose shapes all turn in place (link 4 and link 6's sphere on the
            # iiwa): its distance is constant, and a sweep of the distal joint finds it so.
            moving = moving_joints(self.model, proximal, distal) or [int(distal.parentJoint)]
            if len(moving) == 1:
                one_joint.append((self._add_pair(i, j), moving[0]))
            else:
                by_first.setdefault(moving[0], []).append(self._add_pair(i, j))
        movers = [i for i, j in enumerate(joint_of) if j >= 2 and i not in (floor, self.ball)]
        gripper_links = robot.gripper.links
        arm = [i for i in range(floor) if self.names[i] not in (GRASPED_BALL, *gripper_links)]
        hand = [i for i in range(floor) if self.names[i] in gripper_links]
        self.self_groups = [PairGroup(tuple(ks), np.arange(first, n_joints) - 1)
                            for first, ks in sorted(by_first.items())]
        self.floor_group = PairGroup(tuple(self._add_pair(i, floor) for i in movers), np.arange(2, n_joints) - 1)
        arm_pairs = tuple(self._add_pair(i, self.ball) for i in arm)
        self.ball_arm = PairGroup(arm_pairs, np.arange(1, n_joints) - 1)
        self.ball_all = PairGroup(arm_pairs + tuple(self._add_pair(i, self.ball) for i in hand), self.ball_arm.joints)
        self._pair_names = [(self.names[pair.first], self.names[pair.second]) for pair in gm.collisionPairs]
        self._local = threading.local()
        self.tables = [t for t in (self._table(k, joint) for k, joint in one_joint) if t.unsafe]
        self.never_close = [f"{'–'.join(self.pair_name(k))}: moved by A{joint} alone, never within "
                            f"{SELF_MARGIN * 1e3:.0f} mm in its range" for k, joint in one_joint
                            if k not in {t.pair for t in self.tables}]

    def workspace(self) -> Workspace:
        """This thread's workspace (made on its first use)."""
        workspace = getattr(self._local, "workspace", None)
        if workspace is None:
            workspace = self._local.workspace = Workspace(self)
        return workspace

    def _table(self, pair: int, joint: int) -> JointTable:
        """Sweep ``joint`` over its range for a pair only it moves; keep the cells that are not certified."""
        lo, hi = self.model.lowerPositionLimit[joint - 1], self.model.upperPositionLimit[joint - 1]
        angles = np.linspace(lo, hi, int(math.ceil((hi - lo) / TABLE_STEP)) + 1)
        data, geometry_data = self.model.createData(), pin.GeometryData(self.geometry)
        q = pin.neutral(self.model)
        distances = np.empty(angles.size)
        for n, angle in enumerate(angles):
            q[joint - 1] = angle
            pin.updateGeometryPlacements(self.model, data, self.geometry, geometry_data, q)
            distances[n] = pin.computeDistance(self.geometry, geometry_data, pair).min_distance
        slack = self.reach[joint - 1] * (angles[1] - angles[0])
        bad = distances[:-1] + distances[1:] - 2 * SELF_MARGIN < slack
        unsafe = tuple((float(angles[n]), float(angles[n + 1])) for n in np.flatnonzero(bad))
        return JointTable(pair, joint, angles.tolist(), distances.tolist(), unsafe)

    def joint_ranges(self) -> dict[int, tuple[float, float]]:
        """Per joint (0-based index), the widest range ``(lower, upper)`` [rad] about 0 in which
        every pair that joint alone moves keeps :data:`SELF_MARGIN` (from the sweeps): a bound
        the planner can put on the stroke, so that the check after it seldom refuses a throw.
        Joints that no pair narrows are absent."""
        ranges: dict[int, tuple[float, float]] = {}
        for table in self.tables:
            lower, upper = ranges.get(table.joint - 1, (-math.inf, math.inf))
            for a, b in table.unsafe:
                if a < 0.0 < b:
                    raise RuntimeError(f"{'–'.join(self.pair_name(table.pair))} collide at A{table.joint} = 0")
                if b <= 0.0:
                    lower = max(lower, b)
                else:
                    upper = min(upper, a)
            ranges[table.joint - 1] = (lower, upper)
        return ranges

    def _add_pair(self, i: int, j: int) -> int:
        self.geometry.addCollisionPair(pin.CollisionPair(i, j))
        return len(self.geometry.collisionPairs) - 1

    def pair_name(self, k: int) -> tuple[str, str]:
        """The names of the two objects of collision pair ``k``."""
        return self._pair_names[k]

    def _distance(self, workspace: Workspace, group: PairGroup, q: np.ndarray) -> tuple[float, int]:
        """The smallest of ``group``'s distances [m] at ``q`` and its pair (coal, kinematics included)."""
        data, results = workspace.of(group)
        k = pin.computeDistances(self.model, workspace.data, self.geometry, data, q)
        return results[k].min_distance, k  # type: ignore[index]

    def self_distance(self, q: np.ndarray) -> tuple[float, tuple[str, str]]:
        """Smallest distance [m] between two checked links at ``q`` (nq,) [rad], and their names."""
        q, workspace = np.asarray(q, dtype=float), self.workspace()
        found = [self._distance(workspace, g, q) for g in self.self_groups]
        best = min((d, self.pair_name(k)) for d, k in found)
        data = workspace.of(self.self_groups[0])[0]
        for table in self.tables:
            pin.updateGeometryPlacements(self.model, workspace.data, self.geometry, data, q)
            d = pin.computeDistance(self.geometry, data, table.pair).min_distance
            best = min(best, (d, self.pair_name(table.pair)))
        return best

    def floor_height(self, q: np.ndarray) -> tuple[float, str]:
        """Lowest height [m] of any moving link above z = 0 at ``q`` (nq,) [rad], and the link."""
        d, k = self._distance(self.workspace(), self.floor_group, np.asarray(q, dtype=float))
        return d, self.pair_name(k)[0]

    def ball_distance(self, q: np.ndarray, position: np.ndarray, *, hand: bool = True) -> tuple[float, str]:
        """Gap [m] between a free ball centred at ``position`` (3,) and the robot at ``q``, and the link;
        the palm and fingers count only with ``hand``."""
        workspace = self.workspace()
        pin.forwardKinematics(self.model, workspace.data, np.asarray(q, float))
        d, k = self.ball_gap(workspace, self.ball_all if hand else self.ball_arm, np.asarray(position, float))
        return d, self.pair_name(k)[0]

    def ball_gap(self, workspace: Workspace, group: PairGroup, position: np.ndarray) -> tuple[float, int]:
        """The free ball's smallest gap [m] to ``group`` and its pair, the robot where the last
        forward kinematics of ``workspace`` left it."""
        data, results = workspace.of(group)
        pin.updateGeometryPlacements(self.model, workspace.data, self.geometry, data)
        data.oMg[self.ball].translation = position
        k = pin.computeDistances(self.geometry, data)
        return results[k].min_distance, k  # type: ignore[index]
