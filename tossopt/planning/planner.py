"""plan(): a checked throw to a target at an approach angle, within the robot's limits.

The one-call tier is :func:`plan`. The lower tier is :class:`Planner`, which owns the problem
(:class:`.problem.ThrowProblem`) and the release table (:class:`.table.ReleaseTable`) of one
robot, limits profile and stroke, and also answers how far the robot can throw
(:meth:`Planner.max_reach`) and which approach angles work at a target
(:meth:`Planner.approach_range`).
"""

from __future__ import annotations

import functools
import math
import os
import threading
import time
from collections.abc import Iterator
from dataclasses import replace
from typing import Any

import numpy as np

from ..arrays import readonly
from ..checks import verify_plan
from ..checks import wait_compiled as verify_compiled
from ..errors import InfeasibleThrow, InvalidRequest, TossoptError
from ..kinematics import frame_kinematics
from ..plans import Plan, Release, SolverReport
from ..robot import LIMIT_PROFILES, Robot, load_robot
from ..trajectory import ThrowTrajectory
from ..validation import (
    AngleRequest,
    check_budget,
    check_jitter,
    check_stroke,
    check_target,
    finite_number,
    parse_approach_angle,
)
from . import diagnosis, reach, search
from .arm import base_turns_throws, collision_free_limits, relaxes, seed_stroke_line, shipped
from .atlas import Atlas, prepare, prepare_in_background
from .loads import torque_function
from .problem import Solution, Stroke, ThrowProblem
from .reach import Reach, ReachMap
from .settings import ProblemSettings
from .starts import retargeted
from .table import ReleaseTable

ROBUST_JITTER = 0.02
"""The release jitter [s] a robust planner's throws bear unless told otherwise (a WSG 50 on a
fieldbus: a few milliseconds; the robustness benchmark's studied range: ±20 ms)."""
SEARCH_BUDGET = 2000
"""IPOPT iterations one :meth:`Planner.plan` call may spend on the warm and the table's starts
(each polish takes 10–60; the budget bounds work, not time, so a request always gets the same
answer). A refusal's evidence is solved and tried all the same (see :mod:`.search`)."""


class Planner:
    """Plans throws for one robot, limits profile and stroke.

    Args:
        robot: a :class:`Robot` (see :func:`tossopt.load_robot`) or a shipped robot's name
            (datasheet limits).
        stroke: ``"free"`` (every joint moves; default) or ``"seed"`` (the seed's A4/A6 stroke).
        settings: the problem's margins.
        table_size: configurations in the release table (default :data:`.table.TABLE_SIZE`).

    Safe to call from many threads at once: the problem, the table and a fixed line's family
    (:mod:`.line`) are read-only once built (each on first use, once, under a lock), Pinocchio's
    workspaces are per thread, and IPOPT's solves take turns (see :data:`.problem.IPOPT_LOCK`).
    """

    def __init__(self, robot: Robot | str, *, stroke: str = "free", settings: ProblemSettings | None = None,
                 table_size: int | None = None, robust: bool = False) -> None:
        check_stroke(stroke)
        if isinstance(robot, str):
            robot = load_robot(robot)
        elif not isinstance(robot, Robot):
            raise InvalidRequest(f"robot must be a Robot (tossopt.load_robot(name, limits)) or a robot's name, "
                                 f"got {type(robot).__name__}")
        if not base_turns_throws(robot):
            raise InvalidRequest(f"{robot.name}: the planner needs a first joint that turns the arm about the "
                                 "vertical axis through the base origin")
        self.robot, self.stroke, self.robust = robot, stroke, bool(robust)
        self.kinematics = frame_kinematics(robot.model, robot.object_frame)
        line = seed_stroke_line(robot) if stroke == "seed" else Stroke()
        settings = settings or ProblemSettings.for_gripper(robot.gripper.max_acceleration)
        self.problem = ThrowProblem(self.kinematics, collision_free_limits(robot), line, settings,
                                    robust=self.robust)
        self._loaded: ThrowProblem | None = None
        self._torques = torque_function(robot.model)
        self._variants: dict[bool, Planner] = {self.robust: self}
        self.problem.compile()
        self._table_size = table_size
        self._tables: tuple[ReleaseTable, Atlas, bool] | None = None
        self._lock = threading.Lock()
        # What is kept in the cache: nothing with TOSSOPT_REACH_MAP=off (a planner as on a fresh machine).
        self._kept = None if os.environ.get(reach.MAP_MODE) == "off" else self.problem.fingerprint()
        self.reach_map = ReachMap(self, self._kept)

    def stricter(self) -> list[Planner]:
        """The shared planners of this robot and stroke under the shipped limit profiles that
        this one relaxes (every limit at least as loose, the same joint ranges): a throw found
        under one of those is a throw here too, so the search tries them before refusing."""
        if not shipped(self.robot):
            return []
        mine, out = self.robot.limits, []
        for profile in (name for name in LIMIT_PROFILES if name != mine.name):
            try:
                other = load_robot(self.robot.name, profile).limits
            except TossoptError:  # this robot ships no such profile
                continue
            if relaxes(mine, other):
                out.append(get_planner(self.robot.name, profile, self.stroke, robust=self.robust))
        return out

    def variant(self, robust: bool) -> Planner:
        """The planner of the same robot, limits and stroke whose throws are (``robust=True``) or
        are not robust to the release instant (shared for the shipped robots)."""
        robust = bool(robust)
        if robust not in self._variants:
            with self._lock:
                if robust not in self._variants:
                    if shipped(self.robot):
                        found = get_planner(self.robot.name, self.robot.limits.name, self.stroke, robust=robust)
                    else:
                        found = Planner(self.robot, stroke=self.stroke, settings=self.problem.settings,
                                        table_size=self._table_size, robust=robust)
                    self._variants[robust] = found
        return self._variants[robust]

    def wait_compiled(self, timeout: float | None = None) -> bool:
        """Block until the problem's and the checks' compiled code is in use (compiled once per
        machine, in a minute or so, while CasADi's virtual machine serves). True if it is."""
        return self.problem.wait_compiled(timeout) and verify_compiled(self.robot, timeout)

    @property
    def loaded_problem(self) -> ThrowProblem:
        """The same problem with the stroke's torques bounded too (:mod:`.loads`), for the throws
        the torque check refused: built and compiled on first use (its 35 inverse-dynamics
        loads would double the plain problem's time, on arms whose torques seldom bind)."""
        if self._loaded is None:
            with self._lock:
                if self._loaded is None:
                    plain = self.problem
                    loaded = ThrowProblem(self.kinematics, plain.limits, plain.stroke, plain.settings,
                                          robust=self.robust, torques=self._torques)
                    loaded.compile()
                    self._loaded = loaded
        return self._loaded

    @property
    def table(self) -> ReleaseTable:
        """The release table, built on first use (about 0.1–1 s) and again, once, when the reach
        map is complete, with the release configurations of the map's throws added (known to throw
        far, where few quasi-random ones do)."""
        return self._prepared()[0]

    @property
    def atlas(self) -> Atlas:
        """The :class:`.atlas.Atlas` of the release table (complete once :meth:`prepare` is done)."""
        return self._prepared()[1]

    def _prepared(self) -> tuple[ReleaseTable, Atlas, bool]:
        if self._tables is None or (not self._tables[2] and self.reach_map.is_complete):
            with self._lock:
                mapped = self.reach_map.is_complete
                if self._tables is None or (not self._tables[2] and mapped):
                    table = ReleaseTable(self.kinematics, self.problem.limits, self.problem.settings,
                                         self.problem.stroke, size=self._table_size, torques=self._torques,
                                         extra=self.reach_map.configurations() if mapped else None)
                    self._tables = (table, Atlas(table, self._kept, robust=self.robust), mapped)
        return self._tables

    def prepare(self) -> None:
        """Complete the reach map and the atlas now (once per machine: both are kept in the cache;
        minutes on first use). By default :meth:`plan` starts this in a background thread; see
        :data:`.reach.MAP_MODE`."""
        prepare(self)

    # -- planning -------------------------------------------------------------------------------
    def plan(self, target: Any, approach_angle: float | tuple[float, float] | None = None, *,
             warm_start: Plan | None = None, diagnose: bool = True, budget: int | None = SEARCH_BUDGET,
             initial_guess: np.ndarray | None = None, initial_multipliers: dict[str, np.ndarray] | None = None,
             release_jitter: float | None = None) -> Plan:
        """Plan a throw; see :func:`tossopt.plan`.

        ``diagnose=False``: the same search, but a refusal says only what the search tried.
        ``initial_guess`` (and its ``initial_multipliers``): a solution vector of this
        planner's problem to try first (a saved plan's, to replay it). ``release_jitter``: by
        default 0 for a plain planner and :data:`ROBUST_JITTER` for a robust one; a jitter of
        the other kind is planned by the other variant of this planner (:meth:`variant`)."""
        jitter = (ROBUST_JITTER if self.robust else 0.0) if release_jitter is None else check_jitter(release_jitter)
        if (jitter > 0) != self.robust:
            return self.variant(jitter > 0).plan(target, approach_angle, warm_start=warm_start, diagnose=diagnose,
                                                 budget=budget, initial_guess=initial_guess,
                                                 initial_multipliers=initial_multipliers, release_jitter=jitter)
        target_arr, request = check_target(target), parse_approach_angle(approach_angle)
        record = search.Record(request, target_arr, budget=check_budget(budget), started_at=time.perf_counter(),
                               jitter=jitter)
        if warm_start is not None and not isinstance(warm_start, Plan):
            raise InvalidRequest(f"warm_start must be a Plan, got {type(warm_start).__name__}")
        guess = None
        if initial_guess is not None:
            guess = np.asarray(initial_guess, float)
            if guess.shape != (self.problem.size,):
                raise InvalidRequest(f"initial_guess must have shape ({self.problem.size},), got {guess.shape}")
        shapes = {"lam_x": (self.problem.size,), "lam_g": (self.problem.lbg.size,)}
        if initial_multipliers is not None and (not isinstance(initial_multipliers, dict) or {
                k: np.asarray(initial_multipliers[k]).shape if k in initial_multipliers else None
                for k in shapes} != shapes):
            raise InvalidRequest(f"initial_multipliers must be a dict of lam_x {shapes['lam_x']} and lam_g "
                                 f"{shapes['lam_g']} arrays")
        given = list(self._given(record, warm_start, guess, initial_multipliers))
        try:
            result = search.search(self, record, given)
        finally:
            prepare_in_background(self)  # once, after the first request (see .atlas)
        if result is not None:
            return result
        if not diagnose:
            raise InfeasibleThrow(f"no throw found: {'; '.join(record.failures[-3:])}", reason="no throw found",
                                  budget_spent=record.budget_spent)
        raise diagnosis.diagnose(self, record)

    def _given(self, record: search.Record, warm_start: Plan | None, guess: np.ndarray | None,
               multipliers: dict[str, np.ndarray] | None) -> Iterator[search.Start]:
        """The caller's starts: an initial guess, a warm start (turned to the target's heading)."""
        heading = record.heading
        if guess is not None:
            yield search.Start(guess, "initial guess", multipliers)
        if warm_start is not None:
            if warm_start.robot is not self.robot and (warm_start.robot.name, warm_start.robot.nq) != (
                    self.robot.name, self.robot.nq) or warm_start.solution.size != self.problem.size:
                raise InvalidRequest("warm_start is a plan of another robot or problem; plan without it")
            share, multipliers = warm_start.acceleration_share, dict(warm_start.multipliers)
            again = retargeted(self, warm_start.release.q, record.target, record.request)
            if again is not None:  # the same configuration, its throw to this target in closed form
                yield replace(again, tightening=warm_start.release_tightening, acceleration_share=share)
            x = search.turned(self, warm_start.solution, warm_start.heading, heading)
            x[self.problem.layout["reach"]] = 0.0
            if not any(np.any(v) for v in multipliers.values()):  # a table throw as it stood has none
                multipliers = None
            if warm_start.release_tightening < 1.0 or share < 1.0:  # its neighbours usually need the same
                yield search.Start(x, "warm start", multipliers, warm_start.release_tightening,
                                   acceleration_share=share)
            yield search.Start(x, "warm start", multipliers)

    def finish(self, record: search.Record, solution: Solution, start: search.Start) -> Plan:
        """The checked :class:`Plan` of a solution (raises :class:`PlanCheckFailed`)."""
        target, request = record.target, record.request
        q_pre, q_post, lam, tau = self.problem.stroke_of(solution.x)
        push = self.problem.push_of(solution.x)
        limits = self.robot.limits
        if start.acceleration_share != 1.0:  # the ramps the problem was solved for
            limits = replace(limits, acceleration=limits.acceleration * start.acceleration_share)
        trajectory = ThrowTrajectory.build(q_pre, q_post, lam, tau, limits, release_acceleration=push / tau)
        checks = verify_plan(self.robot, trajectory, target, request, self.problem.settings,
                             release_jitter=record.jitter)
        q_rel, dq_rel = q_pre + lam * (q_post - q_pre), (q_post - q_pre) / tau
        release = Release(q=q_rel, dq=dq_rel, position=checks.release_position, velocity=checks.release_velocity,
                          time=trajectory.release_time, fraction=lam, throw_time=tau)
        now = time.perf_counter()
        report = SolverReport(solution.status, solution.iterations, record.starts, start.source == "warm start",
                              record.solve_time, now - record.started_at, start.source, tuple(record.failures))
        flight = float(self.problem.part(solution.x, "flight"))
        return Plan(target=readonly(target), release=release, flight_time=flight,
                    approach_angle=checks.approach_angle, requested_angle=request, landing=readonly(checks.landing),
                    trajectory=trajectory, robot=self.robot, stroke=self.stroke, checks=checks, solver=report,
                    solution=readonly(solution.x), multipliers={k: v.copy() for k, v in solution.multipliers.items()},
                    release_tightening=start.tightening, acceleration_share=start.acceleration_share)

    # -- what the robot can do ------------------------------------------------------------------
    def reach_at(self, heading: float, height: float, request: AngleRequest) -> Reach:
        """The reach problem at ``heading`` and ``height``, warm-started from the reach map's
        farthest corner around them (from the table's throws where the map has none); none
        (0 m) where the completed map has no throw at any corner around them."""
        if self.reach_map.is_complete and all(
                c.solution is None for c in self.reach_map.corners(height, request) or []):
            return Reach(0.0)
        return reach.solve(self, heading, height, request, warm=reach.nearest_corner(self, height, request))

    def max_reach(self, heading: float, height: float,
                  approach_angle: float | tuple[float, float] | None = -math.pi / 4) -> tuple[float, np.ndarray]:
        """The farthest horizontal distance [m] from the base axis the robot throws to at
        ``heading`` [rad] and ``height`` [m]: the reach problem solved from the reach map's
        nearest corner and from the release table's farthest throws, the farther of the two
        (a local optimum, so the distance of a throw that exists).

        Returns:
            ``(distance, x)``: the distance (0.0 if nothing was found) and the reach problem's
            solution vector (zeros if none).
        """
        heading = finite_number(heading, "heading", expected="a number in radians")
        height = finite_number(height, "height", expected="a number in metres")
        request = parse_approach_angle(approach_angle)
        found = max(self.reach_at(heading, height, request), reach.solve(self, heading, height, request),
                    key=lambda r: r.distance)
        return found.distance, (found.solution if found.solution is not None else np.zeros(self.problem.size))

    def approach_range(self, target: Any) -> tuple[float, float] | None:
        """The steepest and shallowest approach angles [rad] of the throws found to ``target``
        that pass every check: a throw at any angle pushed by IPOPT to either end (``None`` if
        none is found). A local search: angles outside the range may work too."""
        record = search.Record(search.ANY_ANGLE, check_target(target))
        search.angle_range(self, record)
        return record.angles


def get_planner(robot: str = "iiwa7", limits: str = "datasheet", stroke: str = "free", *,
                robust: bool = False) -> Planner:
    """The shared :class:`Planner` for a robot, limits profile and stroke (built once);
    ``robust``: its throws robust to the release instant (see :func:`plan`)."""
    check_stroke(stroke)
    for value, what in ((robot, "robot"), (limits, "limits")):
        if not isinstance(value, str):
            raise InvalidRequest(f"{what} must be a name (a string), got {value!r}")
    return _shared_planner(robot, limits, stroke, bool(robust))


_PLANNERS_LOCK = threading.Lock()


@functools.lru_cache(maxsize=32)
def _build_planner(robot: str, limits: str, stroke: str, robust: bool) -> Planner:
    return Planner(load_robot(robot, limits), stroke=stroke, robust=robust)


def _shared_planner(robot: str, limits: str, stroke: str, robust: bool) -> Planner:
    with _PLANNERS_LOCK:  # one planner per key, also when many threads ask at once
        return _build_planner(robot, limits, stroke, robust)


def plan(target: Any, approach_angle: float | tuple[float, float] | None = None, *, robot: str | Robot = "iiwa7",
         limits: str = "datasheet", stroke: str = "free", warm_start: Plan | None = None,
         budget: int | None = SEARCH_BUDGET, release_jitter: float = 0.0) -> Plan:
    """Plan a throw of the grasped ball to ``target``.

    Args:
        target: (3,) target point in the robot's base frame [m], z up.
        approach_angle: angle of the ball's velocity at the target [rad], negative when descending:
            a float (exact), a ``(low, high)`` pair (a bound, like the seed's "at most −45°":
            ``(-1.5, -0.785)``), or ``None`` (any descending angle; the planner chooses).
        robot: a shipped arm's name (``"iiwa7"``, the seed's arm and the default; ``"iiwa14"``,
            ``"panda"``, ``"ur5"``, ``"xarm7"``) or a :class:`Robot` (``Robot.from_urdf``), which
            carries its own limits (then ``limits`` stays at its default).
        limits: ``"datasheet"`` (the real limits) or ``"seed"`` (relaxed, NOT physical: for
            comparison with the seed's published table).
        stroke: ``"free"`` (every joint; default) or ``"seed"`` (the seed's A4/A6 stroke).
        warm_start: a previous plan of the same robot, typically for a neighbouring target.
        budget: IPOPT iterations the search may spend on the warm and the table's starts
            (default :data:`SEARCH_BUDGET`); ``None`` for no bound. A request they do not plan
            is then tried from the evidence a refusal would report (the farthest throw, throws
            at any angle), which has its own bounds.
        release_jitter: [s] the landing must stay within 2.5 cm when the ball leaves up to this
            early or late (an unknown gripper delay): the throw is planned so that the landing's
            first-order sensitivity to the release instant is zero (the path accelerates
            through the release; see :mod:`tossopt.planning.timing`) and checked over the
            window. 0 (default): a throw for the planned release instant only.

    Returns:
        A :class:`Plan` that passed every check: landing within 1 mm, approach angle within 0.1°
        of an exact request, all joint limits along the 1 ms-sampled trajectory, torques within
        the effort limits, no collision.

    Raises:
        InvalidRequest: malformed input (NaN, wrong shape, |angle| >= 90°, unknown names).
        InfeasibleThrow: no throw was found; it reports the farthest throw found at this heading
            and height and the approach angles found to work at this target.

    Thread safety: the planners are shared per (robot, limits, stroke) and safe to call from
    many threads at once (see :class:`Planner`).
    """
    robust = check_jitter(release_jitter) > 0
    if isinstance(robot, Robot):
        if limits != "datasheet":
            raise InvalidRequest("a Robot carries its own limits: load it with them (tossopt.load_robot(name, "
                                 "limits), Robot.from_urdf(..., limits=...)) instead of passing limits=")
        planner = _robot_planner(robot, stroke, robust)
    else:
        planner = get_planner(robot, limits, stroke, robust=robust)
    return planner.plan(target, approach_angle, warm_start=warm_start, budget=budget, release_jitter=release_jitter)


def _robot_planner(robot: Robot, stroke: str, robust: bool) -> Planner:
    """The planner of a :class:`Robot` given by object, built once per robot (a shipped one's is
    the shared planner)."""
    check_stroke(stroke)
    if shipped(robot):
        return get_planner(robot.name, robot.limits.name, stroke, robust=robust)
    with _PLANNERS_LOCK:
        return _build_robot_planner(robot, stroke, robust)


@functools.lru_cache(maxsize=16)
def _build_robot_planner(robot: Robot, stroke: str, robust: bool) -> Planner:
    return Planner(robot, stroke=stroke, robust=robust)
