"""What :func:`tossopt.sim.simulate` takes: a plan-like object and its settings, checked at once.

:func:`check_settings` checks every setting before anything is built or stepped, in one place,
and says what is allowed; the simulation itself reads the checked :class:`SimSettings`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from ..errors import InvalidRequest
from ..robot import Robot
from ..validation import finite_number
from .control import ArmGains
from .gripper import GripperSettings
from .perturb import Perturbation
from .scene import SceneOptions

RELEASE_MODES = ("compensated", "seed")
MAX_DT = 0.01
"""Largest physics step [s] (the scene's contacts are stiff; the seed used 1 ms)."""
MIN_RELEASE_DT = 1e-6
"""Smallest step [s] in the release window."""
MAX_SETTLE = 10.0
"""Longest grip-and-hold time before the throw [s]."""
MAX_HOLD = 10.0
"""Longest ``hold`` and ``max_hold`` after the motion [s]."""
MAX_WINDOW = 0.1
"""Longest part of the release window either side of the open command [s]."""
MAX_GRIPPER_PERIOD = 1.0
"""Slowest gripper command clock [s]."""
MAX_THRESHOLD_DEG = 45.0
"""Largest |threshold| of the seed's launch-angle controller [deg] (the seed tried −3° to +6°)."""
MAX_STEPS = 200_000
"""Most physics steps one simulation may take (about 300 MB of records and minutes of time)."""


class TrajectoryLike(Protocol):
    """What :func:`simulate` needs of a trajectory (``ThrowTrajectory`` has it)."""

    @property
    def duration(self) -> float: ...

    @property
    def release_time(self) -> float: ...

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...

    def sample(self, times: np.ndarray) -> tuple[np.ndarray, ...]: ...


class PlanLike(Protocol):
    """What :func:`simulate` needs of a plan (``tossopt.Plan`` has it)."""

    target: np.ndarray
    approach_angle: float
    release: Any  # .position (3,), .velocity (3,), .time [s]
    trajectory: Any  # a TrajectoryLike
    robot: Robot


@dataclass(frozen=True)
class SimSettings:
    """The checked settings of one simulation (made by :func:`check_settings`; each as in :func:`simulate`).

    ``release_dt`` is the step in the release window [s] (``dt`` if none was asked for) and
    ``perturbation`` is never None (``Perturbation()`` for none).
    """

    release: str
    threshold_deg: float
    dt: float
    settle: float
    hold: float
    max_hold: float
    gains: ArmGains | None
    scene_options: SceneOptions | None
    gripper_period: float | None
    gripper_settings: GripperSettings | None
    opening_delay_s: float | None
    release_dt: float
    release_window: tuple[float, float]
    perturbation: Perturbation


_ARGUMENT_OF = {ArmGains: "gains", SceneOptions: "scene_options", GripperSettings: "gripper_settings"}


def _number(value: Any, name: str, unit: str, low: float, high: float, *, low_open: bool = False,
            why: str = "") -> float:
    """``value`` as a float in ``[low, high]`` (``(low, high]`` with ``low_open``), or :class:`InvalidRequest`."""
    number = finite_number(value, name, expected=f"a number {unit}")
    if number < low or number > high or (low_open and number == low):
        bounds = f"{'above' if low_open else 'at least'} {low:g} and at most {high:g}"
        raise InvalidRequest(f"{name} must be {bounds} {unit}{f' ({why})' if why else ''}, got {number:g}")
    return number


def _pair(value: Any, name: str) -> tuple[float, float]:
    """A ``(before, after)`` pair of durations [s], each in ``[0, MAX_WINDOW]``."""
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 2:
        raise InvalidRequest(f"{name} must be a pair (before, after) of durations [s], e.g. (0.005, 0.02), "
                             f"got {value!r}")
    before, after = (_number(v, f"{name}[{k}]", "[s]", 0.0, MAX_WINDOW) for k, v in enumerate(value))
    return before, after


def check_settings(plan: Any, *, release: Any, threshold_deg: Any, dt: Any, settle: Any, hold: Any, max_hold: Any,
                   gains: Any, scene_options: Any, gripper_period: Any, gripper_settings: Any, opening_delay_s: Any,
                   release_dt: Any, release_window: Any, perturbation: Any) -> SimSettings:
    """The settings of :func:`simulate` for ``plan``, checked: the first one that is wrong raises.

    Raises:
        InvalidRequest: as :func:`simulate` says.
    """
    if perturbation is not None and not isinstance(perturbation, Perturbation):
        raise InvalidRequest(f"perturbation must be a tossopt.sim.Perturbation or None, got "
                             f"{type(perturbation).__name__}")
    missing = [name for name in ("robot", "trajectory", "target", "release") if not hasattr(plan, name)]
    if missing:
        raise InvalidRequest(
            f"simulate() takes a plan from tossopt.plan(...) (or a seed throw), got {type(plan).__name__} "
            f"without {', '.join(missing)}")
    if not isinstance(release, str) or release not in RELEASE_MODES:
        raise InvalidRequest(f"release must be one of {', '.join(repr(m) for m in RELEASE_MODES)}, got {release!r}")
    threshold_deg = _number(threshold_deg, "threshold_deg", "[deg]", -MAX_THRESHOLD_DEG, MAX_THRESHOLD_DEG)
    dt = _number(dt, "dt", "[s]", 0.0, MAX_DT, low_open=True)
    settle = _number(settle, "settle", "[s]", 0.0, MAX_SETTLE)
    hold = _number(hold, "hold", "[s]", 0.0, MAX_HOLD)
    max_hold = _number(max_hold, "max_hold", "[s]", hold, MAX_HOLD,
                       why=f"at least hold ({hold:g} s): the ball must be clear for hold seconds before it")
    fine = dt if release_dt is None else _number(release_dt, "release_dt", "[s]", MIN_RELEASE_DT, dt,
                                                 why=f"at most dt ({dt:g} s); None keeps dt")
    if gripper_period is not None:
        gripper_period = _number(gripper_period, "gripper_period", "[s]", 0.0, MAX_GRIPPER_PERIOD,
                                 why="0 for every step; None for the release mode's default")
    window = _pair(release_window, "release_window")
    for value, what in ((gains, ArmGains), (scene_options, SceneOptions), (gripper_settings, GripperSettings)):
        if value is not None and not isinstance(value, what):
            raise InvalidRequest(f"{_ARGUMENT_OF[what]} must be a tossopt.sim.{what.__name__} or None, got "
                                 f"{type(value).__name__}")
    duration = float(plan.trajectory.duration)
    release_time = float(plan.release.time)
    if opening_delay_s is not None and release != "compensated":
        raise InvalidRequest(f"opening_delay_s is the compensated controller's belief; release={release!r} opens "
                             f"on the launch angle instead: leave opening_delay_s out")
    if opening_delay_s is not None:
        # The command goes out at release_time - delay (plus a perturbation's extra delay): it must
        # fall inside the motion, not before it starts (it would open at once) or after it ends.
        shift = 0.0 if perturbation is None else perturbation.opening_delay
        opening_delay_s = _number(opening_delay_s, "opening_delay_s", "[s]", release_time + shift - duration,
                                  release_time + shift,
                                  why=f"the open command (at the planned release, {release_time:.3f} s, minus the "
                                      f"delay) must fall within the {duration:.3f} s motion")
    steps = (settle + duration + max_hold) / dt + (window[0] + window[1]) / fine
    if steps > MAX_STEPS:
        raise InvalidRequest(
            f"this simulation would take about {steps:,.0f} steps (settle {settle:g} s + motion {duration:.3f} s + "
            f"max_hold {max_hold:g} s at dt {dt:g} s, and the release window at {fine:g} s); at most {MAX_STEPS:,} "
            f"are allowed: shorten settle or max_hold, or take a larger dt or release_dt")
    return SimSettings(release=release, threshold_deg=threshold_deg, dt=dt, settle=settle, hold=hold,
                       max_hold=max_hold, gains=gains, scene_options=scene_options, gripper_period=gripper_period,
                       gripper_settings=gripper_settings, opening_delay_s=opening_delay_s, release_dt=fine,
                       release_window=window, perturbation=perturbation or Perturbation())
