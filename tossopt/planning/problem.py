"""The throw as one nonlinear program over the release state, solved by IPOPT through CasADi.

A throw is a straight joint-space stroke through the release state ``(q, dq)``: the arm rests
at ``q_pre = q − wind·dq``, accelerates along the line to ``dq`` at ``q`` (the release), and
brakes to rest at ``q_post = q + follow·dq``. ``wind`` and ``follow`` are the stroke's lengths
before and after the release, in seconds at the release speed, so the path parameter
``r`` (``q = q_rel + r·dq``, ``ṙ = 1`` at release) runs from ``−wind`` to ``follow``.

Named variables (:data:`ThrowProblem.layout` gives their slices in ``x``)::

    q (n), dq (n)   release configuration [rad] and joint velocity [rad/s]
    wind, follow    stroke lengths before and after release [s at release speed]
    flight          flight time from release to target [s]
    reach           the target's distance along a heading [m] (free only in the reach problem)

Constraints, by name (:attr:`ThrowProblem.groups`): the ballistic path from the release state
passes through the target; the approach angle lies in ``[low, high]`` (or equals it); the
ramp from rest and the stop fit in ``wind`` and ``follow``; both stroke ends lie inside the
joint ranges (so the whole line does); the ball leaves through the open side of the grasp and
does not drift into a finger; the ball stays above the base plane at five points of the
stroke. The joint speeds are bounds on ``dq``.

The ramps' path acceleration and jerk are not variables: along the line a joint moves at
``r̈·dq_i``, so the path may accelerate at ``A = min_i a_i/|dq_i|``; the problem uses the
smooth ``1/‖dq/a‖_p`` (``p`` = :data:`SMOOTH_NORM`), never above it, and the ramp length
``1/(2A) + A/(2J)`` that follows (an upper bound of Ruckig's ramp at the true limits, see
:func:`tossopt.trajectory.ramp_distance`). The gentlest throw minimises ``‖dq/v‖_p²``, a
smooth stand-in for the largest joint speed ratio. Both keep the problem small: 18 variables
and about 30 constraints for a 7-joint arm.
"""

from __future__ import annotations

import hashlib
import math
import threading
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from ..ballistics import GRAVITY
from ..kinematics import FrameKinematics
from ..robot import Limits
from . import timing
from .compiled import CompiledNLP
from .loads import LOADS, TORQUE_SHARE, stroke_loads
from .settings import ProblemSettings

IPOPT_OPTIONS: dict[str, Any] = {
    "ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False, "expand": True,
    "ipopt.tol": 1e-10, "ipopt.constr_viol_tol": 1e-10, "ipopt.acceptable_iter": 0,
}
"""IPOPT's settings for every solve (tight tolerances: the checks ask for a 1 mm landing)."""
WARM_OPTIONS: dict[str, Any] = {
    "ipopt.warm_start_init_point": "yes", "ipopt.warm_start_bound_push": 1e-9,
    "ipopt.warm_start_mult_bound_push": 1e-9, "ipopt.warm_start_slack_bound_push": 1e-9,
    "ipopt.mu_init": 1e-6,
}
"""Added for a solve that starts from a solution's multipliers (a warm start)."""
OBJECTIVES = {"gentle": (1.0, 0.0, 0.0), "reach": (0.0, 1.0, 0.0),
              "steepest": (0.0, 0.0, 1.0), "shallowest": (0.0, 0.0, -1.0)}
"""Weights of (gentleness, reach, approach slope) for each objective of :func:`parameters`."""
N_PARAMETERS = 12
MAX_REACH = 50.0
"""Upper bound [m] of the reach variable in the reach problem."""
SMOOTH_NORM = 8
"""The ``p`` of the smooth maxima (``‖x‖_8`` is within 28 % of ``max |x_i|`` for 7 joints, above it)."""
IPOPT_LOCK = threading.Lock()
"""IPOPT solves take turns, process-wide: MUMPS, its linear solver, is not thread-safe."""


def smooth_max(x: ca.SX) -> ca.SX:
    """``‖x‖_p`` with ``p`` = :data:`SMOOTH_NORM`: smooth, and at least ``max |x_i|``."""
    return (ca.sum1((x**2) ** (SMOOTH_NORM // 2)) + 1e-30) ** (1.0 / SMOOTH_NORM)


def _layout(n: int, robust: bool) -> dict[str, slice]:
    sizes = {"q": n, "dq": n, "wind": 1, "follow": 1, "flight": 1, "reach": 1, **({"push": 1} if robust else {})}
    out, start = {}, 0
    for name, size in sizes.items():
        out[name] = slice(start, start + size)
        start += size
    return out


@dataclass(frozen=True)
class Stroke:
    """Which strokes the problem allows: ``"free"`` (every joint) or a fixed line whose ends are
    ``pre`` and ``post`` in every joint but the first (the base joint turns it to any heading)."""

    kind: str = "free"
    pre: np.ndarray | None = None
    post: np.ndarray | None = None


@dataclass
class ThrowProblem:
    """The IPOPT problem for one robot's kinematics, limits and stroke, built once and solved
    for any target (the target, angle bounds and objective are parameters).

    Safe to share between threads: the expressions and bounds are read-only, and IPOPT's
    solves take turns (its linear solver, MUMPS, keeps global state), one at a time per process.
    """

    kinematics: FrameKinematics
    limits: Limits
    stroke: Stroke = field(default_factory=Stroke)
    settings: ProblemSettings = field(default_factory=ProblemSettings)
    robust: bool = False
    """A throw whose landing does not move, to first order, when the ball leaves a little early
    or late (see :mod:`.timing`): the path accelerates at release (the variable ``push``)."""
    torques: ca.Function | None = None
    """``(q, dq, ddq) -> τ`` [N·m], the arm's inverse dynamics with the ball
    (:func:`.loads.torque_function`): the torques of :func:`.loads.stroke_loads` are kept within
    :data:`TORQUE_SHARE` of the effort limits (the group ``stroke_torque``). ``None``: torques
    are only checked."""

    def __post_init__(self) -> None:
        self.n = int(self.kinematics.nq)
        self.layout = _layout(self.n, self.robust)
        self.size = max(part.stop for part in self.layout.values())
        self._solvers: dict[tuple[bool, int, bool], ca.Function] = {}
        self._build()

    # -- construction ---------------------------------------------------------------------------
    def _build(self) -> None:
        kin, lim, st, n = self.kinematics, self.limits, self.settings, self.n
        x = ca.SX.sym("x", self.size)
        p = ca.SX.sym("p", N_PARAMETERS)
        v = {name: x[idx] for name, idx in self.layout.items()}
        q, dq, wind, follow = v["q"], v["dq"], v["wind"], v["follow"]
        flight, reach = v["flight"], v["reach"]
        target = p[0:3] + ca.vertcat(reach * ca.cos(p[3]), reach * ca.sin(p[3]), 0.0)
        gravity = ca.DM([0.0, 0.0, -GRAVITY])

        rotation = kin.rotation(q)
        position = kin.position(q)
        local_velocity = kin.local_velocity(q, dq)
        local_acceleration = rotation.T @ gravity - kin.local_centripetal(q, dq)
        velocity = rotation @ local_velocity
        groups: list[tuple[str, ca.SX, Any, Any]] = []

        def add(name: str, expr: ca.SX, low: Any, high: Any) -> None:
            groups.append((name, expr, low, high))

        add("landing", position + velocity * flight + 0.5 * gravity * flight**2 - target, 0.0, 0.0)
        horizontal = ca.sqrt(velocity[0] ** 2 + velocity[1] ** 2 + 1e-12)
        vz_land = velocity[2] - GRAVITY * flight
        add("approach_low", vz_land - p[4] * horizontal, 0.0, ca.inf)
        add("approach_high", vz_land - p[5] * horizontal, -ca.inf, 0.0)
        ratios = (dq / lim.velocity) ** 2
        by_acceleration = smooth_max(dq / lim.acceleration) / p[11]  # = 1 / A, at a share p[11] of the limits
        ramp = 0.5 * by_acceleration + 0.5 * smooth_max(dq / lim.jerk) / by_acceleration  # 1/(2A) + A/(2J)
        if self.robust:
            push = v["push"]
            by_jerk = smooth_max(dq / lim.jerk)
            ramp = timing.pushed_ramp(push, by_acceleration, by_jerk)
            local_acceleration = local_acceleration - push * local_velocity
            for group in timing.constraints(push, by_acceleration, by_jerk, dq / lim.velocity, velocity,
                                            vz_land, rotation @ kin.local_centripetal(q, dq)):
                add(*group)
        spare = st.stroke_margin * (wind + follow)
        add("ramp", ramp - wind + spare, -ca.inf, 0.0)
        add("stop", ramp - follow + spare, -ca.inf, 0.0)
        low = lim.position_lower + st.position_margin
        high = lim.position_upper - st.position_margin
        q_pre, q_post = q - wind * dq, q + follow * dq
        add("stroke_start", q_pre, low, high)
        add("stroke_end", q_post, low, high)
        torque_ratios = ca.SX.zeros(0)
        if self.torques is not None:
            release_ddq = v["push"] * dq if self.robust else ca.SX.zeros(n)
            # The ramps' path acceleration: Ruckig's at the true limits, up to n^(1/p) times the smooth one.
            torque_ratios = stroke_loads(self.torques, q, dq, release_ddq, wind, follow,
                                         n ** (1.0 / SMOOTH_NORM) / by_acceleration) / ca.repmat(lim.effort, LOADS)
            add("stroke_torque", torque_ratios, -TORQUE_SHARE, TORQUE_SHARE)
        # Clean release: the ball's motion relative to the gripper, in the gripper's axes.
        sin_cone = p[10]
        sin_palm = math.sin(st.palm_angle)
        for name, local in (("velocity", local_velocity), ("acceleration", local_acceleration)):
            norm = ca.sqrt(ca.sumsqr(local) + 1e-9)
            add(f"release_{name}_fingers", local[0] ** 2 - (sin_cone * norm) ** 2, -ca.inf, 0.0)
            add(f"release_{name}_palm", local[1] + sin_palm * norm, 0.0, ca.inf)
        add("release_finger_drift", local_acceleration[0] ** 2 - p[9] ** 2, -ca.inf, 0.0)
        # (a problem that bounds torques gets more: its throws hang the arm low to unload it)
        shares = (0.5,) if self.torques is None else (0.25, 0.5, 0.75)
        points = (q_pre, *[q - s * wind * dq for s in shares], q, *[q + s * follow * dq for s in shares], q_post)
        add("height", ca.vertcat(*[kin.position(point)[2] for point in points]), st.min_height, ca.inf)
        if self.stroke.kind != "free":
            assert self.stroke.pre is not None and self.stroke.post is not None
            add("stroke_line", ca.vertcat(q_pre[1:] - self.stroke.pre[1:], q_post[1:] - self.stroke.post[1:]),
                0.0, 0.0)

        peak = smooth_max(dq / lim.velocity) ** 2
        gentle = peak + 0.1 * ca.sum1(ratios) / n + 1e-3 * ca.sumsqr((wind + follow) * dq)
        slope = vz_land / horizontal
        objective = p[6] * gentle - p[7] * reach + p[8] * slope + 1e-4 * peak
        g = ca.vertcat(*[expr for _, expr, _, _ in groups])
        self.nlp = {"x": x, "p": p, "f": objective, "g": g}
        self.groups: dict[str, slice] = {}
        lbg, ubg, start = [], [], 0
        for name, expr, lo, hi in groups:
            size = expr.numel()
            self.groups[name] = slice(start, start + size)
            lbg.append(np.broadcast_to(np.asarray(lo, float), (size,)))
            ubg.append(np.broadcast_to(np.asarray(hi, float), (size,)))
            start += size
        self.lbg, self.ubg = np.concatenate(lbg), np.concatenate(ubg)
        self.lbx, self.ubx = self._variable_bounds()
        self._bounds_of_each_kind()
        self.constraints = ca.Function("constraints", [x, p], [g, objective])
        self.release = ca.Function("release", [x], [position, velocity, vz_land, horizontal])
        self._torque_ratios = ca.Function("torque_ratios", [x, p], [torque_ratios])
        self._compiled: CompiledNLP | None = None

    def compile(self, *, background: bool = True) -> None:
        """Compile the problem's functions and derivatives (CasADi's generated C, cached per
        machine; see :mod:`tossopt.codegen`). Until they are, IPOPT evaluates them on CasADi's
        virtual machine: the same functions, a few times slower."""
        if self._compiled is None:
            self._compiled = CompiledNLP(self.nlp, IPOPT_OPTIONS, background=background)

    def fingerprint(self) -> str | None:
        """A hash of what defines the problem's solutions (its expressions, through the generated
        code's hash, and its bounds), to key results cached on disk; ``None`` before :meth:`compile`."""
        if self._compiled is None:
            return None
        digest = hashlib.sha256(self._compiled.name.encode())
        for array in (self.lbx, self.ubx, self.lbg, self.ubg):
            digest.update(np.ascontiguousarray(array, float).tobytes())
        return digest.hexdigest()[:20]

    def wait_compiled(self, timeout: float | None = None) -> bool:
        """Block until IPOPT runs on the compiled functions; True if it does."""
        return self._compiled is not None and self._compiled.wait(timeout)

    def _variable_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lim, st, L = self.limits, self.settings, self.layout
        lbx, ubx = np.full(self.size, -np.inf), np.full(self.size, np.inf)
        lbx[L["q"]] = lim.position_lower + st.position_margin
        ubx[L["q"]] = lim.position_upper - st.position_margin
        lbx[L["dq"]], ubx[L["dq"]] = -lim.velocity, lim.velocity
        for name, (lo, hi) in {"wind": (1e-3, st.max_stroke_time), "follow": (1e-3, st.max_stroke_time),
                               "flight": (st.min_flight_time, 10.0), "reach": (0.0, 0.0),
                               **({"push": (-timing.MAX_PUSH, timing.MAX_PUSH)} if self.robust else {})}.items():
            lbx[L[name]], ubx[L[name]] = lo, hi
        if self.stroke.kind != "free":  # the base joint only turns a fixed line: it does not move
            lbx[L["dq"].start], ubx[L["dq"].start] = 0.0, 0.0
        for bounds in (lbx, ubx):
            bounds.setflags(write=False)
        return lbx, ubx

    # -- solving --------------------------------------------------------------------------------
    def bounds(self, *, exact_angle: bool) -> tuple[np.ndarray, np.ndarray]:
        """The constraint bounds ``(lbg, ubg)`` (read-only); an exact angle is an equality."""
        return self._constraint_bounds[exact_angle]

    def variable_bounds(self, *, free_reach: bool) -> tuple[np.ndarray, np.ndarray]:
        """The variable bounds ``(lbx, ubx)`` (read-only); a free reach lies in ``[0, MAX_REACH]``."""
        return self._variable_bounds_of[free_reach]

    def _bounds_of_each_kind(self) -> None:
        """The constraint bounds with and without an exact angle, the variable bounds with and
        without a free reach, made once (every solve uses one of each)."""
        self._constraint_bounds: dict[bool, tuple[np.ndarray, np.ndarray]] = {}
        for exact in (False, True):
            lbg, ubg = self.lbg.copy(), self.ubg.copy()
            if exact:
                lbg[self.groups["approach_low"]] = ubg[self.groups["approach_low"]] = 0.0
                lbg[self.groups["approach_high"]], ubg[self.groups["approach_high"]] = -np.inf, np.inf
            for bounds in (lbg, ubg):
                bounds.setflags(write=False)
            self._constraint_bounds[exact] = (lbg, ubg)
        lbx, ubx = self.lbx.copy(), self.ubx.copy()
        lbx[self.layout["reach"]], ubx[self.layout["reach"]] = 0.0, MAX_REACH
        for bounds in (lbx, ubx):
            bounds.setflags(write=False)
        self._variable_bounds_of = {False: (self.lbx, self.ubx), True: (lbx, ubx)}

    def _solver(self, warm: bool, max_iter: int) -> ca.Function:
        library = self._compiled.path() if self._compiled is not None else None
        key = (warm, max_iter, library is not None)
        if key not in self._solvers:  # (called with the lock held)
            options = dict(IPOPT_OPTIONS, **(WARM_OPTIONS if warm else {}), **{"ipopt.max_iter": max_iter})
            name = f"throw_{'warm_' if warm else ''}{max_iter}"
            if library is None:
                self._solvers[key] = ca.nlpsol(name, "ipopt", self.nlp, options)
            else:
                options.pop("expand")
                self._solvers[key] = ca.nlpsol(name, "ipopt", str(library), options)
        return self._solvers[key]

    def solve(self, x0: np.ndarray, params: np.ndarray, *, exact_angle: bool, max_iter: int = 200,
              multipliers: dict[str, np.ndarray] | None = None, free_reach: bool = False) -> Solution:
        """One IPOPT solve from ``x0`` (warm-started when ``multipliers`` are given)."""
        lbx, ubx = self.variable_bounds(free_reach=free_reach)
        lbg, ubg = self.bounds(exact_angle=exact_angle)
        args: dict[str, Any] = {"x0": np.clip(x0, lbx, ubx), "p": params, "lbx": lbx, "ubx": ubx,
                                "lbg": lbg, "ubg": ubg}
        if multipliers is not None:
            args["lam_x0"], args["lam_g0"] = multipliers["lam_x"], multipliers["lam_g"]
        with IPOPT_LOCK:
            solver = self._solver(multipliers is not None, int(max_iter))
            out = solver(**args)
            stats = solver.stats()
        x = np.array(out["x"]).ravel()
        violation = self.violation(x, params, exact_angle=exact_angle, free_reach=free_reach)
        return Solution(x=x, lam_x=np.array(out["lam_x"]).ravel(), lam_g=np.array(out["lam_g"]).ravel(),
                        success=bool(stats["success"]), status=str(stats["return_status"]),
                        iterations=int(stats.get("iter_count", 0)), violation=violation)

    def violation(self, x: np.ndarray, params: np.ndarray, *, exact_angle: bool, free_reach: bool = False) -> float:
        """Largest violation of any constraint or bound at ``x`` (0 when feasible)."""
        g = np.array(self.constraints(x, params)[0]).ravel()
        lbg, ubg = self.bounds(exact_angle=exact_angle)
        lbx, ubx = self.variable_bounds(free_reach=free_reach)
        return float(max(np.max(lbg - g), np.max(g - ubg), np.max(lbx - x), np.max(x - ubx), 0.0))

    # -- reading a solution ---------------------------------------------------------------------
    def part(self, x: np.ndarray, name: str) -> np.ndarray | float:
        """The named variable of ``x``: an array for ``q``/``dq``, a float otherwise."""
        value = x[self.layout[name]]
        return value if value.size > 1 or name in ("q", "dq") else float(value[0])

    def torque_ratios(self, x: np.ndarray, acceleration_share: float = 1.0) -> np.ndarray:
        """|τ| over the effort limits at the loads the problem bounds (:func:`.loads.stroke_loads`,
        with the ramps at ``acceleration_share`` of the limits), (LOADS, n); empty when it does
        not bound torques."""
        if self.torques is None:
            return np.zeros((0, self.n))
        params = np.zeros(N_PARAMETERS)
        params[11] = acceleration_share
        return np.abs(np.array(self._torque_ratios(x, params))).reshape(-1, self.n)

    def push_of(self, x: np.ndarray) -> float:
        """The path's acceleration at release [1/s, the path in seconds at the release speed]
        (0 but in a robust problem): the joints accelerate at ``push·dq`` there."""
        return float(x[self.layout["push"]][0]) if self.robust else 0.0

    def stroke_of(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, float, float]:
        """``(q_pre, q_post, release_fraction, throw_time)`` of a solution, as the trajectory takes them."""
        q, dq = x[self.layout["q"]], x[self.layout["dq"]]
        wind, follow = float(x[self.layout["wind"]][0]), float(x[self.layout["follow"]][0])
        return q - wind * dq, q + follow * dq, wind / (wind + follow), wind + follow


@dataclass(frozen=True)
class Solution:
    """What one IPOPT solve returned (``violation``: the largest constraint violation at ``x``)."""

    x: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray
    success: bool
    status: str
    iterations: int
    violation: float

    @property
    def multipliers(self) -> dict[str, np.ndarray]:
        return {"lam_x": self.lam_x, "lam_g": self.lam_g}


def parameters(target: np.ndarray, tan_low: float, tan_high: float, *, heading: float = 0.0,
               objective: str = "gentle", settings: ProblemSettings | None = None,
               tightening: float = 1.0, acceleration_share: float = 1.0) -> np.ndarray:
    """The parameter vector of a solve.

    Args:
        target: (3,) the target [m]; for the reach problem, the point the reach is measured from
            along ``heading`` [rad] (the base axis at the target height).
        tan_low, tan_high: tangents of the approach-angle bounds.
        objective: one of :data:`OBJECTIVES`: ``"gentle"`` (lowest joint speeds relative to
            limits), ``"reach"`` (farthest target), ``"steepest"``/``"shallowest"`` (angle range).
        settings: the margins (the finger cone and drift bound come from them).
        tightening: share of the finger cone and drift bound to allow (1: the settings').
        acceleration_share: share of the joints' acceleration limits the stroke's ramps may use
            (1: all; less where a throw's torques exceed their limits).
    """
    if objective not in OBJECTIVES:
        raise ValueError(f"objective must be one of {sorted(OBJECTIVES)}, got {objective!r}")
    st = settings or ProblemSettings()
    x, y, z = (float(c) for c in np.asarray(target, float).reshape(3))
    return np.array([x, y, z, heading, tan_low, tan_high, *OBJECTIVES[objective],
                     tightening * st.max_finger_drift, math.sin(tightening * st.clean_release_angle),
                     float(acceleration_share)])
