"""Projectile maths of the seed (its §III-A, eqs. 1–9 and 18–20, and Appendix A), in SI units.

Planar quantities follow the seed: ``dx`` is the horizontal distance and ``dy`` the height
change from release to target; angles are measured from the horizontal, positive upwards.
No air drag: the seed's foam ball was modelled without it too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

GRAVITY = 9.81
"""Gravitational acceleration [m/s²], the value the seed's Drake scene used."""


def planar_displacement(release: np.ndarray, target: np.ndarray) -> tuple[float, float]:
    """Eqs. 7–8: horizontal distance ``dx`` [m] and height change ``dy`` [m] from release to target."""
    release, target = np.asarray(release, float), np.asarray(target, float)
    return float(math.hypot(*(target[:2] - release[:2]))), float(target[2] - release[2])


def heading(release: np.ndarray, target: np.ndarray) -> float:
    """Eq. 9: the heading φ [rad] of the vertical plane through release and target."""
    release, target = np.asarray(release, float), np.asarray(target, float)
    return math.atan2(target[1] - release[1], target[0] - release[0])


def position(p0: np.ndarray, v0: np.ndarray, t: float | np.ndarray, g: float = GRAVITY) -> np.ndarray:
    """Eqs. 1–2 in 3D: the ball's position [m] at time(s) ``t`` [s] after release."""
    t = np.asarray(t, float)[..., None]
    return np.asarray(p0, float) + t * np.asarray(v0, float) + 0.5 * t**2 * np.array([0.0, 0.0, -g])


def flight_time(dx: float, dy: float, launch_angle: float, g: float = GRAVITY) -> float:
    """Eq. 5: time of flight [s] to cover ``(dx, dy)`` when launched at ``launch_angle`` [rad].

    Raises:
        ValueError: when no launch at that angle reaches the point (it would need ``dx tanθ < dy``).
    """
    rise = dx * math.tan(launch_angle) - dy
    if rise <= 0:
        raise ValueError(
            f"a launch at {math.degrees(launch_angle):.2f}° cannot reach dx={dx:.3f} m, dy={dy:.3f} m"
        )
    return math.sqrt(2 * rise / g)


def launch_speed(dx: float, launch_angle: float, time: float) -> float:
    """Eq. 6: the launch speed [m/s] that covers ``dx`` in ``time`` at ``launch_angle``."""
    return dx / (time * math.cos(launch_angle))


def launch_angle_for_approach(dx: float, dy: float, approach_angle: float) -> float:
    """Appendix A, eq. 21: the launch angle [rad] that lands on ``(dx, dy)`` at ``approach_angle``.

    ``tan θ_launch = 2 dy / dx − tan θ_land``; symmetric in the two angles and free of g.

    Raises:
        ValueError: when the approach is not steeper than the line of sight (``tan θ_land >= dy/dx``):
            no projectile arrives that way.
    """
    if math.tan(approach_angle) >= dy / dx:
        raise ValueError(
            f"an approach at {math.degrees(approach_angle):.2f}° is not below the line of sight "
            f"({math.degrees(math.atan2(dy, dx)):.2f}°): no projectile arrives that way"
        )
    return math.atan(2 * dy / dx - math.tan(approach_angle))


def approach_angle(v0: np.ndarray, time: float, g: float = GRAVITY) -> float:
    """The angle [rad] of the velocity ``time`` [s] after release; negative when descending."""
    v0 = np.asarray(v0, float)
    return math.atan2(v0[2] - g * time, math.hypot(v0[0], v0[1]))


def release_velocity(
    release: np.ndarray, target: np.ndarray, launch_angle: float, g: float = GRAVITY
) -> np.ndarray:
    """Eqs. 5–9: the 3D release velocity [m/s] that hits ``target`` from ``release`` at ``launch_angle``."""
    dx, dy = planar_displacement(release, target)
    time = flight_time(dx, dy, launch_angle, g)
    speed = launch_speed(dx, launch_angle, time)
    phi = heading(release, target)
    horizontal = speed * math.cos(launch_angle)
    return np.array(
        [horizontal * math.cos(phi), horizontal * math.sin(phi), speed * math.sin(launch_angle)]
    )


@dataclass(frozen=True)
class Crossing:
    """Where a ballistic path crosses a height going down.

    Attributes:
        time: [s] after release. position: (3,) [m]. velocity: (3,) [m/s].
        approach_angle: [rad] of the velocity there (negative: descending).
    """

    time: float
    position: np.ndarray
    velocity: np.ndarray
    approach_angle: float


def descending_crossing(
    p0: np.ndarray, v0: np.ndarray, height: float, g: float = GRAVITY
) -> Crossing | None:
    """The crossing of ``height`` [m] on the way down, or ``None`` if the path never gets there."""
    p0, v0 = np.asarray(p0, float), np.asarray(v0, float)
    disc = v0[2] ** 2 + 2 * g * (p0[2] - height)
    if disc < 0:
        return None
    time = (v0[2] + math.sqrt(disc)) / g
    if time <= 0:
        return None
    velocity = v0 + np.array([0.0, 0.0, -g * time])
    return Crossing(
        time=time,
        position=position(p0, v0, time, g),
        velocity=velocity,
        approach_angle=math.atan2(velocity[2], math.hypot(velocity[0], velocity[1])),
    )


def seed_prediction(
    release: np.ndarray, v0: np.ndarray, target: np.ndarray, g: float = GRAVITY
) -> tuple[float, float]:
    """The seed's eqs. 18–20: predicted height change ``Δẑ`` [m] and approach angle ``φ̂`` [rad].

    The seed takes the time to land as the horizontal distance over the horizontal speed
    (eq. 18), so a release velocity that points away from the target still gets a prediction;
    the seed's cost adds a penalty for that case.
    """
    release, target, v0 = (np.asarray(a, float) for a in (release, target, v0))
    horizontal_speed = math.hypot(v0[0], v0[1])
    dx, _ = planar_displacement(release, target)
    t_land = dx / max(horizontal_speed, 1e-12)
    dz_hat = v0[2] * t_land - 0.5 * g * t_land**2
    phi_hat = math.atan((v0[2] - g * t_land) / max(horizontal_speed, 1e-12))
    return dz_hat, phi_hat
