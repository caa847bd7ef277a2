"""plan(): a checked throw to a target at an approach angle, within the robot's limits.

The one-call tier is :func:`plan`. The lower tier is :class:`Planner`, which owns the IPOPT
problem (:class:`tossopt.problem.ThrowProblem`) for one robot, limits profile and stroke kind,
and also answers how far the robot can throw (:meth:`Planner.max_reach`) and which approach
angles work at a target (:meth:`Planner.approach_range`).
"""

from __future__ import annotations

import functools
import itertools
import math
import time
from collections.abc import Iterator
from dataclasses import dataclass, replace
from typing import Any, TypedDict

import numpy as np

from . import diagnosis
from . import problem as pr
from .arrays import readonly as _readonly
from .ballistics import GRAVITY
from .collision import safety_checker
from .errors import InfeasibleThrow, PlanCheckFailed
from .kinematics import frame_kinematics
from .library import StartLibrary, load_library
from .plans import Plan, Release, SolverReport
from .robot import Limits, Robot, load_robot
from .trajectory import ThrowTrajectory
from .validation import AngleRequest, check_budget, check_stroke, check_target, parse_approach_angle
from .verify import verify_plan
from .verify import wait_compiled as _wait_checks_compiled

RELEASE_TIGHTENING = (0.4, 0.12)
"""Fractions of the finger-drift bound tried, in turn, when a ball would graze a finger."""


class _ReleaseSettings(TypedDict):
    finger_drift: float
    clean_release_angle: float


@dataclass
class Start:
    """A start of the optimiser: variables, optional multipliers, the parameters it solved."""

    x: np.ndarray
    multipliers: dict[str, np.ndarray] | None
    params: np.ndarray | None
    source: str
    max_iter: int | None = None
    stages: tuple[str, ...] = pr.SOLVE_STAGES
    tightening: float = 1.0
    """The share of the default finger cone and drift bound to solve with (see :meth:`Planner._tightened`)."""


PATTERN_MAX_ITER = 200
"""IPOPT's iteration cap for a rough pattern start inside the library's span (a pattern start
that converges there takes fewer; failing ones would take seconds). Outside it: IPOPT's 400."""
LIBRARY_MAX_ITER = 60
"""IPOPT's iteration cap when Newton's method fails from a library throw inside the library's
span (the next start is likely better than a long solve). Outside it: IPOPT's 400."""
QUICK_LIBRARY_STARTS = 6
"""Library throws nearest a request inside the library's span that Newton's method alone is
tried from (about a millisecond each, failing or not) before any start gets the continuation
and IPOPT (tens of ms): where the nearest throw's active set does not carry over, a neighbour's
often does."""
LIBRARY_PATTERNS = 2
"""Pattern starts tried for a request inside the library's span (all five outside it)."""
SEARCH_BUDGET = 400
"""Solver iterations (IPOPT's and Newton's) one :meth:`Planner.plan` call may spend looking for a
throw, the quick reach included; about 0.4 s of IPOPT on one core of this project's machines.
A bound on work, not on time, so the same request always gets the same answer. The search
ends when it is spent, and the refusal says so."""
QUICK_REACH_BUDGET = 150
"""Of the search budget, the solver iterations of the quick reach asked outside the library's span."""
DIAGNOSIS_BUDGET = 200
"""Solver iterations the diagnosis of a refusal may spend (reach and approach-angle range)."""


def _collision_free_limits(robot: Robot) -> Limits:
    """The robot's limits with each joint range narrowed to where the links that joint alone
    moves stay clear of each other (the wrist: link 5 and link 7 meet beyond |A6| ≈ 105° in the
    primitive geometry), so that the collision check after a solve seldom has to refuse it."""
    lower, upper = robot.limits.position_lower.copy(), robot.limits.position_upper.copy()
    for joint, (low, high) in safety_checker(robot).joint_ranges().items():
        lower[joint], upper[joint] = max(lower[joint], low), min(upper[joint], high)
    return replace(robot.limits, position_lower=lower, position_upper=upper)


_A1 = np.array([idx.start for idx in (pr.IDX_PRE, pr.IDX_POST, pr.IDX_QREL, *pr.IDX_QMID)])
"""Where A1 sits in the solution vector (both stroke ends, the release, the checkpoints)."""


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2 * math.pi) - math.pi


# Start strokes for the free problem, in a frame turned to the target's heading:
# (A1 offset from the heading, q_pre, q_post). Tried in order; the seed's own comes first.
_STARTS: tuple[tuple[float, tuple[float, ...], tuple[float, ...]], ...] = (
    (math.pi, (0, 0, 0, 1.9, 0, -1.9, 0), (0, 0, 0, 0.4, 0, -0.4, 0)),
    (-math.pi / 2, (-0.9, 1.0, 0, 0.5, 0, 0.3, math.pi / 2), (0.9, 1.0, 0, 0.5, 0, 0.3, math.pi / 2)),
    (0.0, (0, -0.6, 0, 1.0, 0, -1.0, 0), (0, 0.9, 0, -0.5, 0, 0.5, 0)),
    (math.pi / 2, (0.9, 1.0, 0, 0.5, 0, 0.3, -math.pi / 2), (-0.9, 1.0, 0, 0.5, 0, 0.3, -math.pi / 2)),
    (math.pi, (0, 0.3, 0, 1.5, 0, -1.5, 0), (0, -0.3, 0, 0.2, 0, 0.2, 0)),
)


class Planner:
    """Plans throws for one robot, limits profile and stroke kind; reuses its IPOPT problem.

    Args:
        robot: a :class:`Robot` from :func:`load_robot`.
        stroke: ``"free"`` (every joint moves; default) or ``"seed"`` (the seed's A4/A6 stroke
            between its pre- and post-throw poses, A1 for heading).
        settings: margins of the problem.
        library: the start library (default: the shipped one for this robot, limits and stroke;
            ``False`` for none).
        pattern_max_iter: IPOPT's iteration cap from a rough pattern start (``None``: IPOPT's 400).

    A planner's calls share its solvers and budgets: use one planner per thread.
    """

    def __init__(self, robot: Robot, *, stroke: str = "free",
                 settings: pr.ProblemSettings | None = None, library: StartLibrary | None | bool = True,
                 pattern_max_iter: int | None = PATTERN_MAX_ITER) -> None:
        check_stroke(stroke)
        self.pattern_max_iter = pattern_max_iter
        self.robot = robot
        self.stroke = stroke
        if library is True:
            library = load_library(robot.name, robot.limits.name, stroke)
        self.library: StartLibrary | None = library or None
        self.kinematics = frame_kinematics(robot.model, robot.object_frame)
        self.problem = pr.ThrowProblem(self.kinematics, _collision_free_limits(robot), stroke=stroke,
                                       settings=settings or pr.ProblemSettings())
        landing = dict(self.problem.constraint_groups)["landing"]
        self._landing_xy = [landing.start, landing.start + 1]

    def wait_compiled(self, timeout: float | None = None) -> bool:
        """Block until the compiled versions of this planner's hot functions (Newton's KKT system,
        the checks' dynamics, exit gaps and collision bounds) are in use. On a machine's first use they compile in
        the background (tens of seconds) while CasADi's slower virtual machine serves; later
        processes load them from the cache at once. True if all are compiled."""
        newton = self.problem.newton.wait_compiled(timeout)
        return _wait_checks_compiled(self.robot, timeout) and newton

    # -- starts ---------------------------------------------------------------------------------
    def _start(self, q_pre: np.ndarray, q_post: np.ndarray, lam: float, target: np.ndarray,
               reach: float = 0.0) -> np.ndarray:
        """A start vector on a given stroke, its speed scaled so the ball roughly reaches the target."""
        u = q_post - q_pre
        q = q_pre + lam * u
        p = np.array(self.kinematics.position(q)).ravel()
        d = np.array(self.kinematics.jacobian(q) @ u).ravel()
        to_target = target[:2] - p[:2]
        if d[:2] @ to_target < 0:  # this stroke throws backwards: run it the other way
            q_pre, q_post, lam, u, d = q_post, q_pre, 1 - lam, -u, -d
        dh = max(math.hypot(d[0], d[1]), 1e-6)
        dist = max(float(np.linalg.norm(to_target)), 0.1)
        rise = max(dist * d[2] / dh - (target[2] - p[2]), 0.05)
        flight = math.sqrt(2 * rise / GRAVITY)
        scale = dist / (dh * flight)
        tau = 1.0 / max(scale, 1e-3)
        x = np.zeros(pr.N_X)
        x[pr.IDX_PRE], x[pr.IDX_POST] = q_pre, q_post
        x[pr.IDX_LAM], x[pr.IDX_TAU], x[pr.IDX_FLIGHT] = lam, tau, flight
        x[pr.IDX_ACC] = float(np.min(self.robot.limits.acceleration / np.maximum(np.abs(u), 1e-6)))
        x[pr.IDX_JERK] = float(np.min(self.robot.limits.jerk / np.maximum(np.abs(u), 1e-6)))
        x[pr.IDX_PEAK] = float(np.max((u / (tau * self.robot.limits.velocity)) ** 2))
        x[pr.IDX_REACH] = reach
        return pr.complete(x)

    def starts(self, target: np.ndarray) -> list[np.ndarray]:
        """Deterministic start vectors for a target, tried in order."""
        heading = math.atan2(target[1], target[0])
        patterns = _STARTS[:1] if self.stroke == "seed" else _STARTS
        out = []
        for offset, pre, post in patterns:
            q_pre, q_post = np.array(pre, float), np.array(post, float)
            q_pre[0] = _wrap(q_pre[0] + heading + offset)
            q_post[0] = _wrap(q_post[0] + heading + offset)
            if self.stroke == "seed":
                q_post[0] = q_pre[0]
            out.append(self._start(q_pre, q_post, 0.5, np.asarray(target, float)))
        return out

    def library_starts(self, target: np.ndarray, request: AngleRequest,
                       indices: list[int] | Iterator[int] | None = None, count: int = 2) -> Iterator[Start]:
        """Solved throws near the request (or the library's entries ``indices``) from the start
        library, turned to the target's heading, with their multipliers; at most ``count``, made
        as they are asked for (the first one usually converges)."""
        if self.library is None:
            return
        heading = math.atan2(target[1], target[0])
        lib = self.library
        if indices is None:
            indices = self._library_candidates(target, request, count)
        given, primal_only = 0, []
        for i in indices:
            if given == count:
                return
            x = self._turned(lib.solutions[i], lib.heading, heading)
            distance, height, lib_angle = lib.keys[i]
            solved = pr.parameters(np.array([distance * math.cos(heading), distance * math.sin(heading), height]),
                                   math.tan(lib_angle), math.tan(lib_angle), **self.release_settings)
            if self._a1_in_range(x):
                start = Start(x, self._turned_multipliers(lib.lam_g[i], lib.lam_x[i], lib.heading, heading),
                              solved, "library")
            elif lib.has_mirrored(i):
                # Turned past A1's range: the throw's mirror image about its vertical plane,
                # which turns the other way, with its own multipliers.
                mirrored = self._turned(lib.mirrored[i], -lib.heading, heading)
                start = Start(mirrored, self._turned_multipliers(lib.mirrored_lam_g[i], lib.mirrored_lam_x[i],
                                                                 -lib.heading, heading), solved, "library, mirrored")
            else:  # the image without multipliers: a primal start, tried after the others
                x = self._turned(pr.mirrored(lib.solutions[i]), -lib.heading, heading)
                x[pr.IDX_REACH] = distance
                primal_only.append(Start(x, None, None, "library, mirrored"))
                continue
            start.x[pr.IDX_REACH] = distance  # used by the reach problem; fixed at 0 otherwise
            given += 1
            yield start
        yield from primal_only[:count - given]

    def _library_candidates(self, target: np.ndarray, request: AngleRequest, count: int) -> Iterator[int]:
        """The library entries :meth:`library_starts` tries, in order: for a range of angles the
        gentlest throws of the request's cell within it (nearest the optimum, which need not lie
        on either bound), then the ``3 × count`` nearest; made as they are asked for (the
        nearest alone is a grid lookup, and the first start usually converges)."""
        assert self.library is not None
        lib = self.library
        distance, height = math.hypot(target[0], target[1]), float(target[2])
        seen = [] if request.exact else lib.gentlest(distance, height, request.low, request.high, pr.IDX_PEAK,
                                                     count=count)
        yield from seen

        def nearest() -> Iterator[int]:  # the nearest first, then (if asked for) the rest in order
            yield from lib.nearest(distance, height, request.typical, count=1)
            yield from lib.nearest(distance, height, request.typical, count=3 * count)

        for i in nearest():
            if i not in seen:
                seen.append(i)
                yield i

    def _a1_in_range(self, x: np.ndarray) -> bool:
        a1 = x[_A1]
        return bool(np.all((a1 >= self.problem.lbx[0]) & (a1 <= self.problem.ubx[0])))

    def _turned_multipliers(self, lam_g: np.ndarray, lam_x: np.ndarray, from_heading: float,
                            to_heading: float) -> dict[str, np.ndarray]:
        """The multipliers of a solution turned about the base axis (see :meth:`_turned`): the
        landing constraint is a world-frame vector, so its multipliers turn with the throw (every
        other constraint is the same in the turned frame)."""
        lam_g = np.array(lam_g, dtype=float)
        turn = to_heading - from_heading
        c, s = math.cos(turn), math.sin(turn)
        x, y = lam_g[self._landing_xy]
        lam_g[self._landing_xy] = c * x - s * y, s * x + c * y
        return {"lam_g": lam_g, "lam_x": np.array(lam_x, dtype=float)}

    @staticmethod
    def _turned(x: np.ndarray, from_heading: float, to_heading: float) -> np.ndarray:
        """A solution turned about the base axis from one heading to another (A1 only)."""
        x = np.array(x, dtype=float)
        a1 = x[_A1] + _wrap(to_heading - from_heading)
        # A1 covers ±170°: bring the stroke back by a full turn where that fits it in.
        widest = np.abs(a1).max()
        for shift in (-2 * math.pi, 2 * math.pi):
            turned = np.abs(a1 + shift)
            if np.all(turned < widest) and turned.max() < math.pi:
                a1 += shift
                break
        x[_A1] = a1
        return x

    # -- planning -------------------------------------------------------------------------------
    def plan(
        self,
        target: Any,
        approach_angle: float | tuple[float, float] | None = None,
        *,
        warm_start: Plan | None = None,
        initial_guess: np.ndarray | None = None,
        initial_multipliers: dict[str, np.ndarray] | None = None,
        diagnose: bool = True,
        budget: int | None = SEARCH_BUDGET,
    ) -> Plan:
        """Plan a throw; see :func:`tossopt.plan`. With ``diagnose=False`` a failure raises a bare
        :class:`InfeasibleThrow` at once, without the (slower) reach and angle-range diagnosis.
        ``budget``: solver iterations the search may spend (:data:`SEARCH_BUDGET`; ``None``: no
        bound, for the diagnosis either)."""
        t_start = time.perf_counter()
        target_arr = check_target(target)
        request = parse_approach_angle(approach_angle)
        budget = check_budget(budget)
        params = pr.parameters(target_arr, request.tan_low, request.tan_high, **self.release_settings)
        attempt = _Attempt(self, target_arr, request, params, t_start)
        with self.problem.budget(budget) as search:
            result, heading_reach, why = self._search(attempt, warm_start, initial_guess, initial_multipliers)
        if result is not None:
            return result
        spent = search is not None and search.cut  # a solve was cut short or kept from starting
        if not diagnose:
            raise InfeasibleThrow(attempt.summary(), reason=why, budget_spent=spent)
        with self.problem.budget(None if budget is None else DIAGNOSIS_BUDGET):
            raise self.diagnose(target_arr, request, attempt.failures, known_reach=heading_reach,
                                budget_spent=spent)

    def _search(self, attempt: _Attempt, warm_start: Plan | None, initial_guess: np.ndarray | None,
                initial_multipliers: dict[str, np.ndarray] | None
                ) -> tuple[Plan | None, tuple[float, np.ndarray] | None, str]:
        """The starts of one request in turn: the plan, or ``None`` with the quick reach at the
        target's heading and height (if asked) and why the search ended."""
        target_arr, request = attempt.target, attempt.request
        heading = math.atan2(target_arr[1], target_arr[0])
        distance = math.hypot(target_arr[0], target_arr[1])

        def covered() -> bool:  # asked (once) only when no given start planned the throw
            return self.library is None or self.library.covers(distance, float(target_arr[2]), request.typical)

        def given_starts() -> Iterator[Start]:
            if warm_start is not None:
                x_warm = self._turned(warm_start.solution, warm_start.heading, heading)
                x_warm[pr.IDX_REACH] = 0.0
                warm = self._turned_multipliers(warm_start.multipliers["lam_g"], warm_start.multipliers["lam_x"],
                                                warm_start.heading, heading)
                if warm_start.release_tightening < 1.0:
                    # Solved with a tighter release (its ball would have grazed a finger): a neighbour
                    # usually needs the same, and from the warm start's own settings Newton gets there.
                    yield Start(x_warm.copy(), warm, None, "warm start", stages=("newton",),
                                tightening=warm_start.release_tightening)
                yield Start(x_warm, warm, None, "warm start")
            if initial_guess is not None:
                yield Start(np.asarray(initial_guess, float), initial_multipliers, None, "initial guess")

        newton_tried: set[bytes] = set()

        def quick_starts() -> Iterator[Start]:
            for start in self.library_starts(target_arr, request, count=QUICK_LIBRARY_STARTS):
                if start.multipliers is not None:
                    newton_tried.add(start.x.tobytes())
                    yield replace(start, stages=("newton",))

        def library_starts(near: bool) -> Iterator[Start]:
            # Where the library's throws span the request, its neighbours are good starts and
            # their failing means the request is at the edge of what the robot can do: short
            # solves suffice. Outside its span (a sparse library, far out) they get IPOPT's 400.
            for start in self.library_starts(target_arr, request):
                start.max_iter = LIBRARY_MAX_ITER if near else None
                if start.x.tobytes() in newton_tried:  # its Newton try failed: the rest
                    start.stages = ("continuation", "ipopt")
                yield start

        def pattern_starts(near: bool) -> Iterator[Start]:
            patterns = self.starts(target_arr)
            for x0 in patterns[:LIBRARY_PATTERNS] if near else patterns:
                yield Start(x0, None, None, "stroke pattern", max_iter=self.pattern_max_iter if near else None)

        # Lazily: most requests are met by the first start.
        result = attempt.first(given_starts())
        if result is not None:
            return result, None, ""
        near = self.library is not None and covered()
        heading_reach: tuple[float, np.ndarray] | None = None
        if not near:
            # Outside what the library's throws span (beyond the farthest solved throw near this
            # height and angle, or at a height or angle it has none near): ask how far the robot
            # throws here before trying rough starts, which fail slowly on a target out of reach.
            with self.problem.budget(QUICK_REACH_BUDGET):
                heading_reach = self.max_reach(heading, float(target_arr[2]), request.as_argument(), thorough=False)
            # Nothing found at all says little (the quick reach is capped): go on to the other starts.
            if 0.0 < heading_reach[0] < distance:
                return None, heading_reach, "beyond reach"
        # The quick Newton tries inside the library's span only: outside it the neighbours are far
        # (a sparse library), and the budget is better spent on full solves.
        result = attempt.first(itertools.chain(quick_starts() if near else iter(()), library_starts(near),
                                               pattern_starts(near)))
        if result is not None:
            return result, heading_reach, ""
        # Before giving up: the farthest throw at this heading and height is itself a start,
        # and the best one near the edge of the reach.
        if heading_reach is None:
            heading_reach = self.max_reach(heading, float(target_arr[2]), request.as_argument(), thorough=False)
        reach, x_reach = heading_reach
        if reach >= distance:
            x0 = x_reach.copy()
            x0[pr.IDX_REACH] = 0.0
            result = attempt.first(iter([Start(x0, None, None, "farthest throw")]))
        return result, heading_reach, "no start converged"

    @property
    def release_settings(self) -> _ReleaseSettings:
        """The clean-release parameters of this planner's solves (finger drift bound and cone)."""
        st = self.problem.settings
        return {"finger_drift": float(st.max_finger_drift), "clean_release_angle": float(st.clean_release_angle)}

    def _tightened(self, params: np.ndarray, fraction: float) -> np.ndarray:
        """``params`` with the finger cone and the drift bound at ``fraction`` of their defaults."""
        tight = params.copy()
        tight[pr.IDX_P_DRIFT] = fraction * self.problem.settings.max_finger_drift
        tight[pr.IDX_P_CONE] = math.sin(fraction * self.problem.settings.clean_release_angle)
        return tight

    def _tighten_release(self, target: np.ndarray, request: AngleRequest, params: np.ndarray,
                         x: np.ndarray) -> Plan | None:
        """Re-solve from ``x`` with a tighter finger cone and drift bound; the first plan that passes.

        Without the multipliers: a warm start stays near the grazing solution, a cold one from
        it finds a clean throw more often."""
        for fraction in RELEASE_TIGHTENING:
            x_t, mult, ok, _, _ = self.problem.solve(x, self._tightened(params, fraction), exact_angle=request.exact)
            if not ok:
                continue
            try:
                return self._finish(target, request, x_t, mult, tightening=fraction)
            except PlanCheckFailed:
                x = x_t
        return None

    def _finish(self, target: np.ndarray, request: AngleRequest, x: np.ndarray,
                multipliers: dict[str, np.ndarray], tightening: float = 1.0) -> Plan:
        q_pre, q_post = x[pr.IDX_PRE], x[pr.IDX_POST]
        lam, tau, flight = float(x[pr.IDX_LAM]), float(x[pr.IDX_TAU]), float(x[pr.IDX_FLIGHT])
        trajectory = ThrowTrajectory.build(q_pre, q_post, lam, tau, self.robot.limits)
        q_rel, dq_rel = q_pre + lam * (q_post - q_pre), (q_post - q_pre) / tau
        checks = verify_plan(self.robot, trajectory, target, request, self.problem.settings)
        release = Release(q=q_rel, dq=dq_rel, position=checks.release_position,
                          velocity=checks.release_velocity, time=trajectory.release_time,
                          fraction=lam, throw_time=tau)
        return Plan(
            target=_readonly(target), release=release, flight_time=flight,
            approach_angle=checks.approach_angle, requested_angle=request,
            landing=_readonly(checks.landing), trajectory=trajectory, robot=self.robot,
            stroke=self.stroke, checks=checks,
            solver=SolverReport("", 0, 0, False, 0.0, 0.0), solution=_readonly(x),
            multipliers={k: v.copy() for k, v in multipliers.items()}, release_tightening=tightening,
        )

    # -- what the robot can do (see tossopt.diagnosis) --------------------------------------------
    def max_reach(self, heading: float, height: float,
                  approach_angle: float | tuple[float, float] | None = -math.pi / 4, *,
                  thorough: bool = True) -> tuple[float, np.ndarray]:
        """The farthest horizontal distance [m] the robot can throw to; see :func:`diagnosis.max_reach`."""
        return diagnosis.max_reach(self, heading, height, approach_angle, thorough=thorough)

    def approach_range(self, target: Any) -> tuple[float, float] | None:
        """The approach angles [rad] that reach ``target``; see :func:`diagnosis.approach_range`."""
        return diagnosis.approach_range(self, target)

    def diagnose(self, target: np.ndarray, request: AngleRequest, failures: list[str],
                 known_reach: tuple[float, np.ndarray] | None = None, *,
                 budget_spent: bool = False) -> InfeasibleThrow:
        """Why a request cannot be met; see :func:`diagnosis.diagnose`."""
        return diagnosis.diagnose(self, target, request, failures, known_reach, budget_spent=budget_spent)


class _Attempt:
    """The starts of one :meth:`Planner.plan` call, tried in turn, with their failures and timings."""

    def __init__(self, planner: Planner, target: np.ndarray, request: AngleRequest, params: np.ndarray,
                 t_start: float) -> None:
        self.planner, self.target, self.request, self.params = planner, target, request, params
        self.t_start, self.solve_time, self.tried = t_start, 0.0, 0
        self.failures: list[str] = []

    def summary(self) -> str:
        return f"no start converged: {', '.join(self.failures)}"

    def first(self, starts: Iterator[Start]) -> Plan | None:
        """The plan of the first start that solves and passes the checks, or None."""
        planner, request = self.planner, self.request
        for start in starts:
            self.tried += 1
            t0 = time.perf_counter()
            params = self.params if start.tightening == 1.0 else planner._tightened(self.params, start.tightening)
            x, mult, ok, status, iters = planner.problem.solve(
                start.x, params, exact_angle=request.exact, warm=start.multipliers,
                warm_params=start.params, max_iter=start.max_iter, stages=start.stages)
            self.solve_time += time.perf_counter() - t0
            if not ok:
                self.failures.append(status)
                if status == pr.BUDGET_EXHAUSTED:
                    return None
                continue
            try:
                result = planner._finish(self.target, request, x, mult, tightening=start.tightening)
            except PlanCheckFailed as exc:
                self.failures.append(f"check failed: {exc}")
                if "after release" not in str(exc) or start.tightening < 1.0:
                    continue  # (a tightened warm start that grazes: the plain one comes next)
                # The ball would graze a finger on its way out: the same throw with a tighter finger
                # cone and drift bound at release usually leaves cleanly.
                t0 = time.perf_counter()
                tightened = planner._tighten_release(self.target, request, self.params, x)
                self.solve_time += time.perf_counter() - t0
                if tightened is None:
                    continue
                result = tightened
            report = SolverReport(status, iters, self.tried, start.source == "warm start", self.solve_time,
                                  time.perf_counter() - self.t_start, start.source, tuple(self.failures))
            return _with_report(result, report)
        return None


def _with_report(plan: Plan, report: SolverReport) -> Plan:
    object.__setattr__(plan, "solver", report)
    return plan


def get_planner(robot: str = "iiwa7", limits: str = "datasheet", stroke: str = "free") -> Planner:
    """The shared :class:`Planner` for a robot, limits profile and stroke (built once)."""
    check_stroke(stroke)
    return _shared_planner(robot, limits, stroke)


@functools.lru_cache(maxsize=16)
def _shared_planner(robot: str, limits: str, stroke: str) -> Planner:
    return Planner(load_robot(robot, limits), stroke=stroke)


def plan(
    target: Any,
    approach_angle: float | tuple[float, float] | None = None,
    *,
    robot: str = "iiwa7",
    limits: str = "datasheet",
    stroke: str = "free",
    warm_start: Plan | None = None,
    budget: int | None = SEARCH_BUDGET,
) -> Plan:
    """Plan a throw of the grasped ball to ``target``.

    Args:
        target: (3,) target point in the robot's base frame [m], z up.
        approach_angle: angle of the ball's velocity at the target [rad], negative when descending:
            a float (exact), a ``(low, high)`` pair (a bound, like the seed's "at most −45°": ``(-1.5, -0.785)``),
            or ``None`` (any descending angle; the planner chooses).
        robot: ``"iiwa7"`` (default, the seed's arm) or ``"iiwa14"``.
        limits: ``"datasheet"`` (the real limits) or ``"seed"`` (relaxed, NOT physical: for
            comparison with the seed's published table).
        stroke: ``"free"`` (every joint; default) or ``"seed"`` (the seed's A4/A6 stroke).
        warm_start: a previous plan, typically for a neighbouring target, to start from.
        budget: solver iterations the search may spend (default :data:`SEARCH_BUDGET`, well under
            a second); once spent, the request is refused with ``budget_spent=True`` and a reason
            that says so. ``None`` searches without a bound (seconds, at the edge of the reach).

    Returns:
        A :class:`Plan` that passed every check: landing within 1 mm, approach angle within 0.1°
        of an exact request, all joint limits along the 1 ms-sampled trajectory, and torques
        within the effort limits.

    Raises:
        InvalidRequest: malformed input (NaN, wrong shape, |angle| >= 90°, unknown names).
        InfeasibleThrow: no throw within the limits reaches the request, or none was found within
            the budget (``budget_spent``); the message says why.
    """
    return get_planner(robot, limits, stroke).plan(target, approach_angle, warm_start=warm_start, budget=budget)
