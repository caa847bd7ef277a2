"""Safety of a throw's motion: no self-collision, no ball strike after release, nothing below z = 0.

Pinocchio's COLLISION geometry of the URDF (primitive cylinders and boxes, computed by coal) on the
7-DOF planning model, fingers closed, plus the grasped ball on link 7, a free ball for the flight
and the base plane z = 0. Pairs checked (:func:`self_pairs` documents the exclusions):

* self: every pair of links that are neither one rigid body nor parent and child (those touch at
  their joint at every angle), the grasped ball counting as part of the hand. A pair that only one
  joint moves (the twist joints A1, A3, A5, A7 turn the link cylinders about their own axes: e.g.
  link 5 and link 7, moved by A6 alone) is swept once over that joint's range; it is dropped if it
  never comes near, otherwise the stroke's range of that joint is checked against the sweep (only
  link 5–link 7 remains: the primitive wrist cylinders meet for |A6| beyond about 105°);
* floor: every link from A2 on, the hand and the grasped ball against the halfspace z <= 0 (the
  base link stands on it, link 1 turns upright on it);
* ball: the flying ball against every link, the palm and fingers only after
  :data:`GRIPPER_EXIT_WINDOW` (until then ``verify.release_exit_margin`` checks them with the
  fingers opening; this model's fingers stay closed on the released ball).

Each sample's distances come from closed forms of the primitives, compiled (in about half of
coal's time): the floor from each primitive's lowest point and the ball from its
distance to each primitive, both exact (equal to coal's); two links from capsules holding them, a
lower bound (exact where one is a sphere). Where the capsules do not certify a stroke (two links
within a few centimetres), coal's own distances decide.

Continuity, not just samples: the stroke is the joint line ``q(s) = q_pre + s·u``, and a point of
link b moves relative to link a by at most ``Σ |u_i| ρ_i`` per unit of ``s`` (joints between them;
``ρ_i`` bounds the distance of the distal geometry from joint i). A distance is Lipschitz with that
rate, so an interval between samples with distances ``d_a, d_b`` is safe when
``(d_a − m) + (d_b − m) >= rate·Δs``; samples are placed by that rule (long steps where the robot is far
from itself) and an interval is split until it is certified or shorter than ``2·RESOLUTION/rate``.
The ball's rate is its speed plus the robot's fastest point, in time. Where a C compiler is, the
certificate over the closed-form bounds runs compiled (``certify.c``), sample for sample the same.
"""

from __future__ import annotations

import bisect
import ctypes
import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import casadi as ca
import coal
import numpy as np
import pinocchio as pin

from .ballistics import GRAVITY
from .codegen import CompiledFunction, CompiledLibrary
from .errors import PlanCheckFailed
from .kinematics import joint_placements
from .robot import Robot
from .trajectory import ThrowTrajectory, _Segment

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
TWIST_JOINTS = (1, 3, 5, 7)
"""Joints that turn the link cylinders on both sides of them about the cylinders' own axes."""
TABLE_STEP = math.radians(0.5)
"""Angle step [rad] of the tables of pairs that only one joint moves."""
HAND_LINKS = ("iiwa_link_7", "wsg_body", "wsg_left_finger", "wsg_right_finger", "ball (grasped)")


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
    return "ball (grasped)" if geometry.name == "ball_grasped" else str(model.frames[geometry.parentFrame].name)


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


def _moving_joints(a: int, b: int, distal_is_cylinder: bool) -> list[int]:
    """The joints that change the distance between bodies on joints ``a < b``: a twist joint next to a
    cylinder turns it about its own axis (the base cylinder stands on A1's axis)."""
    joints = list(range(a + 1, b + 1))
    if joints[0] in TWIST_JOINTS:
        joints = joints[1:]
    if distal_is_cylinder and joints and joints[-1] == b and b in TWIST_JOINTS:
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


class _Group:
    """Pairs evaluated together: one GeometryData with only them active, and the joints moving them."""

    def __init__(self, geometry: pin.GeometryModel, pairs: list[int], joints: list[int]) -> None:
        self.data = pin.GeometryData(geometry)
        self.data.deactivateAllCollisionPairs()
        for k in pairs:
            self.data.activateCollisionPair(k)
        self.joints = np.array(joints, dtype=int) - 1  # indices into q
        self.pairs = list(pairs)
        self.size = len(pairs)
        self.results = self.data.distanceResults  # held once: each attribute read makes a new proxy


_CERTIFY_SOURCE = Path(__file__).with_name("certify.c")
"""The C twin of :func:`_certify` over a compiled bound function (:meth:`_Bounds.certify`)."""
_CERTIFY_ARGTYPES: list[Any] = ([ctypes.c_void_p, ctypes.c_longlong] + [ctypes.c_void_p] * 5 + [ctypes.c_double] * 9
                                + [ctypes.c_void_p] * 4)
_SEGMENT_ARGTYPES: list[Any] = ([ctypes.c_void_p] * 2 + [ctypes.c_double] * 3 + [ctypes.c_longlong]
                                + [ctypes.c_void_p] * 8)


@functools.cache
def _certifier() -> CompiledLibrary:
    """The compiled certificate (one small library, shared by every robot's bound functions)."""
    return CompiledLibrary([], "certify", extra_source=_CERTIFY_SOURCE.read_text(), optimisation="-O2")


class _Bounds:
    """A compiled function of one sample giving a bound per collision pair (the sample first, then
    the inputs shared by a check's samples, set once by :meth:`share`)."""

    def __init__(self, function: ca.Function, name: str, pairs: list[int]) -> None:
        self._compiled = CompiledFunction(function, name, optimisation="-O3")
        self._inputs = [np.zeros(int(function.numel_in(i))) for i in range(function.n_in())]
        self._output = np.zeros(int(function.numel_out(0)))
        self._result = np.zeros(6)
        self._native: tuple[Any, Any, tuple[int | None, ...]] | None = None  # see _native_function
        self.pairs = pairs

    def wait(self, timeout: float | None = None) -> bool:
        return _certifier().wait(timeout) and self._compiled.wait(timeout)

    def share(self, *values: np.ndarray) -> None:
        for buffer, value in zip(self._inputs[1:], values):
            buffer[:] = value

    def values(self, sample: float | tuple[float, float]) -> np.ndarray:
        """Every pair's bound at ``sample`` (a view, valid until the next evaluation)."""
        self._inputs[0][:] = sample
        self._compiled.evaluate(self._inputs, self._output)
        return self._output

    def __call__(self, sample: float | tuple[float, float], columns: int | None = None) -> tuple[float, int]:
        """The smallest bound (over the first ``columns`` pairs, or all) at ``sample``, and its pair."""
        values = self.values(sample)[:columns]
        k = int(values.argmin())
        return float(values[k]), self.pairs[k]

    def _native_function(self) -> tuple[Any, Any, tuple[int | None, ...]] | None:
        """The compiled certificate and segment pass, and the addresses their calls pass for this
        bound (its function, its shared inputs, output and work arrays, held by this object), once
        it and the certifier are compiled."""
        if self._native is None:
            compiled, cdll = self._compiled._compiled, _certifier().cdll
            if cdll is None or compiled is None:
                return None
            certify, segment = cdll.tossopt_certify, cdll.tossopt_segment_min
            certify.argtypes, certify.restype = _CERTIFY_ARGTYPES, ctypes.c_int
            segment.argtypes, segment.restype = _SEGMENT_ARGTYPES, ctypes.c_int
            function = ctypes.cast(ctypes.CDLL(str(self._compiled.library))[compiled.name()], ctypes.c_void_p).value
            self._work = (np.zeros(max(compiled.sz_iw(), 1), dtype=np.int64), np.zeros(max(compiled.sz_w(), 1)))
            shared = [a.ctypes.data for a in self._inputs[1:]] + [None] * (5 - len(self._inputs))
            addresses = (function, *shared, self._output.ctypes.data, self._work[0].ctypes.data,
                         self._work[1].ctypes.data, self._result.ctypes.data)
            self._native = (certify, segment, addresses)
        return self._native

    def smallest_along(self, segment: _Segment, start: float, stop: float, step: float) -> float | None:
        """The smallest first output at the samples ``(s(t), t)`` of ``segment`` for ``t`` in
        ``numpy.arange(start, stop, step)``, in compiled code (the inputs :meth:`share` set);
        ``None`` where it is not compiled."""
        native = self._native_function()
        if native is None:
            return None
        _, function, (address, *shared, output, iw, w, result) = native
        count = max(int(math.ceil((stop - start) / step)), 0)
        if function(address, segment.phase_address, segment.duration, start, step, count, *shared, output, iw, w,
                    result):
            return None
        return float(self._result[0])

    def certify(self, x0: float, x1: float, margin: float, *, rate: float = 0.0, columns: int | None = None,
                path: _Segment | None = None, ball_speed: float = 0.0, robot_speed: float = 0.0,
                stop_at: float = math.inf) -> tuple[float, int, float, bool, float, int] | None:
        """:func:`_certify` of the smallest bound on ``[x0, x1]`` in compiled code, with the inputs
        :meth:`share` set: on the stroke (``x = s``, a constant ``rate``), or with ``path`` (the stop
        segment, from its jerk phases) on the ball's flight (``x = t``, the rate
        ``ball_speed + |ṡ|·robot_speed``). The same samples and results as :func:`_certify`
        with the bound's Python evaluation (to rounding: the path is evaluated here rather than by
        Ruckig), and the number of samples; ``None`` where either is not compiled."""
        native = self._native_function()
        if native is None:
            return None
        function, _, (address, *shared, output, iw, w, result) = native
        function(address, columns or len(self.pairs), *shared, None if path is None else path.phase_address,
                 0.0 if path is None else path.duration, rate, ball_speed, robot_speed, x0, x1, margin, stop_at,
                 RESOLUTION, output, iw, w, result)
        d, k, x, ok, last, samples = self._result.tolist()
        return d, self.pairs[int(k)], x, ok != 0.0, last, int(samples)


class SafetyChecker:
    """Collision and floor checks of a robot's throws; build with :func:`safety_checker` (cached)."""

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
        gm, radius = self.geometry, robot.ball.radius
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
        # Self pairs grouped by the proximal link's joint: a twist joint turns a cylinder link about its
        # own axis, so the twist next to the proximal link does not move the pair (A1 for the base).
        by_first: dict[int, list[int]] = {}
        one_joint: list[tuple[int, int]] = []
        for i, j in pairs:
            a, b = sorted((joint_of[i], joint_of[j]))
            moving = _moving_joints(a, b, isinstance(gm.geometryObjects[max(i, j, key=joint_of.__getitem__)]
                                                     .geometry, coal.Cylinder))
            if len(moving) == 1:
                one_joint.append((self._pair(i, j), moving[0]))
            else:
                by_first.setdefault(moving[0], []).append(self._pair(i, j))
        movers = [i for i, j in enumerate(joint_of) if j >= 2 and i not in (floor, self.ball)]
        floor_pairs = [self._pair(i, floor) for i in movers]
        arm = [i for i in range(floor) if self.names[i] not in HAND_LINKS[1:]]
        hand = [i for i in range(floor) if self.names[i] in HAND_LINKS[1:4]]
        arm_pairs = [self._pair(i, self.ball) for i in arm]
        hand_pairs = [self._pair(i, self.ball) for i in hand]
        # Every pair is added before any GeometryData is made (each holds one result per pair).
        self.self_groups = [_Group(gm, ks, list(range(first, 8))) for first, ks in sorted(by_first.items())]
        self.floor_group = _Group(gm, floor_pairs, list(range(2, 8)))
        self.floor_geometries = movers
        self._floor_name = f"floor_heights_{robot.name}"
        self._robot_name = robot.name
        self.ball_arm = _Group(gm, arm_pairs, list(range(1, 8)))
        self.ball_all = _Group(gm, arm_pairs + hand_pairs, list(range(1, 8)))
        self.data = self.model.createData()
        self._placements = pin.updateGeometryPlacements
        self.samples = 0
        self.tables = [t for t in (self._table(k, joint) for k, joint in one_joint) if t.unsafe]
        self.never_close = [f"{'–'.join(self._pair_name(k))}: moved by A{joint} alone, never within "
                            f"{SELF_MARGIN * 1e3:.0f} mm in its range" for k, joint in one_joint
                            if k not in {t.pair for t in self.tables}]

    def _table(self, pair: int, joint: int) -> _JointTable:
        """Sweep ``joint`` over its range for a pair only it moves; keep the cells that are not certified."""
        lo, hi = self.model.lowerPositionLimit[joint - 1], self.model.upperPositionLimit[joint - 1]
        angles = np.linspace(lo, hi, int(math.ceil((hi - lo) / TABLE_STEP)) + 1)
        data = pin.GeometryData(self.geometry)
        q = np.zeros(self.model.nq)
        distances = np.empty(angles.size)
        for n, angle in enumerate(angles):
            q[joint - 1] = angle
            pin.updateGeometryPlacements(self.model, self.data, self.geometry, data, q)
            distances[n] = pin.computeDistance(self.geometry, data, pair).min_distance
        slack = self.reach[joint - 1] * (angles[1] - angles[0])
        bad = distances[:-1] + distances[1:] - 2 * SELF_MARGIN < slack
        unsafe = tuple((float(angles[n]), float(angles[n + 1])) for n in np.flatnonzero(bad))
        return _JointTable(pair, joint, angles.tolist(), distances.tolist(), unsafe)

    @functools.cached_property
    def _floor_heights(self) -> _Bounds | None:
        """At a path position ``s`` of the stroke ``q_pre, u``, the lowest point's height [m]
        of each moving link (:attr:`floor_geometries`) in closed form, compiled: a sphere's centre
        less its radius, a cylinder's centre less ``h·|a_z| + r·sqrt(1 − a_z²)`` (axis ``a``, half
        length ``h``, radius ``r``), a box's centre less ``Σ h_j |R_zj|`` (what coal's distance to
        the base plane is, above it). ``None`` if a link has another shape."""
        s, q_pre, u = ca.SX.sym("s"), ca.SX.sym("q_pre", self.model.nq), ca.SX.sym("u", self.model.nq)
        placements = joint_placements(self.model, q_pre + s * u)
        heights = []
        for i in self.floor_geometries:
            primitive = _primitive(self.geometry.geometryObjects[i], placements)
            if primitive is None:
                return None
            heights.append(primitive.lowest())
        function = ca.Function("floor_heights", [s, q_pre, u], [ca.vertcat(*heights)])
        return _Bounds(function, self._floor_name, self.floor_group.pairs)

    @functools.cached_property
    def _self_bounds(self) -> list[_Bounds] | None:
        """Per self group (:attr:`self_groups`), at a path position ``s`` of the stroke ``q_pre, u``:
        a lower bound [m] of each of the group's pairs' distances, compiled
        (:func:`_clearance_bound`: exact against a sphere, capsules holding the links otherwise).
        ``None`` if a link has another shape."""
        s, q_pre, u = ca.SX.sym("s"), ca.SX.sym("q_pre", self.model.nq), ca.SX.sym("u", self.model.nq)
        placements = joint_placements(self.model, q_pre + s * u)
        primitives = [_primitive(g, placements) for g in self.geometry.geometryObjects]
        out = []
        for n, group in enumerate(self.self_groups):
            rows = []
            for k in group.pairs:
                pair = self.geometry.collisionPairs[k]
                first, second = primitives[pair.first], primitives[pair.second]
                if first is None or second is None:
                    return None
                rows.append(_clearance_bound(first, second))
            function = ca.Function("self_bounds", [s, q_pre, u], [ca.vertcat(*rows)])
            out.append(_Bounds(function, f"self_bounds_{self._robot_name}_{n}", group.pairs))
        return out

    @functools.cached_property
    def _ball_bounds(self) -> _Bounds | None:
        """At ``(s, t)`` (path position, time since release; the stroke ``q_pre, u`` and the
        release state ``p0, v0`` shared): the flying ball's exact gap [m] to each link of
        :attr:`ball_all` (the arm's first, as in :attr:`ball_arm`), compiled. ``None`` if a link
        has another shape."""
        sample, q_pre, u = ca.SX.sym("sample", 2), ca.SX.sym("q_pre", self.model.nq), ca.SX.sym("u", self.model.nq)
        p0, v0 = ca.SX.sym("p0", 3), ca.SX.sym("v0", 3)
        t = sample[1]
        ball = p0 + v0 * t + ca.DM([0.0, 0.0, -0.5 * GRAVITY]) * t**2
        placements = joint_placements(self.model, q_pre + sample[0] * u)
        radius = float(self.geometry.geometryObjects[self.ball].geometry.radius)
        rows = []
        for k in self.ball_all.pairs:
            pair = self.geometry.collisionPairs[k]
            link = pair.first if pair.second == self.ball else pair.second
            primitive = _primitive(self.geometry.geometryObjects[link], placements)
            if primitive is None:
                return None
            rows.append(primitive.point_distance(ball) - radius)
        function = ca.Function("ball_bounds", [sample, q_pre, u, p0, v0], [ca.vertcat(*rows)])
        return _Bounds(function, f"ball_bounds_{self._robot_name}", self.ball_all.pairs)

    def closed_form_compiled(self, timeout: float | None = None) -> bool:
        """Block until the closed-form checks (floor, self, ball) run compiled; True if they do (or need not)."""
        functions = [self._floor_heights, self._ball_bounds, *(self._self_bounds or [])]
        return all([f.wait(timeout) for f in functions if f is not None])

    def _along_stroke(self, bound: _Bounds | None, group: _Group, q_pre: np.ndarray, u: np.ndarray,
                      s_lo: float, s_hi: float, rate: float, margin: float) -> tuple[float, int, float, bool]:
        """:func:`_certify` on the stroke's line for one group: from the closed-form ``bound`` (a
        fraction of coal's time per sample) where it certifies, otherwise from coal's distances."""
        if bound is not None:
            bound.share(q_pre, u)
            native = bound.certify(s_lo, s_hi, margin, rate=rate)
            if native is not None:
                d, k, s, ok, _, samples = native
                self.samples += samples
            else:
                def bounded(s: float) -> tuple[float, int, float]:
                    self.samples += 1
                    return (*bound(s), rate)

                d, k, s, ok, _ = _certify(bounded, s_lo, s_hi, margin)
            if ok:
                return d, k, s, ok
        d, k, s, ok, _ = _certify(lambda s: self._evaluate(group, q_pre + s * u, rate), s_lo, s_hi, margin)
        return d, k, s, ok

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
        """``ρ_i`` (7,): a bound [m] on the distance from joint i's origin to any geometry beyond it."""
        model = self.model
        extent = np.zeros(model.njoints)  # farthest geometry point from each joint's origin, own body
        for g, joint in zip(self.geometry.geometryObjects, joint_of):
            shape = g.geometry
            if isinstance(shape, coal.Cylinder):
                size = math.hypot(shape.halfLength, shape.radius)
            elif isinstance(shape, coal.Box):
                size = float(np.linalg.norm(shape.halfSide))
            elif isinstance(shape, coal.Sphere):
                size = shape.radius
            else:
                continue  # the floor and the free ball are not part of the arm
            extent[joint] = max(extent[joint], np.linalg.norm(g.placement.translation) + size)
        reach = extent.copy()
        for joint in range(model.njoints - 1, 0, -1):
            parent = model.parents[joint]
            if parent > 0:
                reach[parent] = max(reach[parent], np.linalg.norm(model.jointPlacements[joint].translation)
                                    + reach[joint])
        return reach[1:]

    def _evaluate(self, group: _Group, q: np.ndarray, rate: float) -> tuple[float, int, float]:
        self.samples += 1
        k = pin.computeDistances(self.model, self.data, self.geometry, group.data, q)  # kinematics included
        return group.results[k].min_distance, k, rate

    def self_distance(self, q: np.ndarray) -> tuple[float, tuple[str, str]]:
        """Smallest distance [m] between two checked links at ``q`` (7,) [rad], and their names."""
        q = np.asarray(q, dtype=float)
        found = [self._evaluate(g, q, 0.0)[:2] for g in self.self_groups]
        best = min((d, self._pair_name(k)) for d, k in found)
        for table in self.tables:
            pin.updateGeometryPlacements(self.model, self.data, self.geometry, self.self_groups[0].data, q)
            d = pin.computeDistance(self.geometry, self.self_groups[0].data, table.pair).min_distance
            best = min(best, (d, self._pair_name(table.pair)))
        return best

    def floor_height(self, q: np.ndarray) -> tuple[float, str]:
        """Lowest height [m] of any moving link above z = 0 at ``q`` (7,) [rad], and the link."""
        d, k, _ = self._evaluate(self.floor_group, np.asarray(q, dtype=float), 0.0)
        return d, self._pair_name(k)[0]

    def ball_distance(self, q: np.ndarray, position: np.ndarray, *, hand: bool = True) -> tuple[float, str]:
        """Gap [m] between a free ball centred at ``position`` (3,) and the robot at ``q``, and the link;
        the palm and fingers count only with ``hand``."""
        group = self.ball_all if hand else self.ball_arm
        pin.updateGeometryPlacements(self.model, self.data, self.geometry, group.data, np.asarray(q, float))
        group.data.oMg[self.ball].translation = np.asarray(position, dtype=float)
        k = pin.computeDistances(self.geometry, group.data)
        return float(group.data.distanceResults[k].min_distance), self._pair_name(k)[0]

    def _pair_name(self, k: int) -> tuple[str, str]:
        return self._pair_names[k]

    @functools.cached_property
    def _pair_names(self) -> list[tuple[str, str]]:
        """The two geometries' names of each collision pair."""
        return [(self.names[pair.first], self.names[pair.second]) for pair in self.geometry.collisionPairs]

    def check(self, trajectory: ThrowTrajectory, release_position: np.ndarray,
              release_velocity: np.ndarray) -> SafetyReport:
        """Check a throw's whole stroke and the ball's flight after release.

        Args:
            trajectory: the throw (the joint line from ``q_pre`` to ``q_post``).
            release_position, release_velocity: (3,) the ball's state at release [m], [m/s].

        Returns:
            The clearances; ``report.raise_if_unsafe()`` raises if any is too small.
        """
        self.samples = 0
        u = trajectory.stroke
        extrema = [e for seg in trajectory.segments for e in seg.trajectory.position_extrema]
        s_lo, s_hi = min(0.0, *(e.min for e in extrema)), max(1.0, *(e.max for e in extrema))
        q_pre = trajectory.q_pre
        problems = []
        worst_self = (math.inf, ("", ""), 0.0)
        self_bounds = self._self_bounds
        abs_u = np.abs(u)
        for n, group in enumerate(self.self_groups):
            rate = float(abs_u[group.joints] @ self.reach[group.joints])
            # The capsules' lower bounds first; where two links come close, coal's distances.
            d, k, s, ok = self._along_stroke(None if self_bounds is None else self_bounds[n], group, q_pre, u,
                                             s_lo, s_hi, rate, SELF_MARGIN)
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
        rate = float(abs_u[1:] @ self.reach[1:])
        floor, k, s_floor, ok = self._along_stroke(self._floor_heights, self.floor_group, q_pre, u, s_lo, s_hi,
                                                   rate, FLOOR_MARGIN)
        floor_link = self._pair_name(k)[0]
        if not ok:
            problems.append(f"{floor_link} comes within {FLOOR_MARGIN * 1e3:.0f} mm of the base plane z = 0 "
                            f"(sampled {floor * 1e3:.1f} mm) at {s_floor:.0%} of the stroke")
        ball, k, t_ball, ok = self._check_ball(trajectory, np.asarray(release_position, float),
                                               np.asarray(release_velocity, float))
        ball_link = self._pair_name(k)[0]
        if not ok:
            problems.append(f"the released ball comes within {BALL_MARGIN * 1e3:.0f} mm of {ball_link} "
                            f"(sampled {ball * 1e3:.1f} mm) {t_ball * 1e3:.0f} ms after release")
        return SafetyReport(worst_self[0], worst_self[1], worst_self[2], ball, ball_link, t_ball, floor,
                            floor_link, s_floor, self.samples, tuple(problems))

    def _check_ball(self, trajectory: ThrowTrajectory, p0: np.ndarray,
                    v0: np.ndarray) -> tuple[float, int, float, bool]:
        u = trajectory.stroke
        path = trajectory.segments[1].trajectory  # release to rest; holds its end state past its duration
        gravity = np.array([0.0, 0.0, -GRAVITY])
        ball_speed = float(max(np.linalg.norm(v0), np.linalg.norm(v0 + gravity * BALL_WINDOW)))
        # After release the path speed ṡ never rises, so the robot's speed bound at t holds after t.
        robot_speed = float(np.abs(u) @ self.reach)
        # The ball's gaps in closed form where the links are primitives: exact, as coal's, at a
        # fraction of its time per sample.
        bounds = self._ball_bounds
        if bounds is not None:
            bounds.share(trajectory.q_pre, u, p0, v0)
        best: tuple[float, int, float, bool] = (math.inf, 0, 0.0, True)
        for group, start, end in ((self.ball_arm, 0.0, GRIPPER_EXIT_WINDOW),
                                  (self.ball_all, GRIPPER_EXIT_WINDOW, BALL_WINDOW)):
            native = None if bounds is None else bounds.certify(
                start, end, BALL_MARGIN, columns=group.size, path=trajectory.segments[1], ball_speed=ball_speed,
                robot_speed=robot_speed, stop_at=BALL_FAR)
            if native is not None:
                d, k, t, ok, last, samples = native
                self.samples += samples
            else:
                placement = group.data.oMg[self.ball]

                def evaluate(t: float, group: _Group = group, placement: pin.SE3 = placement
                             ) -> tuple[float, int, float]:
                    s, ds, _ = path.at_time(t)
                    self.samples += 1
                    rate = ball_speed + abs(ds[0]) * robot_speed
                    if bounds is not None:  # the arm's links come first in the bounds' columns
                        return (*bounds((s[0], t), group.size), rate)
                    pin.forwardKinematics(self.model, self.data, trajectory.q_pre + s[0] * u)
                    self._placements(self.model, self.data, self.geometry, group.data)
                    placement.translation = p0 + t * (v0 + (0.5 * t) * gravity)
                    k = pin.computeDistances(self.geometry, group.data)
                    return group.results[k].min_distance, k, rate

                d, k, t, ok, last = _certify(evaluate, start, end, BALL_MARGIN, stop_at=BALL_FAR)
            if d < best[0] or not ok:
                best = (d, k, t, ok)
            if not ok or last < end:  # unsafe, or the ball is far from every link
                break
        return best


@dataclass(frozen=True)
class _Primitive:
    """A collision primitive in the world frame, as CasADi expressions: a sphere (``kind``
    ``"sphere"``: ``centre``, ``radius``), a cylinder (``rotation`` with its axis as the third
    column, ``half_length``) or a box (``half_sides``)."""

    kind: str
    centre: ca.SX
    rotation: ca.SX
    radius: float = 0.0
    half_length: float = 0.0
    half_sides: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def capsule(self) -> tuple[ca.SX, ca.SX, float]:
        """A capsule holding the primitive: its segment's ends and its radius (a box's along its
        longest side, with the radius of its cross-section's diagonal)."""
        if self.kind == "sphere":
            return self.centre, self.centre, self.radius
        if self.kind == "cylinder":
            axis = self.rotation[:, 2] * self.half_length
            return self.centre - axis, self.centre + axis, self.radius
        longest = int(np.argmax(self.half_sides))
        rest = [h for j, h in enumerate(self.half_sides) if j != longest]
        axis = self.rotation[:, longest] * self.half_sides[longest]
        return self.centre - axis, self.centre + axis, math.hypot(*rest)

    def lowest(self) -> ca.SX:
        """Height [m] of the primitive's lowest point."""
        centre, rotation = self.centre[2], self.rotation
        if self.kind == "sphere":
            return centre - self.radius
        if self.kind == "cylinder":
            axis = rotation[2, 2]
            return centre - self.half_length * ca.fabs(axis) - self.radius * ca.sqrt(ca.fmax(1.0 - axis**2, 0.0))
        return centre - sum(h * ca.fabs(rotation[2, j]) for j, h in enumerate(self.half_sides))

    def point_distance(self, point: ca.SX) -> ca.SX:
        """Distance [m] from a point to the primitive (0 inside): exact for each kind."""
        local = self.rotation.T @ (point - self.centre)
        if self.kind == "sphere":
            return ca.fmax(ca.norm_2(local) - self.radius, 0.0)
        if self.kind == "cylinder":
            radial = ca.fmax(ca.sqrt(local[0] ** 2 + local[1] ** 2) - self.radius, 0.0)
            axial = ca.fmax(ca.fabs(local[2]) - self.half_length, 0.0)
            return ca.sqrt(radial**2 + axial**2)
        return box_distance(local, 0.0, ca.DM(self.half_sides))


def box_distance(point: ca.SX, centre: ca.SX | ca.DM | float, half: ca.SX | ca.DM) -> ca.SX:
    """Distance from a point (3,) to an axis-aligned box (0 inside)."""
    excess = ca.fmax(ca.fabs(point - centre) - half, 0.0)
    return ca.norm_2(excess)


def _primitive(geometry: pin.GeometryObject, placements: list[tuple[ca.SX, ca.SX]]) -> _Primitive | None:
    """A geometry object of a sphere, cylinder or box at the joint placements; None for other shapes."""
    joint_rotation, joint_origin = placements[geometry.parentJoint]
    rotation = joint_rotation @ ca.DM(geometry.placement.rotation)
    centre = joint_origin + joint_rotation @ ca.DM(geometry.placement.translation)
    shape = geometry.geometry
    if isinstance(shape, coal.Sphere):
        return _Primitive("sphere", centre, rotation, radius=float(shape.radius))
    if isinstance(shape, coal.Cylinder):
        return _Primitive("cylinder", centre, rotation, radius=float(shape.radius),
                          half_length=float(shape.halfLength))
    if isinstance(shape, coal.Box):
        half = shape.halfSide
        return _Primitive("box", centre, rotation, half_sides=(float(half[0]), float(half[1]), float(half[2])))
    return None


def _segment_distance(p1: ca.SX, q1: ca.SX, p2: ca.SX, q2: ca.SX) -> ca.SX:
    """Distance [m] between the segments ``p1–q1`` and ``p2–q2`` (both of positive length): the
    closest points by clamped projections (Ericson, *Real-Time Collision Detection*, 5.1.9)."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, f = ca.dot(d1, d1), ca.dot(d2, d2), ca.dot(d2, r)
    c, b = ca.dot(d1, r), ca.dot(d1, d2)
    denominator = a * e - b * b

    def clamp(x: ca.SX) -> ca.SX:
        return ca.fmin(ca.fmax(x, 0.0), 1.0)

    # Parallel segments (denominator 0): any s will do, s = 0.
    s = ca.if_else(denominator > 1e-12 * a * e, clamp((b * f - c * e) / denominator), 0.0)
    t = (b * s + f) / e
    s = ca.if_else(t < 0.0, clamp(-c / a), ca.if_else(t > 1.0, clamp((b - c) / a), s))
    t = clamp(t)
    return ca.norm_2(p1 + d1 * s - p2 - d2 * t)


def _clearance_bound(first: _Primitive, second: _Primitive) -> ca.SX:
    """A lower bound [m] of the distance between two primitives: exact where one is a sphere,
    otherwise the distance of capsules holding them (which never exceeds theirs)."""
    if second.kind == "sphere":
        first, second = second, first
    if first.kind == "sphere":
        return second.point_distance(first.centre) - first.radius
    a0, a1, ra = first.capsule()
    b0, b1, rb = second.capsule()
    return _segment_distance(a0, a1, b0, b1) - ra - rb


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


@functools.lru_cache(maxsize=8)
def safety_checker(robot: Robot) -> SafetyChecker:
    """The :class:`SafetyChecker` of ``robot``, built once (about 10 ms) and cached."""
    return SafetyChecker(robot)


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
