"""The seed's error metrics: one record per simulated throw, and the Fig. 5 table's rows over a grid.

* landing: the last moment the ball is above the target height (interpolated; see
  :func:`tossopt.simulate`); XY error: horizontal distance to the target; angle error:
  simulated approach angle minus the *planned* one; φ error: heading of the landing from the
  base minus the target's;
* RMS of each over all targets and over those within 3 m of the base (horizontally), one row
  per method, and for the seed's method one row per release threshold (−3°, 0°, +3°, +6°);
* how many targets were planned (tossopt refuses what its limits cannot reach, and says why),
  how many landed, the share that fell short, the release-state errors, and every joint
  position, speed or torque limit the simulated arm exceeded.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

NEAR_DISTANCE = 3.0
"""Targets within this horizontal distance [m] of the base form the seed's "within 3 m" set."""
RECONTACT = 1.5e-3
"""A ball touching the robot this long [s] after leaving the fingers counts as a recontact."""


def point_text(values: list[float]) -> str:
    """``(x, y, z)`` to the centimetre, never ``-0.00`` (a rounded negative zero reads as a sign)."""
    return "(" + ", ".join(f"{round(v, 2) + 0.0:.2f}" for v in values) + ")"


def number_text(value: float, digits: int) -> str:
    """``value`` with ``digits`` decimals, or ``—`` for NaN (nothing to show)."""
    return "—" if not math.isfinite(value) else f"{value:.{digits}f}"


@dataclass
class ThrowRecord:
    """One simulated throw (or one refused target), in SI units except where named ``_deg``.

    ``threshold_deg`` is the seed release controller's threshold (None for tossopt);
    ``gripper_period`` the gripper's command period [s] if not the release mode's default.
    ``refusal`` is the planner's message when it refused; ``error`` an unexpected exception text.
    ``release_slip_velocity``: ball velocity at separation minus the planned one at that instant
    (tracking and slip without timing) [m/s]. ``contact_after_separation``: how long the ball
    still touched the robot after it left the fingers [s]. ``within_datasheet``: the planned
    joint speeds are within the arm's datasheet velocity limits.
    ``max_torque_ratio``: the largest applied torque over its limit (under datasheet limits the
    simulated motors clip at the limit, so at most 1); ``max_commanded_torque_ratio``: the
    controller's torque before clipping over the limit (above 1: the motor saturated).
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
    max_commanded_torque_ratio: float = math.nan
    within_datasheet: bool | None = None

    def __repr__(self) -> str:
        release = "compensated" if self.threshold_deg is None else f"launch angle {self.threshold_deg:+g}°"
        if self.gripper_period is not None:
            release += f", gripper every {self.gripper_period * 1e3:g} ms"
        return f"ThrowRecord(#{self.index} {point_text(self.target)} m, {self.method}, {release}: {self.summary()})"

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

    def fill(self, result: Any) -> ThrowRecord:
        """This record with the measurements of a :class:`~tossopt.sim.SimResult` filled in."""
        self.sim_time = float(result.wall_time)
        self.landed, self.released = bool(result.landed), bool(result.released)
        self.xy_error = float(result.xy_error)
        self.range_error = float(result.range_error)
        self.angle_error_deg = math.degrees(result.angle_error)
        self.heading_error_deg = math.degrees(result.heading_error)
        self.release_time_error = float(result.release_time_error)
        self.release_position_error = float(np.linalg.norm(result.release_position_error))
        self.release_velocity_error = float(np.linalg.norm(result.release_velocity_error))
        self.release_slip_velocity = float(np.linalg.norm(result.release_slip_velocity))
        self.contact_after_separation = float(result.free_flight_time - result.separation_time)
        self.tracking_error = float(result.tracking_error)
        self.violations = result.limit_violations()
        self.max_speed_ratio = float(np.max(result.max_speed_ratio))
        self.max_torque_ratio = float(np.max(result.max_torque_ratio))
        self.max_commanded_torque_ratio = float(np.max(np.max(np.abs(result.commanded_torques), axis=0)
                                                       / result.limits.effort))
        return self


def finite_mean(values: list[float]) -> float:
    """The mean of the finite values (NaN, quietly, when there are none)."""
    finite = [v for v in values if math.isfinite(v)]
    return float(np.mean(finite)) if finite else math.nan


def rms(values: list[float]) -> float:
    """The root mean square of ``values`` (NaN when there are none)."""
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
                f"RMS XY {number_text(self.rms_xy_cm, 2)} cm, RMS angle {number_text(self.rms_angle_deg, 2)}°, "
                f"RMS φ {number_text(self.rms_phi_deg, 3)}°)")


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
                rms_xy_cm=100 * rms([r.xy_error for r in landed]),
                rms_angle_deg=rms([r.angle_error_deg for r in landed]),
                rms_phi_deg=rms([r.heading_error_deg for r in landed]),
                near_rms_xy_cm=100 * rms([r.xy_error for r in near_landed]),
                near_rms_angle_deg=rms([r.angle_error_deg for r in near_landed]),
                near_rms_phi_deg=rms([r.heading_error_deg for r in near_landed]),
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
                mean_sim_time_s=finite_mean([r.sim_time for r in throws]),
            ))
    return rows
