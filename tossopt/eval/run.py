"""Plan and simulate targets: one target's throws (:func:`evaluate_target`), and a grid of them.

An evaluation is offline: tossopt searches without the interactive call's iteration budget
(``budget=None``), so that a refusal means no start converged, not that time ran out. tossopt's
plan is thrown once with its compensated release; the seed's method once per release threshold
of its launch-angle controller, and once more with a gripper taking commands at every step.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from ..errors import InvalidRequest, TossoptError, UnknownRobot
from .executors import check_executor, check_workers, run_pool
from .grids import check_targets
from .metrics import ThrowRecord

METHODS = ("tossopt", "seed", "both")
ENGINES = ("mujoco", "drake")
"""The simulators an evaluation throws in: MuJoCo, or Drake (tossopt's Drake cell for tossopt's plans,
the seed's own Drake cell, :mod:`tossopt.drake.seed_cell`, for the seed's)."""
SEED_THRESHOLDS_DEG = (-3.0, 0.0, 3.0, 6.0)
SEED_ROBOTS = ("iiwa7", "iiwa14")
"""The arms the seed's method throws with: its stroke (eq. 10–11, A4 and A6 swing) is the iiwa's."""
FAST_GRIPPER_PERIOD = 1e-3
"""Command period [s] of the extra seed row: its launch-angle release with the gripper taking
commands every step instead of at the seed's 20 Hz (which alone costs it ~30 ms of release timing)."""


def check_method(method: Any, allowed: tuple[str, ...]) -> None:
    """Raise :class:`InvalidRequest` unless ``method`` is one of ``allowed``."""
    if not isinstance(method, str) or method not in allowed:
        raise InvalidRequest(f"method must be one of {', '.join(repr(m) for m in allowed)}, got {method!r}")


def check_setup(robot: Any, limits: Any, approach: Any, method: str = "tossopt") -> None:
    """Names and approach request of a grid run, checked before any worker starts.

    ``method``: ``"tossopt"``, ``"seed"`` or ``"both"``; the seed's method throws only with the
    arms of :data:`SEED_ROBOTS` (its stroke is the iiwa's: on another arm every throw would fail).

    Raises:
        UnknownRobot: an unknown robot or limits profile.
        InvalidRequest: a malformed approach request, or the seed's method with another arm.
    """
    from ..robot import LIMIT_PROFILES, ROBOT_NAMES
    from ..validation import parse_approach_angle

    for value, names, what in ((robot, ROBOT_NAMES, "robot"), (limits, LIMIT_PROFILES, "limits profile")):
        if not isinstance(value, str) or value not in names:
            raise UnknownRobot(f"unknown {what} {value!r}: choose one of {', '.join(repr(n) for n in names)}")
    if method in ("seed", "both") and robot not in SEED_ROBOTS:
        raise InvalidRequest(f"the seed's method throws the iiwa's stroke (A4 and A6 swing): method={method!r} runs "
                             f"only with {' or '.join(f'robot={r!r}' for r in SEED_ROBOTS)}, not robot={robot!r}; "
                             f"use method='tossopt' for this arm")
    parse_approach_angle(approach)


def datasheet_speed_ratio(robot_name: str, dq: np.ndarray) -> float:
    """The largest joint speed of ``dq`` [rad/s] over the real arm's (datasheet) velocity limit."""
    from ..robot import load_robot

    return float(np.max(np.abs(dq) / load_robot(robot_name, "datasheet").limits.velocity))


def make_throw(method: str, target: np.ndarray, approach: float | tuple[float, float], robot: str,
               limits: str) -> Any:
    """Plan one target: a ``tossopt.Plan`` or a :class:`~tossopt.baselines.seed_sim.SeedThrow`.

    An evaluation is offline: tossopt searches without the interactive call's iteration budget
    (``budget=None``), so that a refusal means no start converged, not that time ran out.

    Raises:
        InfeasibleThrow: tossopt refuses the target (without the slower diagnosis).
        InvalidRequest: a method other than ``"tossopt"`` or ``"seed"``.
    """
    check_method(method, ("tossopt", "seed"))
    if method == "tossopt":
        from ..planning.planner import get_planner

        return get_planner(robot, limits).plan(target, approach, diagnose=False, budget=None)
    from ..baselines.seed import seed_plan
    from ..baselines.seed_sim import SeedThrow
    from ..robot import load_robot

    arm = load_robot(robot, limits)
    return SeedThrow.from_seed_plan(seed_plan(target, arm), arm)


def check_engine(engine: Any) -> None:
    """Raise :class:`InvalidRequest` unless ``engine`` is one of :data:`ENGINES`."""
    if not isinstance(engine, str) or engine not in ENGINES:
        raise InvalidRequest(f"engine must be one of {', '.join(repr(e) for e in ENGINES)}, got {engine!r}")


def seed_drake_record(record: ThrowRecord, result: Any) -> ThrowRecord:
    """``record`` with the measurements of a seed throw in the seed's Drake cell (a ``SeedDrakeResult``)."""
    record.sim_time = float(result.wall_time)
    record.landed, record.released = bool(result.landed), bool(result.released)
    record.xy_error, record.range_error = float(result.xy_error), float(result.range_error)
    record.angle_error_deg = math.degrees(result.angle_error)
    record.heading_error_deg = math.degrees(result.heading_error)
    record.release_time_error = float(result.decision_delay)
    return record


def simulate_throw(method: str, throw: Any, threshold_deg: float | None,
                   gripper_period: float | None = None, engine: str = "mujoco") -> Any:
    """Simulate a throw the way its method releases: compensated (tossopt) or launch angle (seed).

    With ``engine="drake"`` tossopt's plans are thrown in tossopt's Drake cell and the seed's in
    the seed's own (:func:`tossopt.drake.seed_throw.simulate_seed_drake`, a ``SeedDrakeResult``).

    Raises:
        InvalidRequest: a method other than ``"tossopt"`` or ``"seed"``, or an unknown engine.
    """
    from ..sim import simulate

    check_method(method, ("tossopt", "seed"))
    check_engine(engine)
    if method == "tossopt":
        return simulate(throw, engine=engine)
    if engine == "drake":
        from ..drake.seed_throw import simulate_seed_drake

        return simulate_seed_drake(throw, float(threshold_deg or 0.0))
    return simulate(throw, release="seed", threshold_deg=float(threshold_deg or 0.0), gripper_period=gripper_period)


def evaluate_target(job: tuple[Any, ...]) -> list[ThrowRecord]:
    """Plan and simulate one target: one record for tossopt, one per threshold for the seed.

    Args:
        job: ``(index, target, method, approach, robot, limits[, engine])``; ``method`` is
            ``"tossopt"`` or ``"seed"``; ``engine`` one of :data:`ENGINES` (default MuJoCo). In
            Drake the seed's throws are its own cell's, whose gripper has no 20 Hz command clock,
            so there is no extra row with a faster one.
    """
    index, target_t, method, approach, robot, limits = job[:6]
    engine = job[6] if len(job) > 6 else "mujoco"
    target = np.asarray(target_t, dtype=float)
    distance = math.hypot(target[0], target[1])
    variants: list[tuple[float | None, float | None]] = [(None, None)] if method == "tossopt" else [
        *((t, None) for t in SEED_THRESHOLDS_DEG), *([(0.0, FAST_GRIPPER_PERIOD)] if engine == "mujoco" else [])]
    start = time.perf_counter()
    try:
        throw = make_throw(method, target, approach, robot, limits)
    except TossoptError as exc:
        return [ThrowRecord(index, target.tolist(), distance, method, None, False, refusal=str(exc),
                            plan_time=time.perf_counter() - start)]
    plan_time = time.perf_counter() - start
    within = datasheet_speed_ratio(robot, throw.release.dq) <= 1.0 + 1e-6
    records = []
    for threshold, period in variants:
        record = ThrowRecord(index, target.tolist(), distance, method, threshold, True, gripper_period=period,
                             plan_time=plan_time, planned_approach_deg=math.degrees(throw.approach_angle),
                             within_datasheet=within)
        try:
            result = simulate_throw(method, throw, threshold, period, engine)
            records.append(seed_drake_record(record, result) if method == "seed" and engine == "drake"
                           else record.fill(result))
        except Exception as exc:  # noqa: BLE001 - one broken throw must not lose the grid; it is counted
            record.error = f"{type(exc).__name__}: {exc}"
            records.append(record)
    return records


def run_grid(targets: np.ndarray, method: str, approach: float | tuple[float, float], *, robot: str = "iiwa7",
             limits: str = "datasheet", workers: int = 2, progress: bool = True, executor: str = "local",
             address: str | None = None, engine: str = "mujoco") -> list[ThrowRecord]:
    """Plan and simulate every target with one method, on ``workers`` workers of ``executor``.

    ``engine``: the simulator, one of :data:`ENGINES` (:func:`simulate_throw`).

    ``executor``, ``address``: where the targets run (:func:`~tossopt.eval.executors.run_pool`):
    local processes (the default) or a Ray cluster; the records are the same.

    Returns:
        The records in target order (per target: one, or one per seed threshold).

    Raises:
        InvalidRequest: targets that are not (N, 3), an unknown method, names or executor, a
            malformed approach, or fewer than one worker.
        ExecutorUnavailable: ``executor="ray"`` without Ray installed, or no cluster at ``address``.
    """
    targets = check_targets(targets)
    check_method(method, ("tossopt", "seed"))
    check_setup(robot, limits, approach, method)
    check_engine(engine)
    workers = check_workers(workers, check_executor(executor, address), address)
    jobs = [(i, tuple(map(float, t)), method, approach, robot, limits, engine) for i, t in enumerate(targets)]
    return run_pool(evaluate_target, jobs, workers=workers, label=f"eval {method} ({engine})", progress=progress,
                    executor=executor, address=address)
