"""Checks of user input at the public edge; each failure is an :class:`InvalidRequest`."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import InvalidRequest

MIN_TARGET_DISTANCE = 0.3
"""Closest horizontal distance [m] of a target from the base axis: nearer is next to the arm's
base, where a ball would land on it."""
MAX_TARGET_HEIGHT = 20.0
"""Largest |z| [m] of a target: anything beyond is no throwing task for an arm on a table."""
MAX_TARGET_DISTANCE = 100.0
_STEEPEST = math.radians(-89.0)


@dataclass(frozen=True)
class AngleRequest:
    """An approach-angle request as bounds ``low <= angle <= high`` [rad]; exact when equal."""

    low: float
    high: float

    @property
    def exact(self) -> bool:
        return self.low == self.high

    @property
    def bounds(self) -> tuple[float, float]:
        return (self.low, self.high)

    @property
    def tan_low(self) -> float:
        return math.tan(self.low)

    @property
    def tan_high(self) -> float:
        return math.tan(self.high)

    @property
    def typical(self) -> float:
        """One angle [rad] that stands for the request: the exact angle, or −45° brought into the range."""
        return self.low if self.exact else min(max(-math.pi / 4, self.low), self.high)

    def describe(self) -> str:
        if self.exact:
            return f"{math.degrees(self.low):.1f}°"
        return f"between {math.degrees(self.low):.1f}° and {math.degrees(self.high):.1f}°"

    def as_argument(self) -> float | tuple[float, float]:
        return self.low if self.exact else (self.low, self.high)


def _shown(value: Any) -> str:
    """A short rendering of a user's value for a message (no 300-digit numbers)."""
    if isinstance(value, (int, float, np.floating, np.integer)) and not isinstance(value, bool):
        try:
            return f"{float(value):.6g}"
        except OverflowError:
            return f"{str(value)[:12]}... ({len(str(value))} digits)"
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def finite_number(value: Any, what: str, *, expected: str = "a number") -> float:
    """``value`` as a float; :class:`InvalidRequest` naming ``what`` if it is not a real number
    (``expected`` says what was asked for) or not finite. A 0-d NumPy array counts as its number."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise InvalidRequest(f"{what} must be {expected}, got {_shown(value)} ({type(value).__name__})")
    try:
        number = float(value)
    except OverflowError:
        raise InvalidRequest(f"{what} must be finite, got {_shown(value)}") from None
    if not math.isfinite(number):
        raise InvalidRequest(f"{what} must be finite, got {number}")
    return number


def _angle(value: Any, what: str) -> float:
    angle = finite_number(value, what, expected="a number in radians")
    if abs(angle) >= math.pi / 2:
        raise InvalidRequest(
            f"{what} = {angle:.4f} rad ({math.degrees(angle):.1f}°) is not a throw: |angle| must be "
            f"below 90° (pi/2 rad). Angles are in radians: use np.radians(-45) for -45°."
        )
    return angle


def parse_approach_angle(value: Any) -> AngleRequest:
    """Turn the ``approach_angle`` argument (float, ``(low, high)`` or ``None``) into bounds.

    The ball must be descending at the target (the landing is the downward crossing of its height),
    so angles are negative; ``None`` means any angle from −89° to 0°.
    """
    if value is None:
        return AngleRequest(_STEEPEST, 0.0)
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, (tuple, list, np.ndarray)):
        if len(value) != 2:
            raise InvalidRequest(f"an approach-angle range must be (low, high) in radians, got {value!r}")
        low, high = _angle(value[0], "approach_angle low"), _angle(value[1], "approach_angle high")
        if low > high:
            raise InvalidRequest(f"approach_angle range ({low:.4f}, {high:.4f}) rad has low > high")
        if high > 0:
            raise InvalidRequest(
                f"approach_angle high = {math.degrees(high):.1f}° is ascending; the ball lands descending, "
                "so the range must lie at or below 0"
            )
        if high < _STEEPEST:
            raise InvalidRequest(
                f"approach_angle range ({math.degrees(low):.1f}°, {math.degrees(high):.1f}°) lies below "
                f"{math.degrees(_STEEPEST):.0f}°, the steepest approach planned: give a range that reaches above it"
            )
        return AngleRequest(max(low, _STEEPEST), high)
    angle = _angle(value, "approach_angle")
    if angle >= 0:
        how = "is horizontal" if angle == 0 else "would arrive rising"
        raise InvalidRequest(
            f"approach_angle = {math.degrees(angle):.1f}° {how}; the ball lands descending, "
            "so give a negative angle (e.g. np.radians(-45)), a (low, high) range, or None"
        )
    return AngleRequest(angle, angle)


def check_target(target: Any) -> np.ndarray:
    """A validated (3,) target [m]."""
    values = target.tolist() if isinstance(target, np.ndarray) and target.dtype.kind in "biufc" else target
    try:
        items = list(values)
    except TypeError:
        raise InvalidRequest(f"target must be three numbers (x, y, z) in metres, got {_shown(target)}") from None
    if len(items) != 3:
        raise InvalidRequest(f"target must be three numbers (x, y, z) in metres, got {len(items)} values")
    arr = np.array([finite_number(v, f"target {axis}", expected="a number in metres")
                    for v, axis in zip(items, "xyz")])
    if arr.shape != (3,):
        raise InvalidRequest(f"target must have shape (3,) (x, y, z in metres), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidRequest(f"target must be finite, got {tuple(arr.tolist())}")
    distance = math.hypot(arr[0], arr[1])
    if distance < MIN_TARGET_DISTANCE:
        raise InvalidRequest(
            f"target ({arr[0]:.3f}, {arr[1]:.3f}, {arr[2]:.3f}) is {distance:.2f} m from the base axis: "
            f"targets must be at least {MIN_TARGET_DISTANCE} m away horizontally (nearer, the ball lands on "
            "the arm's base)"
        )
    if distance > MAX_TARGET_DISTANCE:
        raise InvalidRequest(f"target is {distance:.1f} m away: at most {MAX_TARGET_DISTANCE} m is accepted")
    if abs(arr[2]) > MAX_TARGET_HEIGHT:
        raise InvalidRequest(
            f"target height {arr[2]:.2f} m is outside ±{MAX_TARGET_HEIGHT} m of the robot base"
        )
    arr.setflags(write=False)
    return arr


def check_stroke(stroke: Any) -> None:
    if stroke not in ("free", "seed"):
        raise InvalidRequest(f"unknown stroke {stroke!r}: choose 'free' (every joint) or 'seed'")


def check_budget(budget: Any) -> int | None:
    """A planner's iteration budget: ``None`` (no bound) or a whole number of at least 1."""
    if budget is None:
        return None
    if isinstance(budget, bool) or not isinstance(budget, (int, np.integer)) or budget < 1:
        raise InvalidRequest(f"budget must be a whole number of solver iterations >= 1, or None for no bound; "
                             f"got {budget!r}")
    return int(budget)


MAX_JITTER = 0.1
"""Largest release jitter [s] a plan may be asked to bear."""


def check_jitter(jitter: Any) -> float:
    """A release jitter [s]: a finite number in ``[0, MAX_JITTER]``."""
    value = finite_number(jitter, "release_jitter", expected="a time in seconds")
    if not 0.0 <= value <= MAX_JITTER:
        raise InvalidRequest(f"release_jitter must lie in [0, {MAX_JITTER}] s, got {value!r}")
    return value
