"""The IPOPT problem over the release state of a straight joint-space throw stroke.

Unknowns (the vector ``x``)::

    q_pre (7)    the pre-throw configuration, where the arm rests before the throw [rad]
    q_post (7)   the end of the stroke, where it rests again [rad]
    lam          λ, the release fraction: q_rel = q_pre + λ (q_post − q_pre)
    tau          τ, the throw time [s]: release joint velocity dq_rel = (q_post − q_pre)/τ
    flight       the flight time from release to target [s]
    acc, jerk    the path acceleration and jerk the ramps may use [1/s², 1/s³]
    peak         the largest joint speed over its limit (squared), minimised for the gentlest throw
    reach        the target's horizontal distance [m] (a variable only in the reach problem)
    q_rel (7)    the release configuration, tied to the above by q_rel = q_pre + λ (q_post − q_pre)
    dq_rel (7)   the release joint velocity, tied by τ dq_rel = q_post − q_pre

    q_mid (2×7)  checkpoints halfway along the ramp and the stop, for the height constraint

The release state is lifted into variables of its own so that the kinematics (and their second
derivatives) are evaluated once, on 14 variables, rather than through the stroke's composition.

Constraints: the ballistic path from the release state passes through the target; the
approach angle lies in ``[low, high]``; every joint's release speed, the path acceleration and
jerk times its share of the stroke are within the joint limits; the ramp from rest and the stop
after release fit inside the stroke, whose ends lie inside the joint ranges, so the whole motion
does; the ball leaves through the open side of the grasp; the ball stays above the base plane.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from .ballistics import GRAVITY
from .kinematics import FrameKinematics
from .newton import KKTNewton
from .robot import Limits

N = 7
IDX_PRE = slice(0, 7)
IDX_POST = slice(7, 14)
IDX_LAM, IDX_TAU, IDX_FLIGHT, IDX_ACC, IDX_JERK, IDX_PEAK, IDX_REACH = range(14, 21)
IDX_QREL = slice(21, 28)
IDX_DQREL = slice(28, 35)
IDX_QMID = (slice(35, 42), slice(42, 49))
N_X = 49
N_P = 11
IDX_P_DRIFT = 9
IDX_P_CONE = 10

IPOPT_MAX_ITER = 400
"""IPOPT's iteration cap of an uncapped solve."""
BUDGET_CAPS = (25, 50, 100, 200)
"""IPOPT iteration caps a solve is cut to when less than it asks for is left of a budget (each
cap is a solver of its own, built on first use); below the smallest, no solve starts."""
BUDGET_EXHAUSTED = "Iteration_Budget_Exhausted"
"""The status of a solve that did not start because the request's iteration budget is spent."""
SOLVE_STAGES = ("newton", "continuation", "ipopt")
"""What :meth:`ThrowProblem.solve` runs, in this order: Newton's method on the start's active set
(with multipliers), Newton along a continuation from the start's own parameters, IPOPT."""


class IterationBudget:
    """Solver iterations (IPOPT's and Newton's) left to one request, shared by all its solves.

    A bound on work rather than on wall time, so that a request gets the same answer however
    busy the machine is. See :meth:`ThrowProblem.budget`.
    """

    def __init__(self, iterations: int) -> None:
        self.total = int(iterations)
        self.remaining = int(iterations)
        self.cut = False
        """Whether this budget cut a solve short or kept one from starting."""

    @property
    def spent(self) -> int:
        return self.total - self.remaining


SEED_PRE = np.array([0.0, 0.0, 0.0, 1.9, 0.0, -1.9, 0.0])
SEED_POST = np.array([0.0, 0.0, 0.0, 0.4, 0.0, -0.4, 0.0])


@dataclass(frozen=True)
class ProblemSettings:
    """Tunable margins of the throw problem.

    Attributes:
        position_margin: kept from each end of every joint range [rad].
        clean_release_angle: the ball's motion relative to the gripper at release must stay within
            this angle [rad] of the plane between the finger pads (5°: at 30° the simulated ball
            rode a finger pad after release).
        palm_angle: ... and must not point into the palm by more than this angle [rad].
        max_finger_drift: largest sideways (finger-normal) relative acceleration of the ball at
            release [m/s²], kept below the fingers' 5 m/s² so the opening finger moves away faster
            than the ball drifts towards it (measured in simulation: above it the ball rides a pad).
        min_height: lowest allowed ball-centre height above the base plane [m] at the stroke's
            checkpoints.
        min_flight_time: [s]. path_margin: spare path share in each ramp.
    """

    position_margin: float = 0.02
    clean_release_angle: float = np.radians(5.0)
    palm_angle: float = np.radians(30.0)
    max_finger_drift: float = 2.5
    min_height: float = 0.15
    min_flight_time: float = 0.05
    path_margin: float = 0.005
    max_throw_time: float = 20.0


@dataclass
class ThrowProblem:
    """One IPOPT problem (CasADi ``nlpsol``) and its bounds, for one robot, limits and stroke kind.

    The parameters of a solve (see :func:`parameters`) give the target, the approach-angle
    bounds and the objective. With the reach variable fixed at zero the target is the given
    point; freed, the target moves out along a heading and the objective can maximise its
    distance (the reach problem) or push the approach angle to either end (its range).
    """

    kinematics: FrameKinematics
    limits: Limits
    stroke: str = "free"
    settings: ProblemSettings = field(default_factory=ProblemSettings)

    def __post_init__(self) -> None:
        if self.stroke not in ("free", "seed"):
            raise ValueError(f"stroke must be 'free' or 'seed', got {self.stroke!r}")
        self._build()

    # -- construction -------------------------------------------------------------------------
    def _build(self) -> None:
        kin, lim, st = self.kinematics, self.limits, self.settings
        x = ca.SX.sym("x", N_X)
        # p: target xyz [m], heading of the reach direction [rad], tan_low, tan_high, the
        # objective weights (gentle, reach, slope), the finger-drift bound [m/s²] and the sine of
        # the finger cone.
        p = ca.SX.sym("p", N_P)
        q_pre, q_post = x[IDX_PRE], x[IDX_POST]
        lam, tau, flight = x[IDX_LAM], x[IDX_TAU], x[IDX_FLIGHT]
        acc, jerk, peak = x[IDX_ACC], x[IDX_JERK], x[IDX_PEAK]
        u = q_post - q_pre
        q_rel, dq_rel = x[IDX_QREL], x[IDX_DQREL]
        reach = x[IDX_REACH]
        target = p[0:3] + ca.vertcat(reach * ca.cos(p[3]), reach * ca.sin(p[3]), 0.0)
        tan_low, tan_high = p[4], p[5]
        gvec = ca.DM([0.0, 0.0, -GRAVITY])

        pos, rot = kin.position(q_rel), kin.rotation(q_rel)
        # The release velocity and the ball's acceleration relative to the gripper in its own axes
        # (carried along the chain in each link's axes: a third of the second derivatives of
        # differentiating the position), and the world velocity from them.
        local_vel = kin.local_velocity(q_rel, dq_rel)
        local_acc = rot.T @ gvec - kin.local_centripetal(q_rel, dq_rel)
        vel = rot @ local_vel
        groups: list[tuple[str, ca.SX, float | np.ndarray, float | np.ndarray]] = []

        def add(name: str, expr: ca.SX, lo: float | np.ndarray, hi: float | np.ndarray) -> None:
            groups.append((name, expr, lo, hi))

        add("release_q", q_rel - (q_pre + lam * u), 0.0, 0.0)
        add("release_dq", tau * dq_rel - u, 0.0, 0.0)
        add("landing", pos + vel * flight + 0.5 * gvec * flight**2 - target, 0.0, 0.0)
        horizontal = ca.sqrt(vel[0] ** 2 + vel[1] ** 2 + 1e-12)
        vz_land = vel[2] - GRAVITY * flight
        add("approach_low", vz_land - tan_low * horizontal, 0.0, ca.inf)
        add("approach_high", vz_land - tan_high * horizontal, -ca.inf, 0.0)
        # Release speed of every joint within its limit (bounds on dq_rel), and the peak ratio.
        ratios = (dq_rel / lim.velocity) ** 2
        add("peak", ratios - peak, -ca.inf, 0.0)
        add("acceleration", ca.vertcat(acc * u, -acc * u) - np.tile(lim.acceleration, 2), -ca.inf, 0.0)
        add("jerk", ca.vertcat(jerk * u, -jerk * u) - np.tile(lim.jerk, 2), -ca.inf, 0.0)
        speed = 1 / tau
        ramp = speed**2 / (2 * acc) + speed * acc / (2 * jerk)
        add("ramp", ramp - lam, -ca.inf, -st.path_margin)
        add("stop", ramp - (1 - lam), -ca.inf, -st.path_margin)
        # Clean release: motion of the ball relative to the gripper, in the gripper frame.
        sin_a = p[IDX_P_CONE]
        sin_p = float(np.sin(st.palm_angle))
        for name, local in (("release_velocity", local_vel), ("release_acceleration", local_acc)):
            norm = ca.sqrt(ca.sumsqr(local) + 1e-9)
            add(f"clean_{name}_fingers", local[0] ** 2 - (sin_a * norm) ** 2, -ca.inf, 0.0)
            add(f"clean_{name}_palm", local[1] + sin_p * norm, 0.0, ca.inf)
        # After release the ball drifts towards a finger pad at the sideways part of its relative
        # acceleration; the opening finger must outrun it (the WSG 50 accelerates at 5 m/s²).
        side = local_acc[0]
        add("clean_release_finger_drift", side**2 - p[IDX_P_DRIFT] ** 2, -ca.inf, 0.0)
        # Heights at the stroke's ends, release and two lifted checkpoints; the checks sample it all.
        q_mid_ramp, q_mid_stop = x[IDX_QMID[0]], x[IDX_QMID[1]]
        add("checkpoint_ramp", q_mid_ramp - (q_pre + 0.5 * lam * u), 0.0, 0.0)
        add("checkpoint_stop", q_mid_stop - (q_pre + (0.5 + 0.5 * lam) * u), 0.0, 0.0)
        checkpoints = ca.vertcat(*[kin.position(q)[2] for q in (q_pre, q_mid_ramp, q_rel, q_mid_stop, q_post)])
        add("height", checkpoints, st.min_height, ca.inf)
        if self.stroke == "seed":
            add("seed_heading", q_pre[0] - q_post[0], 0.0, 0.0)

        gentle = peak + 0.1 * ca.sum1(ratios) / N + 1e-3 * ca.sumsqr(u)
        objective = p[6] * gentle - p[7] * reach + p[8] * vz_land / horizontal + 1e-4 * peak
        g = ca.vertcat(*[expr for _, expr, _, _ in groups])
        self._nlp = {"x": x, "p": p, "f": objective, "g": g}
        self.constraint_groups: list[tuple[str, slice]] = []
        lbg, ubg, start = [], [], 0
        for name, expr, lo, hi in groups:
            n = expr.numel()
            self.constraint_groups.append((name, slice(start, start + n)))
            lbg.append(np.broadcast_to(np.asarray(lo, float), (n,)))
            ubg.append(np.broadcast_to(np.asarray(hi, float), (n,)))
            start += n
        self.lbg, self.ubg = np.concatenate(lbg), np.concatenate(ubg)
        self._bounds_of: dict[bool, tuple[np.ndarray, np.ndarray]] = {}
        self.lbx, self.ubx = self._variable_bounds()
        base: dict[str, Any] = {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False, "expand": True,
                "ipopt.max_iter": IPOPT_MAX_ITER, "ipopt.tol": 1e-10, "ipopt.constr_viol_tol": 1e-10,
                "ipopt.acceptable_iter": 0}
        self._options = base
        self.solver = ca.nlpsol("throw", "ipopt", self._nlp, base)
        warm = dict(base, **{"ipopt.warm_start_init_point": "yes", "ipopt.warm_start_bound_push": 1e-9,
                             "ipopt.warm_start_mult_bound_push": 1e-9, "ipopt.mu_init": 1e-6,
                             "ipopt.warm_start_slack_bound_push": 1e-9})
        self._warm_options = warm
        self.warm_solver = ca.nlpsol("throw_warm", "ipopt", self._nlp, warm)
        self._short_solvers: dict[tuple[bool, int], ca.Function] = {}
        self._budgets: list[IterationBudget] = []
        self.newton = KKTNewton(self._nlp, name=f"tossopt_kkt_{self.stroke}")
        self.release_state = ca.Function("release_state", [x], [q_rel, dq_rel, pos, vel])
        self._constraints = ca.Function("g", [x, p], [g])

    def _variable_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lim, st = self.limits, self.settings
        lo_q = lim.position_lower + st.position_margin
        hi_q = lim.position_upper - st.position_margin
        lbx = np.full(N_X, -np.inf)
        ubx = np.full(N_X, np.inf)
        lbx[IDX_PRE], ubx[IDX_PRE] = lo_q, hi_q
        lbx[IDX_POST], ubx[IDX_POST] = lo_q, hi_q
        lbx[IDX_LAM], ubx[IDX_LAM] = 0.02, 0.98
        lbx[IDX_TAU], ubx[IDX_TAU] = 1e-3, st.max_throw_time
        lbx[IDX_FLIGHT], ubx[IDX_FLIGHT] = st.min_flight_time, 10.0
        lbx[IDX_ACC], ubx[IDX_ACC] = 1e-3, 1e6
        lbx[IDX_JERK], ubx[IDX_JERK] = 1e-2, 1e8
        lbx[IDX_PEAK], ubx[IDX_PEAK] = 0.0, 1.0
        lbx[IDX_REACH], ubx[IDX_REACH] = 0.0, 0.0
        lbx[IDX_QREL], ubx[IDX_QREL] = lo_q, hi_q
        lbx[IDX_DQREL], ubx[IDX_DQREL] = -lim.velocity, lim.velocity
        for idx in IDX_QMID:
            lbx[idx], ubx[idx] = lo_q, hi_q
        if self.stroke == "seed":
            for idx, nominal in ((IDX_PRE, SEED_PRE), (IDX_POST, SEED_POST)):
                lbx[idx][1:] = nominal[1:]
                ubx[idx][1:] = nominal[1:]
        return lbx, ubx

    # -- solving ------------------------------------------------------------------------------
    @contextlib.contextmanager
    def budget(self, iterations: int | None) -> Iterator[IterationBudget | None]:
        """Bound the solver iterations of every :meth:`solve` inside the ``with`` block.

        Budgets nest: a solve may use what is left of the tightest one, and spends from all.
        IPOPT's cap is cut to the largest of :data:`BUDGET_CAPS` that fits; once less than the
        smallest is left, :meth:`solve` returns :data:`BUDGET_EXHAUSTED` without solving.
        Newton's iterations (at most a few tens, each a fraction of IPOPT's cost) are counted
        but not cut. ``None``: no bound (yields ``None``). Not thread-safe, like the solvers.
        """
        if iterations is None:
            yield None
            return
        budget = IterationBudget(iterations)
        self._budgets.append(budget)
        try:
            yield budget
        finally:
            self._budgets.remove(budget)

    def _left(self) -> float:
        return min((b.remaining for b in self._budgets), default=math.inf)

    def _bind(self, wanted: float) -> float:
        """What is left for a solve that wants ``wanted`` iterations; the budget(s) that bind are
        marked as having cut it."""
        left = self._left()
        if wanted > left:
            for b in self._budgets:
                if b.remaining == left:
                    b.cut = True
        return left

    def _spend(self, iterations: int) -> None:
        for b in self._budgets:
            b.remaining -= max(int(iterations), 0)

    def solve(
        self,
        x0: np.ndarray,
        params: np.ndarray,
        *,
        exact_angle: bool,
        warm: dict[str, np.ndarray] | None = None,
        free_reach: bool = False,
        newton: bool = True,
        warm_params: np.ndarray | None = None,
        continuation_steps: int = 4,
        max_iter: int | None = None,
        stages: tuple[str, ...] = SOLVE_STAGES,
    ) -> tuple[np.ndarray, dict[str, np.ndarray], bool, str, int]:
        """Solve from ``x0``; returns (x, multipliers, success, status, iterations).

        With ``warm`` multipliers, Newton's method on the warm start's active set is tried first
        (:mod:`tossopt.newton`). If it does not converge and ``warm_params`` (the parameters the
        warm start solved) are given, Newton follows the solution from those parameters to these
        in ``continuation_steps`` steps. IPOPT, warm-started, takes over when the active set changes.
        ``max_iter`` caps IPOPT's iterations below the default 400 (a rough start that has not
        converged by then rarely does; see :meth:`Planner.plan`); an active :meth:`budget` may cut
        it further, or skip the solve (status :data:`BUDGET_EXHAUSTED`). ``stages``: which of
        :data:`SOLVE_STAGES` to run (``("newton",)``: Newton's method alone, a quick try that
        fails with status ``"Newton_Failed: <why>"``; ``("continuation", "ipopt")``: the rest,
        after such a try from the same start).
        """
        if stages != SOLVE_STAGES and set(stages) - set(SOLVE_STAGES):
            raise ValueError(f"unknown solve stages {sorted(set(stages) - set(SOLVE_STAGES))}; "
                             f"choose from {SOLVE_STAGES}")
        lbg, ubg = self._bounds(exact_angle)
        if self._bind(BUDGET_CAPS[0]) < BUDGET_CAPS[0]:
            return self._not_solved(x0)
        lbx, ubx = self.lbx, self.ubx
        if free_reach:
            lbx, ubx = lbx.copy(), ubx.copy()
            lbx[IDX_REACH], ubx[IDX_REACH] = 0.0, 50.0
        x0 = np.clip(x0, lbx, ubx)
        newton_iterations, newton_failed = 0, "Newton_Failed: no multipliers"
        if warm is not None and newton and "newton" in stages:
            # A Newton-only try gives up on a diverging start at once; before continuation and
            # IPOPT, Newton takes its full steps (the budget it would leave goes to IPOPT otherwise).
            result = self.newton.solve(x0, warm["lam_g"], warm["lam_x"], params, lbx, ubx, lbg, ubg,
                                       give_up_diverging=tuple(stages) == ("newton",))
            self._spend(result.iterations)
            if result.success:
                mult = {"lam_x": result.lam_x, "lam_g": result.lam_g}
                return result.x, mult, True, "Newton_Converged", result.iterations
            newton_iterations, newton_failed = result.iterations, f"Newton_Failed: {result.reason}"
        if warm is not None and newton and warm_params is not None and "continuation" in stages:
            x_c, lam_g, lam_x, total = x0, warm["lam_g"], warm["lam_x"], newton_iterations
            for k in range(1, continuation_steps + 1):
                t = k / continuation_steps
                step = self.newton.solve(x_c, lam_g, lam_x, (1 - t) * warm_params + t * params,
                                         lbx, ubx, lbg, ubg, max_iter=6, chord=False)
                total += step.iterations
                self._spend(step.iterations)
                if not step.success:
                    newton_failed = f"Newton_Failed: continuation, {step.reason}"
                    break
                x_c, lam_g, lam_x = step.x, step.lam_g, step.lam_x
            else:
                return x_c, {"lam_x": lam_x, "lam_g": lam_g}, True, "Newton_Continuation", total
        if "ipopt" not in stages:
            return self._not_solved(x0, newton_failed)
        args = {"x0": x0, "p": params, "lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg}
        if warm is not None:
            args["lam_x0"], args["lam_g0"] = warm["lam_x"], warm["lam_g"]
        wanted = max_iter or IPOPT_MAX_ITER
        left = self._bind(wanted)
        if left < BUDGET_CAPS[0]:  # Newton's tries spent the rest
            return self._not_solved(x0)
        if wanted > left:
            max_iter = max(c for c in BUDGET_CAPS if c <= left)
        solver = self._solver(warm is not None, max_iter)
        out = solver(**args)
        stats = solver.stats()
        self._spend(int(stats.get("iter_count", 0)))
        mult = {"lam_x": np.array(out["lam_x"]).ravel(), "lam_g": np.array(out["lam_g"]).ravel()}
        return (np.array(out["x"]).ravel(), mult, bool(stats["success"]), str(stats["return_status"]),
                int(stats.get("iter_count", -1)))

    def _not_solved(self, x0: np.ndarray, status: str = BUDGET_EXHAUSTED
                    ) -> tuple[np.ndarray, dict[str, np.ndarray], bool, str, int]:
        """The answer of a solve that found nothing: by default, one the budget did not let start."""
        return (np.array(x0, float), {"lam_x": np.zeros(N_X), "lam_g": np.zeros(self.lbg.size)}, False,
                status, 0)

    def _solver(self, warm: bool, max_iter: int | None) -> ca.Function:
        if max_iter is None:
            return self.warm_solver if warm else self.solver
        key = (warm, int(max_iter))
        if key not in self._short_solvers:  # built on first use: it takes a few tens of ms
            options = dict(self._warm_options if warm else self._options, **{"ipopt.max_iter": int(max_iter)})
            self._short_solvers[key] = ca.nlpsol(f"throw_{'warm_' if warm else ''}{max_iter}", "ipopt",
                                                 self._nlp, options)
        return self._short_solvers[key]

    def _bounds(self, exact_angle: bool) -> tuple[np.ndarray, np.ndarray]:
        """The constraint bounds of a solve (read-only; made once per kind)."""
        if exact_angle not in self._bounds_of:
            lbg, ubg = self.lbg.copy(), self.ubg.copy()
            if exact_angle:
                groups = dict(self.constraint_groups)
                lbg[groups["approach_low"]], ubg[groups["approach_low"]] = 0.0, 0.0
                lbg[groups["approach_high"]], ubg[groups["approach_high"]] = -np.inf, np.inf
            for bounds in (lbg, ubg):
                bounds.setflags(write=False)
            self._bounds_of[exact_angle] = (lbg, ubg)
        return self._bounds_of[exact_angle]

    def constraint_values(self, x: np.ndarray, params: np.ndarray) -> np.ndarray:
        return np.array(self._constraints(x, params)).ravel()

    def violation(self, x: np.ndarray, params: np.ndarray, *, exact_angle: bool) -> float:
        """Largest constraint violation of ``x`` (0 when feasible)."""
        g = self.constraint_values(x, params)
        lbg, ubg = self._bounds(exact_angle)
        return float(max(np.max(lbg - g), np.max(g - ubg), np.max(self.lbx - x), np.max(x - self.ubx), 0.0))


def parameters(
    target: np.ndarray,
    tan_low: float,
    tan_high: float,
    *,
    heading: float = 0.0,
    objective: str = "gentle",
    finger_drift: float = ProblemSettings.max_finger_drift,
    clean_release_angle: float = ProblemSettings.clean_release_angle,
) -> np.ndarray:
    """The parameter vector of a solve.

    Args:
        target: (3,) the target [m]; for the reach problem the point the reach is measured from
            along ``heading`` (the base axis at the target height).
        tan_low, tan_high: tangents of the approach-angle bounds.
        heading: direction of the reach variable [rad].
        objective: ``"gentle"`` (lowest joint speeds relative to limits), ``"reach"`` (farthest
            target), ``"steepest"`` or ``"shallowest"`` (approach-angle range).
        finger_drift: bound on the ball's sideways relative acceleration at release [m/s²]
            (``ProblemSettings.max_finger_drift`` by default; the planner tightens it for a throw
            whose ball would still touch a finger on its way out).
        clean_release_angle: the finger cone [rad] (``ProblemSettings.clean_release_angle`` by
            default; tightened likewise).
    """
    weights = {"gentle": (1.0, 0.0, 0.0), "reach": (0.0, 1.0, 0.0),
               "steepest": (0.0, 0.0, 1.0), "shallowest": (0.0, 0.0, -1.0)}
    if objective not in weights:
        raise ValueError(f"objective must be one of {sorted(weights)}, got {objective!r}")
    x, y, z = (float(v) for v in np.asarray(target, float).reshape(3))
    return np.array([x, y, z, heading, tan_low, tan_high, *weights[objective], finger_drift,
                     math.sin(clean_release_angle)], dtype=float)


def complete(x: np.ndarray) -> np.ndarray:
    """Fill the lifted release state of ``x`` from its stroke, fraction and throw time."""
    x = np.array(x, dtype=float)
    u = x[IDX_POST] - x[IDX_PRE]
    x[IDX_QREL] = x[IDX_PRE] + x[IDX_LAM] * u
    x[IDX_DQREL] = u / x[IDX_TAU]
    x[IDX_QMID[0]] = x[IDX_PRE] + 0.5 * x[IDX_LAM] * u
    x[IDX_QMID[1]] = x[IDX_PRE] + (0.5 + 0.5 * x[IDX_LAM]) * u
    return x


MIRROR = np.array([-1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0])
"""Joint signs of the mirror image about the arm's vertical plane: the z-axis joints flip."""


def mirrored(x: np.ndarray) -> np.ndarray:
    """The mirror image of a solution about the x–z plane (heading φ becomes −φ)."""
    x = np.array(x, dtype=float)
    for idx in (IDX_PRE, IDX_POST, IDX_QREL, IDX_DQREL, *IDX_QMID):
        x[idx] = MIRROR * x[idx]
    return x
