"""Safety of a throw's motion: no self-collision, no ball strike after release, nothing below z = 0.

Pinocchio's COLLISION geometry of the URDF on the planning model, fingers closed, plus the
grasped ball on the last link, a free ball for the flight and the base plane z = 0; every
distance is coal's (through ``pinocchio.computeDistances``), for shapes of any kind. Pairs
checked (:func:`self_pairs` documents the exclusions):

* self: every pair of links that are neither one rigid body nor parent and child (those touch at
  their joint at every angle), the grasped ball counting as part of the hand. A joint whose axis
  is the axis of a cylinder next to it (or runs through a sphere's centre) turns that shape in
  place, so it does not move the pair (on the iiwa the twist joints A1, A3, A5 and A7 turn the
  link cylinders about their own axes). A pair that only one joint moves (e.g. link 5 and link 7,
  moved by A6 alone) is swept once over that joint's range; it is dropped if it never comes
  near, otherwise the stroke's range of that joint is checked against the sweep (on the iiwa only
  link 5–link 7 remains: the primitive wrist cylinders meet for |A6| beyond about 105°);
* floor: every link from the second joint on, the hand and the grasped ball against the
  halfspace z <= 0 (the base link stands on it, the first link turns upright on it);
* ball: the flying ball against every link, the palm and fingers only after
  :data:`GRIPPER_EXIT_WINDOW` (until then ``verify.release_exit_margin`` checks them with the
  fingers opening; this model's fingers stay closed on the released ball).

Continuity, not just samples: the stroke is the joint line ``q(s) = q_pre + s·u``, and a point of
link b moves relative to link a by at most ``Σ |u_i| ρ_i`` per unit of ``s`` (joints between them;
``ρ_i`` bounds the distance of the distal geometry from joint i). A distance is Lipschitz with that
rate, so an interval between samples with distances ``d_a, d_b`` is safe when
``(d_a − m) + (d_b − m) >= rate·Δs``; samples are placed by that rule (long steps where the robot is far
from itself) and an interval is split until it is certified or shorter than ``2·RESOLUTION/rate``.
The ball's rate is its speed plus the robot's fastest point, in time.

A checker may be used from many threads at once: each thread has its own Pinocchio and coal
workspaces.
"""

from __future__ import annotations

import bisect
import math
import threading
from collections.abc import Callable
from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from .ballistics import GRAVITY
from .errors import PlanCheckFailed
from .robot import Robot
from .trajectory import ThrowTrajectory

SELF_MARGIN = 5e-3
"""Smallest clearance [m] required between two links (and the grasped ball) along the stroke."""
FLOOR_MARGIN = 5e-3
"""Smallest height [m] required of every moving link above the base plane z = 0."""
BALL_MARGIN = 5e-3
"""Smallest gap [m] required between the flying ball and the robot."""
RESOLUTION = 1e-3
"""Slack [m] of the continuous certificate: an interval is not split below ``2·RESOLUTION/rate``."""
BALL_WINDOW = 0.5
"""How long after release [s] the ball is checked at most."""
BALL_FAR = 0.5
"""The ball check ends once the ball is this far [m] from every link it is checked against."""
GRIPPER_EXIT_WINDOW = 0.25
"""The palm and fingers are left to ``verify.release_exit_margin`` for this long after release [s]."""
TABLE_STEP = math.radians(0.5)
"""Angle step [rad] of the tables of pairs that only one joint moves."""
GRASPED_BALL = "ball (grasped)"
GRIPPER_LINKS = ("wsg_body", "wsg_left_finger", "wsg_right_finger")
"""The gripper's links: the ball is checked against them only after :data:`GRIPPER_EXIT_WINDOW`."""
ON_AXIS = 1e-9
"""How far [m, or the sine of an angle] a shape may be off a joint's axis and still turn in place."""


@dataclass(frozen=True)
class SafetyReport:
    """Clearances of one plan's motion; every one must be positive for the plan to be safe.

    Attributes:
        self_distance: smallest sampled distance [m] between two links along the stroke (where
            the capsules holding the links certified the stroke, their lower bound of it), and
            ``self_pair`` (link names), at path fraction ``self_at`` of the stroke.
        ball_distance: smallest sampled gap [m] between the flying ball and the robot, against
            ``ball_link``, at ``ball_at`` [s] after release.
        floor_height: lowest sampled height [m] of any moving link above z = 0 (``floor_link``,
            at path fraction ``floor_at``).
        samples: configurations evaluated. problems: what failed, in words (empty when safe).
    """

    self_distance: float
    self_pair: tuple[str, str]
    self_at: float
    ball_distance: float
    ball_link: str
    ball_at: float
    floor_height: float
    floor_link: str
    floor_at: float
    samples: int
    problems: tuple[str, ...] = ()

    @property
    def safe(self) -> bool:
        return not self.problems

    def raise_if_unsafe(self) -> None:
        """Raise :class:`PlanCheckFailed` naming the links, if any check failed."""
        if self.problems:
            raise PlanCheckFailed("unsafe motion: " + "; ".join(self.problems))


def _name(model: pin.Model, geometry: pin.GeometryObject) -> str:
    return GRASPED_BALL if geometry.name == "ball_grasped" else str(model.frames[geometry.parentFrame].name)


def self_pairs(model: pin.Model, geometry: pin.GeometryModel) -> tuple[list[tuple[int, int]], list[str]]:
    """The self-collision pairs (geometry indices), and the excluded ones with the reason.

    Excluded: two objects on one joint (link 7, the palm, the locked fingers and the grasped ball are
    one rigid body); parent and child links (their cylinders meet at the shared joint by
    construction, at every angle). Every other pair is checked, the grasped ball with every link the
    palm is checked with.
    """
    keep, excluded = [], []
    robot = [i for i, g in enumerate(geometry.geometryObjects) if g.name not in ("floor", "ball_free")]
    for n, i in enumerate(robot):
        for j in robot[n + 1:]:
            a, b = geometry.geometryObjects[i], geometry.geometryObjects[j]
            names = f"{_name(model, a)}–{_name(model, b)}"
            if a.parentJoint == b.parentJoint:
                excluded.append(f"{names}: one rigid body")
            elif model.parents[max(a.parentJoint, b.parentJoint)] == min(a.parentJoint, b.parentJoint):
                excluded.append(f"{names}: parent and child, touching at their joint")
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


@dataclass(frozen=True)
class _JointTable:
    """Distance [m] of a pair against the one joint that moves it, and the angle cells not certified."""

    pair: int
    joint: int
    angles: list[float]
    distances: list[float]
    unsafe: tuple[tuple[float, float], ...]


@dataclass(frozen=True, eq=False)
class _Group:
    """Pairs evaluated together (one coal workspace per thread with only them active), and the
    joints that move them (indices into q)."""

    pairs: tuple[int, ...]
    joints: np.ndarray

    @property
    def size(self) -> int:
        return len(self.pairs)


class _Workspace:
    """One thread's Pinocchio data and coal data of each group."""

    def __init__(self, checker: SafetyChecker) -> None:
        self.data = checker.model.createData()
        self._geometry = checker.geometry
        self._groups: dict[int, tuple[pin.GeometryData, object]] = {}

    def of(self, group: _Group) -> tuple[pin.GeometryData, object]:
        """The coal workspace with only ``group``'s pairs active, and its distance results."""
        found = self._groups.get(id(group))
        if found is None:
            data = pin.GeometryData(self._geometry)
            data.deactivateAllCollisionPairs()
            for k in group.pairs:
                data.activateCollisionPair(k)
            found = self._groups[id(group)] = (data, data.distanceResults)  # held: each read makes a proxy
        return found


class SafetyChecker:
    """Collision and floor checks of a robot's throws; build with :func:`safety_checker` (cached).

    Immutable once built; the mutable workspaces are per thread.
    """

    def __init__(self, robot: Robot) -> None:
        full = robot.full_model
        full_geometry = pin.buildGeomFromUrdf(full, str(robot.urdf_path), pin.GeometryType.COLLISION)
        finger_ids = [full.getJointId(j) for j in robot.gripper["finger_joints"]]
        closed = pin.neutral(full)
        for jid in finger_ids:
            closed[full.joints[jid].idx_q] = robot.ball.radius
        # The same reduction as robot.load_robot, with the geometry carried along.
        self.model, self.geometry = pin.buildReducedModel(full, full_geometry, finger_ids, closed)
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
        self.names = [_name(self.model, g) for g in gm.geometryObjects]
        joint_of = [int(g.parentJoint) for g in gm.geometryObjects]
        self.reach = self._reach(joint_of)
        pairs, self.excluded = self_pairs(self.model, gm)
        # Self pairs grouped by the first joint that moves them (rates from it to the last joint).
        by_first: dict[int, list[int]] = {}
        one_joint: list[tuple[int, int]] = []
        for i, j in pairs:
            proximal, distal = sorted((gm.geometryObjects[i], gm.geometryObjects[j]), key=lambda g: g.parentJoint)
            # No joint moves a pair whose shapes all turn in place (link 4 and link 6's sphere on the
            # iiwa): its distance is constant, and a sweep of the distal joint finds it so.
            moving = moving_joints(self.model, proximal, distal) or [int(distal.parentJoint)]
            if len(moving) == 1:
                one_joint.append((self._pair(i, j), moving[0]))
            else:
                by_first.setdefault(moving[0], []).append(self._pair(i, j))
        movers = [i for i, j in enumerate(joint_of) if j >= 2 and i not in (floor, self.ball)]
        arm = [i for i in range(floor) if self.names[i] not in (GRASPED_BALL, *GRIPPER_LINKS)]
        hand = [i for i in range(floor) if self.names[i] in GRIPPER_LINKS]
        self.self_groups = [_Group(tuple(ks), np.arange(first, n_joints) - 1) for first, ks in sorted(by_first.items())]
        self.floor_group = _Group(tuple(self._pair(i, floor) for i in movers), np.arange(2, n_joints) - 1)
        arm_pairs = tuple(self._pair(i, self.ball) for i in arm)
        self.ball_arm = _Group(arm_pairs, np.arange(1, n_joints) - 1)
        self.ball_all = _Group(arm_pairs + tuple(self._pair(i, self.ball) for i in hand), self.ball_arm.joints)
        self._pair_names = [(self.names[pair.first], self.names[pair.second]) for pair in gm.collisionPairs]
        self._local = threading.local()
        self.tables = [t for t in (self._table(k, joint) for k, joint in one_joint) if t.unsafe]
        self.never_close = [f"{'–'.join(self._pair_name(k))}: moved by A{joint} alone, never within "
                            f"{SELF_MARGIN * 1e3:.0f} mm in its range" for k, joint in one_joint
                            if k not in {t.pair for t in self.tables}]

    def _workspace(self) -> _Workspace:
        workspace = getattr(self._local, "workspace", None)
        if workspace is None:
            workspace = self._local.workspace = _Workspace(self)
        return workspace

    def _table(self, pair: int, joint: int) -> _JointTable:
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
        return _JointTable(pair, joint, angles.tolist(), distances.tolist(), unsafe)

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
                    raise RuntimeError(f"{'–'.join(self._pair_name(table.pair))} collide at A{table.joint} = 0")
                if b <= 0.0:
                    lower = max(lower, b)
                else:
                    upper = min(upper, a)
            ranges[table.joint - 1] = (lower, upper)
        return ranges

    def _pair(self, i: int, j: int) -> int:
        self.geometry.addCollisionPair(pin.CollisionPair(i, j))
        return len(self.geometry.collisionPairs) - 1

    def _reach(self, joint_of: list[int]) -> np.ndarray:
        """``ρ_i`` (nq,): a bound [m] on the distance from joint i's origin to any geometry beyond it."""
        model = self.model
        extent = np.zeros(model.njoints)  # farthest geometry point from each joint's origin, own body
        for g, joint in zip(self.geometry.geometryObjects, joint_of):
            if g.name in ("floor", "ball_free"):
                continue  # not part of the arm
            extent[joint] = max(extent[joint], np.linalg.norm(g.placement.translation) + _size(g.geometry))
        reach = extent.copy()
        for joint in range(model.njoints - 1, 0, -1):
            parent = model.parents[joint]
            if parent > 0:
                reach[parent] = max(reach[parent], np.linalg.norm(model.jointPlacements[joint].translation)
                                    + reach[joint])
        return reach[1:]

    def _pair_name(self, k: int) -> tuple[str, str]:
        return self._pair_names[k]

    def _distance(self, workspace: _Workspace, group: _Group, q: np.ndarray) -> tuple[float, int]:
        """The smallest of ``group``'s distances [m] at ``q`` and its pair (coal, kinematics included)."""
        data, results = workspace.of(group)
        k = pin.computeDistances(self.model, workspace.data, self.geometry, data, q)
        return results[k].min_distance, k  # type: ignore[index]

    def self_distance(self, q: np.ndarray) -> tuple[float, tuple[str, str]]:
        """Smallest distance [m] between two checked links at ``q`` (nq,) [rad], and their names."""
        q, workspace = np.asarray(q, dtype=float), self._workspace()
        found = [self._distance(workspace, g, q) for g in self.self_groups]
        best = min((d, self._pair_name(k)) for d, k in found)
        data = workspace.of(self.self_groups[0])[0]
        for table in self.tables:
            pin.updateGeometryPlacements(self.model, workspace.data, self.geometry, data, q)
            d = pin.computeDistance(self.geometry, data, table.pair).min_distance
            best = min(best, (d, self._pair_name(table.pair)))
        return best

    def floor_height(self, q: np.ndarray) -> tuple[float, str]:
        """Lowest height [m] of any moving link above z = 0 at ``q`` (nq,) [rad], and the link."""
        d, k = self._distance(self._workspace(), self.floor_group, np.asarray(q, dtype=float))
        return d, self._pair_name(k)[0]

    def ball_distance(self, q: np.ndarray, position: np.ndarray, *, hand: bool = True) -> tuple[float, str]:
        """Gap [m] between a free ball centred at ``position`` (3,) and the robot at ``q``, and the link;
        the palm and fingers count only with ``hand``."""
        workspace = self._workspace()
        pin.forwardKinematics(self.model, workspace.data, np.asarray(q, float))
        d, k = self._ball_gap(workspace, self.ball_all if hand else self.ball_arm, np.asarray(position, float))
        return d, self._pair_name(k)[0]

    def _ball_gap(self, workspace: _Workspace, group: _Group, position: np.ndarray) -> tuple[float, int]:
        """The free ball's smallest gap [m] to ``group`` and its pair, the robot where the last
        forward kinematics of ``workspace`` left it."""
        data, results = workspace.of(group)
        pin.updateGeometryPlacements(self.model, workspace.data, self.geometry, data)
        data.oMg[self.ball].translation = position
        k = pin.computeDistances(self.geometry, data)
        return results[k].min_distance, k  # type: ignore[index]

    def check(self, trajectory: ThrowTrajectory, release_position: np.ndarray,
              release_velocity: np.ndarray) -> SafetyReport:
        """Check a throw's whole stroke and the ball's flight after release.

        Args:
            trajectory: the throw (the joint line from ``q_pre`` to ``q_post``).
            release_position, release_velocity: (3,) the ball's state at release [m], [m/s].

        Returns:
            The clearances; ``report.raise_if_unsafe()`` raises if any is too small.
        """
        workspace, samples = self._workspace(), [0]
        u, q_pre = trajectory.stroke, trajectory.q_pre
        s_lo, s_hi = trajectory.path_extrema[0]
        s_lo, s_hi = min(0.0, s_lo), max(1.0, s_hi)
        abs_u = np.abs(u)

        def on_stroke(group: _Group, margin: float) -> tuple[float, int, float, bool]:
            rate = float(abs_u[group.joints] @ self.reach[group.joints])
            data, results = workspace.of(group)

            def evaluate(s: float) -> tuple[float, int, float]:
                samples[0] += 1
                k = pin.computeDistances(self.model, workspace.data, self.geometry, data, q_pre + s * u)
                return results[k].min_distance, k, rate  # type: ignore[index]

            d, k, s, ok, _ = _certify(evaluate, s_lo, s_hi, margin)
            return d, k, s, ok

        problems = []
        worst_self = (math.inf, ("", ""), 0.0)
        for group in self.self_groups:
            d, k, s, ok = on_stroke(group, SELF_MARGIN)
            if d < worst_self[0] or not ok:
                worst_self = (d, self._pair_name(k), s)
            if not ok:
                problems.append(f"{' and '.join(worst_self[1])} come within {SELF_MARGIN * 1e3:.0f} mm "
                                f"(sampled {d * 1e3:.1f} mm) at {s:.0%} of the stroke")
        for table in self.tables:
            ends = sorted(float(q_pre[table.joint - 1] + x * u[table.joint - 1]) for x in (s_lo, s_hi))
            first, last = bisect.bisect_left(table.angles, ends[0]), bisect.bisect_right(table.angles, ends[1])
            d = min([*table.distances[max(first - 1, 0):last + 1]])
            if d < worst_self[0]:
                worst_self = (d, self._pair_name(table.pair), float("nan"))
            if any(a < ends[1] and b > ends[0] for a, b in table.unsafe):
                worst_self = (d, self._pair_name(table.pair), float("nan"))
                problems.append(f"{' and '.join(worst_self[1])} come within {SELF_MARGIN * 1e3:.0f} mm "
                                f"(about {d * 1e3:.1f} mm) with A{table.joint} between {math.degrees(ends[0]):.0f}° "
                                f"and {math.degrees(ends[1]):.0f}°")
        floor, k, s_floor, ok = on_stroke(self.floor_group, FLOOR_MARGIN)
        floor_link = self._pair_name(k)[0]
        if not ok:
            problems.append(f"{floor_link} comes within {FLOOR_MARGIN * 1e3:.0f} mm of the base plane z = 0 "
                            f"(sampled {floor * 1e3:.1f} mm) at {s_floor:.0%} of the stroke")
        ball, k, t_ball, ok = self._check_ball(workspace, trajectory, np.asarray(release_position, float),
                                               np.asarray(release_velocity, float), samples)
        ball_link = self._pair_name(k)[0]
        if not ok:
            problems.append(f"the released ball comes within {BALL_MARGIN * 1e3:.0f} mm of {ball_link} "
                            f"(sampled {ball * 1e3:.1f} mm) {t_ball * 1e3:.0f} ms after release")
        return SafetyReport(worst_self[0], worst_self[1], worst_self[2], ball, ball_link, t_ball, floor,
                            floor_link, s_floor, samples[0], tuple(problems))

    def _check_ball(self, workspace: _Workspace, trajectory: ThrowTrajectory, p0: np.ndarray, v0: np.ndarray,
                    samples: list[int]) -> tuple[float, int, float, bool]:
        u, q_pre = trajectory.stroke, trajectory.q_pre
        path = trajectory.segments[1].trajectory  # release to rest; holds its end state past its duration
        gravity = np.array([0.0, 0.0, -GRAVITY])
        ball_speed = float(max(np.linalg.norm(v0), np.linalg.norm(v0 + gravity * BALL_WINDOW)))
        # After release the path speed ṡ never rises, so the robot's speed bound at t holds after t.
        robot_speed = float(np.abs(u) @ self.reach)
        best: tuple[float, int, float, bool] = (math.inf, 0, 0.0, True)
        for group, start, end in ((self.ball_arm, 0.0, GRIPPER_EXIT_WINDOW),
                                  (self.ball_all, GRIPPER_EXIT_WINDOW, BALL_WINDOW)):

            def evaluate(t: float, group: _Group = group) -> tuple[float, int, float]:
                s, ds, _ = path.at_time(t)
                samples[0] += 1
                pin.forwardKinematics(self.model, workspace.data, q_pre + s[0] * u)
                return (*self._ball_gap(workspace, group, p0 + t * (v0 + (0.5 * t) * gravity)),
                        ball_speed + abs(ds[0]) * robot_speed)

            d, k, t, ok, last = _certify(evaluate, start, end, BALL_MARGIN, stop_at=BALL_FAR)
            if d < best[0] or not ok:
                best = (d, k, t, ok)
            if not ok or last < end:  # unsafe, or the ball is far from every link
                break
        return best


def _certify(evaluate: Callable[[float], tuple[float, int, float]], x0: float, x1: float, margin: float,
             stop_at: float = math.inf) -> tuple[float, int, float, bool, float]:
    """Certify ``distance(x) > margin`` on ``[x0, x1]``.

    ``evaluate(x)`` gives the distance, its pair index and a rate bound on ``|d distance/dx|`` valid from
    ``x`` to ``x1``. An interval between samples ``a, b`` is certified when
    ``(d_a − m) + (d_b − m) >= rate_a·(b − a)``; the next sample is placed where that is expected to
    hold (the distance extrapolated from the last two samples), and pulled back until it does.

    Returns:
        The smallest sampled distance, its pair index, where, whether the interval was certified, and
        where the check ended: ``x1``, or earlier with ``stop_at`` at the first sample that far.
    """
    d, k, rate = evaluate(x0)
    best = (d, k, x0)
    if d <= margin:
        return d, k, x0, False, x0
    x, slope = x0, 0.0
    while x < x1 and d < stop_at:
        if rate <= 0.0:
            return best[0], best[1], best[2], True, x1
        shortest = 2.0 * RESOLUTION / rate
        # Covered if the next sample follows the last slope: (d − m) + (d + slope·step − m) = rate·step;
        # a rising distance is taken as flat (it usually levels off, and a step too long costs a sample).
        step = 2.0 * (d - margin) / max(rate - min(slope, 0.0), 1e-12)
        while True:
            if step < shortest:
                return best[0], best[1], best[2], False, x
            xn = min(x + step, x1)
            dn, kn, rate_n = evaluate(xn)
            if dn < best[0]:
                best = (dn, kn, xn)
            if dn > margin and (d - margin) + (dn - margin) >= rate * (xn - x):
                break
            step = min(step / 2, (d - margin + max(dn - margin, 0.0)) / rate)
        slope = (dn - d) / (xn - x)
        x, d, rate = xn, dn, rate_n
    return best[0], best[1], best[2], True, x if d >= stop_at else x1


_CHECKERS: dict[int, tuple[Robot, SafetyChecker]] = {}
_CHECKERS_LOCK = threading.Lock()


def safety_checker(robot: Robot) -> SafetyChecker:
    """The :class:`SafetyChecker` of ``robot``, built once (about 10 ms; once however many
    threads ask at once) and cached."""
    with _CHECKERS_LOCK:
        if id(robot) not in _CHECKERS:  # the robot is kept with it, so its id cannot be reused
            if len(_CHECKERS) >= 8:
                _CHECKERS.pop(next(iter(_CHECKERS)))
            _CHECKERS[id(robot)] = (robot, SafetyChecker(robot))
        return _CHECKERS[id(robot)][1]


def check_motion(robot: Robot, trajectory: ThrowTrajectory, release_position: np.ndarray,
                 release_velocity: np.ndarray) -> SafetyReport:
    """Check a throw's stroke and the ball's flight against the robot and the base plane.

    Args:
        robot: the robot the throw was planned for.
        trajectory: the throw. release_position, release_velocity: (3,) ball state at release [m], [m/s].

    Returns:
        A :class:`SafetyReport`; call ``raise_if_unsafe()`` to turn a failure into
        :class:`PlanCheckFailed`.
    """
    return safety_checker(robot).check(trajectory, release_position, release_velocity)
