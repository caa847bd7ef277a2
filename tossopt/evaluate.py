"""Target grids, the seed's error metrics, and its Fig. 5 table, for tossopt and the seed's method.

``tossopt eval`` plans and simulates every target of a grid and reports the seed's figures:

* landing: the last moment the ball is above the target height (interpolated; see
  :func:`tossopt.simulate`); XY error: horizontal distance to the target; angle error:
  simulated approach angle minus the *planned* one; φ error: heading of the landing from the
  base minus the target's;
* RMS of each over all targets and over those within 3 m of the base (horizontally), one row
  per method, and for the seed's method one row per release threshold (−3°, 0°, +3°, +6°);
* how many targets were planned (tossopt refuses what its limits cannot reach, and says why),
  how many landed, the share that fell short, the release-state errors, and every joint
  position, speed or torque limit the simulated arm exceeded.

Grids: ``seed``, the 175 integer targets of the seed's Fig. 5 in [−5,−1]×[1,5]×[−3,3] m; and
``reach``, radii 0.8–3 m at 8 headings and heights −0.5/0/0.5 m at approach −45°, a grid the
real iiwa 7 can reach. Each has a ``small`` subset for CI. Targets run in a process pool; each
worker builds its own planner and scene.
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing
import os
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .errors import InvalidRequest, TossoptError, UnknownRobot

GRIDS = ("seed", "reach")
METHODS = ("tossopt", "seed", "both")
SEED_THRESHOLDS_DEG = (-3.0, 0.0, 3.0, 6.0)
FAST_GRIPPER_PERIOD = 1e-3
"""Command period [s] of the extra seed row: its launch-angle release with the gripper taking
commands every step instead of at the seed's 20 Hz (which alone costs it ~30 ms of release timing)."""
JSON_UNITS = ("SI: lengths and errors [m] (targets, distances, xy_error, range_error, release_position_error, "
              "near_distance), times [s], velocities [m/s], angles [rad]; a key ending in _deg is in degrees, _cm in "
              "centimetres, _mm in millimetres, _ms in milliseconds, _mm_s in mm/s, _s in seconds; a *_ratio or "
              "*_fraction is a share")
"""What the ``units`` entry of ``tossopt eval --json`` says."""
NEAR_DISTANCE = 3.0
"""Targets within this horizontal distance [m] of the base form the seed's "within 3 m" set."""
RECONTACT = 1.5e-3
"""A ball touching the robot this long [s] after leaving the fingers counts as a recontact."""
REACH_RADII = (0.8, 1.2, 1.6, 2.0, 2.4, 2.8, 3.0)
REACH_HEADINGS_DEG = tuple(range(0, 360, 45))
REACH_HEIGHTS = (-0.5, 0.0, 0.5)
REACH_APPROACH = math.radians(-45.0)
SEED_APPROACH = (math.radians(-89.0), math.radians(-45.0))
"""The seed's request: approach angle at most −45° (it bounded the angle, never targeted it)."""


# --- grids --------------------------------------------------------------------------------------


def seed_grid(small: bool = False) -> np.ndarray:
    """(N, 3) targets [m]: the seed's 175 integer points in [−5,−1]×[1,5]×[−3,3] (x, then y, then z).

    ``small`` gives 6 of them: 3 within 3 m and 3 beyond, at low, level and high heights.
    """
    full = np.array([(x, y, z) for x in range(-5, 0) for y in range(1, 6) for z in range(-3, 4)], dtype=float)
    if not small:
        return full
    return np.array([(-1, 1, 0), (-2, 2, -3), (-1, 2, 3), (-3, 3, 0), (-4, 2, -3), (-2, 4, 1)], dtype=float)


def reach_grid(small: bool = False) -> np.ndarray:
    """(N, 3) targets [m]: radii 0.8–3 m × 8 headings × heights −0.5/0/0.5 m (168 targets).

    ``small`` gives 6: radii 1.2 and 2.4 m, headings 45°, 180° and 270°, one height each.
    """
    if small:
        picks = [(1.2, 45, 0.0), (2.4, 45, -0.5), (1.2, 180, 0.5), (2.4, 180, 0.0), (1.2, 270, -0.5),
                 (2.4, 270, 0.5)]
    else:
        picks = [(r, h, z) for z in REACH_HEIGHTS for r in REACH_RADII for h in REACH_HEADINGS_DEG]
    return np.array([(r * math.cos(math.radians(h)), r * math.sin(math.radians(h)), z) for r, h, z in picks])


def grid_targets(grid: str, small: bool = False) -> tuple[np.ndarray, float | tuple[float, float]]:
    """The targets (N, 3) [m] of a named grid and the approach-angle request [rad] thrown at them."""
    if grid == "seed":
        return seed_grid(small), SEED_APPROACH
    if grid == "reach":
        return reach_grid(small), REACH_APPROACH
    raise InvalidRequest(f"grid must be one of {GRIDS}, got {grid!r}")


def check_targets(targets: Any) -> np.ndarray:
    """``targets`` as a read-only (N, 3) float array [m], N >= 1, or :class:`InvalidRequest`."""
    try:
        array = np.array(targets, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidRequest(f"targets must be an (N, 3) array of points [m], got {targets!r}") from exc
    if array.ndim != 2 or array.shape[1] != 3 or len(array) == 0:
        raise InvalidRequest(f"targets must be an (N, 3) array of points [m] with N >= 1, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise InvalidRequest("targets must be finite")
    array.setflags(write=False)
    return array


def max_workers() -> int:
    """The most worker processes a run may start: four per CPU here (each loads its own planner and scene)."""
    return 4 * (os.cpu_count() or 1)


def check_workers(workers: Any) -> int:
    """``workers`` as an int in ``[1, max_workers()]``, or :class:`InvalidRequest`."""
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
        raise InvalidRequest(f"workers must be a whole number of processes >= 1, got {workers!r}")
    if workers > max_workers():
        raise InvalidRequest(f"workers must be at most {max_workers()} (four per CPU here: each worker loads its own "
                             f"planner and scene), got {workers}")
    return int(workers)


def check_setup(robot: Any, limits: Any, approach: Any) -> None:
    """Names and approach request of a grid run, checked before any worker starts.

    Raises:
        UnknownRobot: an unknown robot or limits profile.
        InvalidRequest: a malformed approach request.
    """
    from .robot import LIMIT_PROFILES, ROBOT_NAMES
    from .validation import parse_approach_angle

    for value, names, what in ((robot, ROBOT_NAMES, "robot"), (limits, LIMIT_PROFILES, "limits profile")):
        if not isinstance(value, str) or value not in names:
            raise UnknownRobot(f"unknown {what} {value!r}: choose one of {', '.join(repr(n) for n in names)}")
    parse_approach_angle(approach)


def _check_method(method: Any, allowed: tuple[str, ...]) -> None:
    if not isinstance(method, str) or method not in allowed:
        raise InvalidRequest(f"method must be one of {', '.join(repr(m) for m in allowed)}, got {method!r}")


# --- one target ---------------------------------------------------------------------------------


@dataclass
class ThrowRecord:
    """One simulated throw (or one refused target), in SI units except where named ``_deg``.

    ``threshold_deg`` is the seed release controller's threshold (None for tossopt);
    ``gripper_period`` the gripper's command period [s] if not the release mode's default.
    ``refusal`` is the planner's message when it refused; ``error`` an unexpected exception text.
    ``release_slip_velocity``: ball velocity at separation minus the planned one at that instant
    (tracking and slip without timing) [m/s]. ``contact_after_separation``: how long the ball
    still touched the robot after it left the fingers [s]. ``within_datasheet``: the planned
    joint speeds are within the real iiwa's velocity limits.
    """

    index: int
    target: list[float]
    distance: float
    method: str
    threshold_deg: float | None
    planned: bool
    gripper_period: float | None = None
    refusal: str | None = None
    error: str | None = None
    plan_time: float = math.nan
    sim_time: float = math.nan
    landed: bool = False
    released: bool = False
    planned_approach_deg: float = math.nan
    xy_error: float = math.nan
    range_error: float = math.nan
    angle_error_deg: float = math.nan
    heading_error_deg: float = math.nan
    release_time_error: float = math.nan
    release_position_error: float = math.nan
    release_velocity_error: float = math.nan
    release_slip_velocity: float = math.nan
    contact_after_separation: float = math.nan
    tracking_error: float = math.nan
    violations: list[str] = field(default_factory=list)
    max_speed_ratio: float = math.nan
    max_torque_ratio: float = math.nan
    within_datasheet: bool | None = None

    def __repr__(self) -> str:
        release = "compensated" if self.threshold_deg is None else f"launch angle {self.threshold_deg:+g}°"
        if self.gripper_period is not None:
            release += f", gripper every {self.gripper_period * 1e3:g} ms"
        return f"ThrowRecord(#{self.index} {_target(self.target)} m, {self.method}, {release}: {self.summary()})"

    def summary(self) -> str:
        """The outcome in a few words: errors in cm and degrees, or why there are none."""
        if not self.planned:
            return f"refused: {(self.refusal or '').split('. ')[0]}"
        if self.error is not None:
            return f"error: {self.error}"
        if not self.landed:
            return f"no landing (released={self.released})"
        violations = f", limits exceeded: {', '.join(self.violations)}" if self.violations else ""
        return (f"xy {100 * self.xy_error:.2f} cm, angle {self.angle_error_deg:+.2f}°, "
                f"φ {self.heading_error_deg:+.3f}°{violations}")


def _target(values: list[float]) -> str:
    return "(" + ", ".join(f"{round(v, 2) + 0.0:.2f}" for v in values) + ")"


def _fill(record: ThrowRecord, result: Any) -> ThrowRecord:
    record.sim_time = float(result.wall_time)
    record.landed, record.released = bool(result.landed), bool(result.released)
    record.xy_error = float(result.xy_error)
    record.range_error = float(result.range_error)
    record.angle_error_deg = math.degrees(result.angle_error)
    record.heading_error_deg = math.degrees(result.heading_error)
    record.release_time_error = float(result.release_time_error)
    record.release_position_error = float(np.linalg.norm(result.release_position_error))
    record.release_velocity_error = float(np.linalg.norm(result.release_velocity_error))
    record.release_slip_velocity = float(np.linalg.norm(result.release_slip_velocity))
    record.contact_after_separation = float(result.free_flight_time - result.separation_time)
    record.tracking_error = float(result.tracking_error)
    record.violations = result.limit_violations()
    record.max_speed_ratio = float(np.max(result.max_speed_ratio))
    record.max_torque_ratio = float(np.max(result.max_torque_ratio))
    return record


def _datasheet_speed_ratio(robot_name: str, dq: np.ndarray) -> float:
    from .robot import load_robot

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
    _check_method(method, ("tossopt", "seed"))
    if method == "tossopt":
        from .planning.planner import get_planner

        return get_planner(robot, limits).plan(target, approach, diagnose=False, budget=None)
    from .baselines.seed import seed_plan
    from .baselines.seed_sim import SeedThrow
    from .robot import load_robot

    arm = load_robot(robot, limits)
    return SeedThrow.from_seed_plan(seed_plan(target, arm), arm)


def simulate_throw(method: str, throw: Any, threshold_deg: float | None,
                   gripper_period: float | None = None) -> Any:
    """Simulate a throw the way its method releases: compensated (tossopt) or launch angle (seed).

    Raises:
        InvalidRequest: a method other than ``"tossopt"`` or ``"seed"``.
    """
    from .sim import simulate

    _check_method(method, ("tossopt", "seed"))
    if method == "tossopt":
        return simulate(throw)
    return simulate(throw, release="seed", threshold_deg=float(threshold_deg or 0.0), gripper_period=gripper_period)


def evaluate_target(job: tuple[int, tuple[float, ...], str, Any, str, str]) -> list[ThrowRecord]:
    """Plan and simulate one target: one record for tossopt, one per threshold for the seed.

    Args:
        job: ``(index, target, method, approach, robot, limits)``; ``method`` is ``"tossopt"``
            or ``"seed"``.
    """
    index, target_t, method, approach, robot, limits = job
    target = np.asarray(target_t, dtype=float)
    distance = math.hypot(target[0], target[1])
    variants: list[tuple[float | None, float | None]] = [(None, None)] if method == "tossopt" else [
        *((t, None) for t in SEED_THRESHOLDS_DEG), (0.0, FAST_GRIPPER_PERIOD)]
    start = time.perf_counter()
    try:
        throw = make_throw(method, target, approach, robot, limits)
    except TossoptError as exc:
        return [ThrowRecord(index, target.tolist(), distance, method, None, False, refusal=str(exc),
                            plan_time=time.perf_counter() - start)]
    plan_time = time.perf_counter() - start
    within = _datasheet_speed_ratio(robot, throw.release.dq) <= 1.0 + 1e-6
    records = []
    for threshold, period in variants:
        record = ThrowRecord(index, target.tolist(), distance, method, threshold, True, gripper_period=period,
                             plan_time=plan_time, planned_approach_deg=math.degrees(throw.approach_angle),
                             within_datasheet=within)
        try:
            records.append(_fill(record, simulate_throw(method, throw, threshold, period)))
        except Exception as exc:  # noqa: BLE001 - one broken throw must not lose the grid; it is counted
            record.error = f"{type(exc).__name__}: {exc}"
            records.append(record)
    return records


# --- the whole grid ----------------------------------------------------------------------------


def _progress(done: int, total: int, started: float, label: str) -> None:
    width = 30
    filled = int(width * done / max(total, 1))
    elapsed = time.perf_counter() - started
    eta = f"{elapsed / done * (total - done):4.0f} s" if done else "   ? s"
    print(f"\r  {label} [{'#' * filled}{'.' * (width - filled)}] {done}/{total}  {elapsed:5.0f} s"
          f"  eta {eta}", end="", file=sys.stderr, flush=True)


def run_pool(function: Any, jobs: list[Any], *, workers: int = 2, label: str = "eval",
             progress: bool = True) -> list[Any]:
    """``function(job)`` (a list of records whose first has ``index``) over ``jobs`` in ``workers`` processes.

    Returns:
        The records, in job order.

    Raises:
        InvalidRequest: fewer than one worker.
    """
    workers = check_workers(workers)
    started = time.perf_counter()
    results: dict[int, list[Any]] = {}
    if progress:
        _progress(0, len(jobs), started, label)
    if workers <= 1:
        for job in jobs:
            results[job[0]] = function(job)
            if progress:
                _progress(len(results), len(jobs), started, label)
    else:
        # Spawned workers: each imports tossopt afresh and builds its own planner and scene.
        with multiprocessing.get_context("spawn").Pool(min(workers, len(jobs))) as pool:
            for records in pool.imap_unordered(function, jobs):
                results[records[0].index] = records
                if progress:
                    _progress(len(results), len(jobs), started, label)
    if progress:
        print(file=sys.stderr)
    return [r for i in sorted(results) for r in results[i]]


def run_grid(targets: np.ndarray, method: str, approach: float | tuple[float, float], *, robot: str = "iiwa7",
             limits: str = "datasheet", workers: int = 2, progress: bool = True) -> list[ThrowRecord]:
    """Plan and simulate every target with one method, in a pool of ``workers`` processes.

    Returns:
        The records in target order (per target: one, or one per seed threshold).

    Raises:
        InvalidRequest: targets that are not (N, 3), an unknown method or names, a malformed
            approach, or fewer than one worker.
    """
    targets = check_targets(targets)
    _check_method(method, ("tossopt", "seed"))
    check_setup(robot, limits, approach)
    workers = check_workers(workers)
    jobs = [(i, tuple(map(float, t)), method, approach, robot, limits) for i, t in enumerate(targets)]
    return run_pool(evaluate_target, jobs, workers=workers, label=f"eval {method}", progress=progress)


# --- the table ---------------------------------------------------------------------------------


def _mean(values: list[float]) -> float:
    """The mean of the finite values (NaN, quietly, when there are none)."""
    finite = [v for v in values if math.isfinite(v)]
    return float(np.mean(finite)) if finite else math.nan


def _rms(values: list[float]) -> float:
    return float(np.sqrt(np.mean(np.square(values)))) if values else math.nan


@dataclass(frozen=True)
class Row:
    """One line of the Fig. 5 table: errors in cm and degrees over the landed throws."""

    method: str
    release: str
    targets: int
    planned: int
    landed: int
    near_targets: int
    near_landed: int
    rms_xy_cm: float
    rms_angle_deg: float
    rms_phi_deg: float
    near_rms_xy_cm: float
    near_rms_angle_deg: float
    near_rms_phi_deg: float
    worst_xy_cm: float
    worst_angle_deg: float
    short_fraction: float
    mean_release_dt_ms: float
    mean_release_dp_mm: float
    mean_release_dv_mm_s: float
    recontacts: int
    throws_with_violations: int
    within_datasheet: int
    errors: int
    mean_plan_time_s: float
    mean_sim_time_s: float

    def __repr__(self) -> str:
        return (f"Row({self.method}, {self.release}: {self.planned}/{self.targets} planned, {self.landed} landed, "
                f"RMS XY {_f(self.rms_xy_cm, 2)} cm, RMS angle {_f(self.rms_angle_deg, 2)}°, "
                f"RMS φ {_f(self.rms_phi_deg, 3)}°)")


def summarize(records: list[ThrowRecord]) -> list[Row]:
    """The table's rows: one per method and (for the seed's method) release threshold."""
    keys = list(dict.fromkeys((r.method, r.threshold_deg, r.gripper_period) for r in records if r.planned))
    methods = list(dict.fromkeys(r.method for r in records))
    rows = []
    for method in methods:
        mine = [r for r in records if r.method == method]
        targets = {r.index: r for r in mine}
        near = {i for i, r in targets.items() if r.distance <= NEAR_DISTANCE + 1e-9}
        for m, threshold, period in keys or [(method, None, None)]:
            if m != method:
                continue
            throws = [r for r in mine if r.planned and r.threshold_deg == threshold and r.gripper_period == period]
            landed = [r for r in throws if r.landed]
            near_landed = [r for r in landed if r.index in near]
            release = "compensated" if threshold is None else f"launch angle {threshold:+g}°"
            if period is not None:
                release += f", gripper commands every {period * 1e3:g} ms"
            rows.append(Row(
                method=method, release=release, targets=len(targets), planned=len(throws), landed=len(landed),
                near_targets=len(near), near_landed=len(near_landed),
                rms_xy_cm=100 * _rms([r.xy_error for r in landed]),
                rms_angle_deg=_rms([r.angle_error_deg for r in landed]),
                rms_phi_deg=_rms([r.heading_error_deg for r in landed]),
                near_rms_xy_cm=100 * _rms([r.xy_error for r in near_landed]),
                near_rms_angle_deg=_rms([r.angle_error_deg for r in near_landed]),
                near_rms_phi_deg=_rms([r.heading_error_deg for r in near_landed]),
                worst_xy_cm=100 * max((r.xy_error for r in landed), default=math.nan),
                worst_angle_deg=max((abs(r.angle_error_deg) for r in landed), default=math.nan),
                short_fraction=float(np.mean([r.range_error < 0 for r in landed])) if landed else math.nan,
                mean_release_dt_ms=1e3 * float(np.mean([abs(r.release_time_error) for r in landed]))
                if landed else math.nan,
                mean_release_dp_mm=1e3 * float(np.mean([r.release_position_error for r in landed]))
                if landed else math.nan,
                mean_release_dv_mm_s=1e3 * float(np.mean([r.release_velocity_error for r in landed]))
                if landed else math.nan,
                recontacts=sum(r.contact_after_separation > RECONTACT for r in landed),
                throws_with_violations=sum(bool(r.violations) for r in throws),
                within_datasheet=sum(bool(r.within_datasheet) for r in throws),
                errors=sum(r.error is not None for r in throws),
                mean_plan_time_s=float(np.mean([r.plan_time for r in targets.values()])) if targets else math.nan,
                mean_sim_time_s=_mean([r.sim_time for r in throws]),
            ))
    return rows


def _f(value: float, digits: int) -> str:
    return "—" if not math.isfinite(value) else f"{value:.{digits}f}"


def markdown_table(rows: list[Row]) -> str:
    """The Fig. 5 table in Markdown (XY in cm, angles in degrees; "≤ 3 m" = within 3 m of the base)."""
    head = ("| method | release | planned | landed | RMS XY [cm] | RMS angle [°] | RMS φ [°] "
            "| ≤ 3 m: RMS XY [cm] | RMS angle [°] | RMS φ [°] | worst XY [cm] | short | release Δt [ms] "
            "| release Δp [mm] | release Δv [mm/s] | recontact | limit/torque violations | within real iiwa speeds |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        lines.append(
            f"| {r.method} | {r.release} | {r.planned}/{r.targets} | {r.landed} | {_f(r.rms_xy_cm, 2)} "
            f"| {_f(r.rms_angle_deg, 2)} | {_f(r.rms_phi_deg, 3)} | {_f(r.near_rms_xy_cm, 2)} "
            f"| {_f(r.near_rms_angle_deg, 2)} | {_f(r.near_rms_phi_deg, 3)} | {_f(r.worst_xy_cm, 1)} "
            f"| {_f(100 * r.short_fraction, 0)}% | {_f(r.mean_release_dt_ms, 1)} | {_f(r.mean_release_dp_mm, 1)} "
            f"| {_f(r.mean_release_dv_mm_s, 0)} | {r.recontacts} | {r.throws_with_violations} "
            f"| {r.within_datasheet}/{r.planned} |"
        )
    return "\n".join(lines)


# --- the command -------------------------------------------------------------------------------


def _jsonable(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    return value


def report(records: list[ThrowRecord], *, grid: str, robot: str, limits: str, small: bool,
           approach: float | tuple[float, float], timings: dict[str, float], workers: int) -> dict[str, Any]:
    """Everything ``tossopt eval`` writes as JSON: settings, the table's rows, every throw."""
    refused = [r for r in records if not r.planned]
    return _jsonable({
        "grid": grid, "robot": robot, "limits": limits, "small": small, "workers": workers,
        "approach_deg": np.degrees(approach).tolist(), "approach_text": _approach_text(approach),
        "near_distance": NEAR_DISTANCE, "units": JSON_UNITS,
        "wall_time_s": timings, "rows": [asdict(r) for r in summarize(records)],
        "refused": [{"target": r.target, "method": r.method, "reason": r.refusal} for r in refused],
        "throws": [asdict(r) for r in records],
    })


def markdown_report(data: dict[str, Any], rows: list[Row]) -> str:
    """The Markdown file: what was run, the table, and the refused targets."""
    times = ", ".join(f"{m} {t:.0f} s" for m, t in data["wall_time_s"].items())
    lines = [
        f"# tossopt eval: {data['grid']} grid{' (small)' if data['small'] else ''}, {data['robot']}, "
        f"{data['limits']} limits",
        "",
        f"Approach request {data.get('approach_text', data['approach_deg'])}; errors over the throws that landed; "
        f"\"≤ 3 m\": targets "
        f"within {data['near_distance']:g} m of the base; \"short\": share of landed throws that fell short; "
        f"release Δt, Δp, Δv: mean magnitudes of the ball state at separation minus the plan's release; "
        f"\"recontact\": landed throws whose ball touched the robot more than {1e3 * RECONTACT:g} ms after "
        f"leaving the fingers. Wall time on "
        f"{data['workers']} worker(s): {times}.",
        "",
        markdown_table(rows),
    ]
    if data["refused"]:
        lines += ["", f"Refused by the planner: {len(data['refused'])} targets."]
        lines += [f"- {tuple(r['target'])} ({r['method']}): {r['reason']}" for r in data["refused"]]
    return "\n".join(lines) + "\n"


def _figures(png: str, records: list[ThrowRecord], targets: np.ndarray, approach: Any, robot: str,
             limits: str) -> list[str]:
    from .viz.figures import error_map, joint_trajectories

    path = Path(png)
    written: list[str] = []
    for method in dict.fromkeys(r.method for r in records):
        mine = [r for r in records if r.method == method and r.threshold_deg in (None, 0.0)
                and r.gripper_period is None]
        errors = np.full(len(targets), math.nan)
        for r in mine:
            errors[r.index] = r.xy_error if r.landed else math.nan
        first = not written
        out = path if first else path.with_name(f"{path.stem}_{method}{path.suffix}")
        release = "compensated release" if method == "tossopt" else "launch-angle release 0°"
        error_map(targets, errors, path=out, failed=[not r.planned for r in sorted(
            {r.index: r for r in mine}.values(), key=lambda r: r.index)],
            title=f"XY error, {method} ({release}), {limits} limits")
        written.append(str(out))
        landed = sorted((r for r in mine if r.landed), key=lambda r: r.xy_error)
        if landed:  # the median throw, simulated again here for its full time series
            pick = landed[len(landed) // 2]
            throw = make_throw(method, np.array(pick.target), approach, robot, limits)
            result = simulate_throw(method, throw, pick.threshold_deg)
            joints = path.with_name(f"{path.stem}{'' if first else '_' + method}_joints{path.suffix}")
            joint_trajectories(result, plan=throw, path=joints)
            written.append(str(joints))
    return written


def _approach_text(approach: float | tuple[float, float]) -> str:
    if isinstance(approach, tuple):
        return f"{math.degrees(approach[0]):.1f}° to {math.degrees(approach[1]):.1f}°"
    return f"{math.degrees(approach):.1f}°"


def _outputs(args: argparse.Namespace) -> dict[str, Path | None]:
    """The ``json``, ``markdown`` and ``png`` paths of ``args``, checked before any work."""
    from .viz.output import writable_file

    paths: dict[str, Path | None] = {}
    for name, suffix in (("json", None), ("markdown", None), ("png", ".png")):
        value = getattr(args, name, None)
        paths[name] = None if value is None else writable_file(value, f"--{name}", suffix=suffix)
    return paths


def main(args: argparse.Namespace) -> int:
    """``tossopt eval``: evaluate a grid in simulation, print the table and write the outputs.

    Args:
        args: ``grid`` (``"seed"``/``"reach"``), ``robot``, ``limits``, ``method``
            (``"tossopt"``, ``"seed"`` or ``"both"``), ``json``, ``markdown``, ``png`` (paths or
            None), ``small`` (bool), ``workers`` (int); optionally ``perturb``, ``closed_loop``,
            ``perturb_seed`` (see :func:`perturbed_main`).

    Returns:
        0.

    Raises:
        InvalidRequest: an unknown grid, method, robot or scenario, fewer than one worker, or an
            output path that cannot be written (all checked before the first target is planned).
    """
    _check_method(args.method, METHODS)
    workers = check_workers(args.workers)
    targets, approach = grid_targets(args.grid, bool(args.small))
    check_setup(args.robot, args.limits, approach)
    outputs = _outputs(args)
    progress = sys.stderr.isatty()
    if getattr(args, "perturb", None) is not None:
        return perturbed_main(args, targets, approach)
    if getattr(args, "closed_loop", False):
        raise InvalidRequest("--closed-loop corrects perturbed throws: give --perturb too")
    methods = ("tossopt", "seed") if args.method == "both" else (args.method,)
    records: list[ThrowRecord] = []
    timings: dict[str, float] = {}
    for method in methods:
        started = time.perf_counter()
        records += run_grid(targets, method, approach, robot=args.robot, limits=args.limits, workers=workers,
                            progress=progress)
        timings[method] = time.perf_counter() - started
    data = report(records, grid=args.grid, robot=args.robot, limits=args.limits, small=bool(args.small),
                  approach=approach, timings=timings, workers=workers)
    rows = summarize(records)
    text = markdown_report(data, rows)
    print(text)
    if outputs["json"] is not None:
        outputs["json"].write_text(json.dumps(data, indent=1))
        print(f"wrote {outputs['json']}", file=sys.stderr)
    if outputs["markdown"] is not None:
        outputs["markdown"].write_text(text)
        print(f"wrote {outputs['markdown']}", file=sys.stderr)
    if outputs["png"] is not None:
        for written in _figures(str(outputs["png"]), records, targets, approach, args.robot, args.limits):
            print(f"wrote {written}", file=sys.stderr)
    return 0


def perturbed_main(args: argparse.Namespace, targets: np.ndarray, approach: Any) -> int:
    """``tossopt eval --perturb``: the grid under perturbations (:mod:`tossopt.robustness`).

    ``args.perturb``: a scenario of :data:`tossopt.robustness.SCENARIOS` or ``"all"``;
    ``args.closed_loop``: also the once-corrected throw; ``args.perturb_seed``: the seed.
    tossopt's plans only; the seed's launch-angle release runs on them beside the compensated one.
    ``args.png``: the RMS error per scenario and controller as bars.

    Raises:
        InvalidRequest: an unknown scenario, ``--method`` other than tossopt, a negative seed, or
            an output path that cannot be written.
    """
    from .robustness import SCENARIOS, robustness_table, run_robustness, summarize_robustness

    if args.perturb not in (*SCENARIOS, "all"):
        raise InvalidRequest(f"--perturb must be one of {', '.join(repr(s) for s in SCENARIOS)} or 'all', "
                             f"got {args.perturb!r}")
    if args.method != "tossopt":
        raise InvalidRequest(f"--perturb runs tossopt's plans (with its and the seed's release), "
                             f"not --method {args.method}")
    outputs = _outputs(args)
    workers = check_workers(args.workers)
    scenarios = SCENARIOS if args.perturb == "all" else (args.perturb,)
    started = time.perf_counter()
    records = run_robustness(targets, approach, tuple(scenarios), robot=args.robot, limits=args.limits,
                             closed_loop=bool(args.closed_loop), seed=getattr(args, "perturb_seed", 0),
                             workers=workers, progress=sys.stderr.isatty())
    rows = summarize_robustness(records)
    closed = ("; \"closed loop\": compensated, re-planned once for the target minus the first throw's miss"
              if args.closed_loop else "")
    text = (f"# tossopt eval: {args.grid} grid{' (small)' if args.small else ''} under perturbations, "
            f"{args.robot}, {args.limits} limits\n\nApproach request {_approach_text(approach)}; XY error to the "
            f"target over the landed throws; \"seed\": the seed's launch-angle release (0°, 20 Hz gripper) on the "
            f"same plans{closed}. Wall time {time.perf_counter() - started:.0f} s on {workers} worker(s).\n\n"
            f"{robustness_table(rows)}\n")
    print(text)
    if outputs["json"] is not None:
        data = {"grid": args.grid, "robot": args.robot, "limits": args.limits, "small": bool(args.small),
                "scenarios": list(scenarios), "closed_loop": bool(args.closed_loop), "units": JSON_UNITS,
                "rows": [asdict(r) for r in rows], "throws": [asdict(r) for r in records]}
        outputs["json"].write_text(json.dumps(_jsonable(data), indent=1))
        print(f"wrote {outputs['json']}", file=sys.stderr)
    if outputs["markdown"] is not None:
        outputs["markdown"].write_text(text)
        print(f"wrote {outputs['markdown']}", file=sys.stderr)
    if outputs["png"] is not None:
        from .viz.figures import robustness_bars

        robustness_bars(rows, path=outputs["png"], title=f"Landing error under perturbations, {args.grid} grid, "
                                                          f"{args.limits} limits")
        print(f"wrote {outputs['png']}", file=sys.stderr)
    return 0
