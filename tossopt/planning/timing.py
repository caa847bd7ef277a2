"""Throws that land whatever the release instant: the landing's sensitivity to it, held at zero.

The ball leaves the hand when the fingers have opened, a few milliseconds after the command,
and how many is not known exactly (the gripper's own delay varies; a fieldbus adds jitter).
If the fingers let go ``δ`` later, the ball leaves from the hand's state at ``t_r + δ`` instead
of ``t_r``. For a ball released at position ``p`` with velocity ``v``, the landing point ``L`` on
the target's plane moves at

    dL/dδ = ∂L/∂p · v + ∂L/∂v · a = ∂L/∂v · (a − g)

(``a``: the hand's acceleration at the ball's centre; a ball in free flight, ``a = g``, lands at
the same point whenever it leaves). With flight time ``T`` and the descending vertical speed at
the target ``v_z,land = v_z − g T`` (``∂T/∂v_z = T / (−v_z,land)``), this is

    dL/dδ = T · (a_xy + v_xy (a_z + g) / (−v_z,land)),

two equations, not three: the velocity change along the one direction that only steepens the
arrival leaves the landing point where it is. The straight joint-space stroke keeps its one
extra freedom for them: the path's acceleration at release, ``push`` (the joints accelerate at
``push · dq`` there, so ``a = a_centripetal + push · v``). A robust problem
(:class:`.problem.ThrowProblem` with ``robust=True``) adds ``push`` and holds both equations at
zero, so a release ``δ`` early or late moves the landing by ``O(δ²)`` only; the checks measure
what is left over a window (:func:`tossopt.checks.timing.release_timing`).

A path that accelerates at release goes beyond the release speed on one side of it: on the way
up if ``push < 0``, after it if ``push > 0``, by at most ``push²/(2 J)`` of it (``J``: the path's
jerk limit), which the joint speeds must allow; the ramp and the stop are longer by the jerk
phase from zero acceleration to ``push`` (:func:`pushed_ramp`).
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from ..ballistics import GRAVITY
from ..robot import Limits

MAX_PUSH = 100.0
"""Bound of the ``push`` variable [1/s] (a box for IPOPT; :data:`PUSH_SHARE` is what binds)."""
PUSH_SHARE = 0.8
"""The largest share of the path's acceleration limit the push may use at release (the rest is
Ruckig's room to blend into it)."""
ROBUST_SELECT = 1024
"""Throws of a robust request given the robust release (:func:`robust_release`) in the release
table's score: the gentlest plain ones. ``benchmarks/robust_select.py`` compares the plans with
all of them (4,096)."""


def pushed_ramp(push: Any, by_acceleration: Any, by_jerk: Any) -> Any:
    """An upper bound of the path length [s at release speed] from rest to the release state
    with the path accelerating at ``push`` (or from it to rest), given the path's ``1/A`` and
    ``1/J`` (``by_acceleration``, ``by_jerk``): the ramp to the overshoot speed ``1 + o``
    (``o = push²/(2J)``) at zero acceleration, ``(1+o)²/(2A) + (1+o) A/(2J)``, then the jerk phase
    to ``push`` at no more than that speed, ``|push| (1+o)/J``. With ``push = 0``: the plain ramp
    (CasADi and NumPy values alike)."""
    peak = 1.0 + 0.5 * push**2 * by_jerk
    size = (push**2 + 1e-12) ** 0.5
    return 0.5 * peak**2 * by_acceleration + 0.5 * peak * by_jerk / by_acceleration + size * by_jerk * peak


def constraints(push: ca.SX, by_acceleration: ca.SX, by_jerk: ca.SX, speed_ratios: ca.SX, velocity: ca.SX,
                vz_land: ca.SX, centripetal: ca.SX) -> list[tuple[str, ca.SX, Any, Any]]:
    """The robust problem's extra constraint groups ``(name, expression, low, high)``, given the
    path's ``1/A``, ``1/J`` and the joints' speed ratios ``dq/v`` at release:

    * ``release_timing``: both components of ``dL/dδ`` zero (scaled by ``−v_z,land``: no division);
    * ``push_limit``: the push within :data:`PUSH_SHARE` of the path's acceleration limit;
    * ``pushed_speed``: the joint speeds within their limits at the overshoot speed.
    """
    acceleration = centripetal + push * velocity
    drift = acceleration[0:2] * (-vz_land) + velocity[0:2] * (acceleration[2] + GRAVITY)
    return [
        ("release_timing", drift / GRAVITY, 0.0, 0.0),
        ("push_limit", push * by_acceleration, -PUSH_SHARE, PUSH_SHARE),
        ("pushed_speed", speed_ratios * (1.0 + 0.5 * push**2 * by_jerk), -1.0, 1.0),
    ]


def landing_rate(velocity: np.ndarray, acceleration: np.ndarray, flight: np.ndarray) -> np.ndarray:
    """``|dL/dδ|`` [m/s: mm per ms] of ``M`` throws, from the ball's velocity (M, 3), the hand's
    acceleration at release (M, 3) and the flight time (M,)."""
    down = np.maximum(GRAVITY * flight - velocity[:, 2], 1e-6)  # −v_z,land
    drift = acceleration[:, :2] + velocity[:, :2] * ((acceleration[:, 2] + GRAVITY) / down)[:, None]
    return flight * np.linalg.norm(drift, axis=1)


def robust_release(velocity: np.ndarray, ratios: np.ndarray, flight: np.ndarray, jacobian: np.ndarray,
                   pinv_t: np.ndarray, hessians: np.ndarray, limits: Limits) -> tuple[np.ndarray, ...]:
    """Closed-form robust releases of ``M`` table throws (the release table's scoring, see
    :mod:`.table`): the same ball velocity from another joint velocity, chosen so that the
    hand's sideways acceleration vanishes, and the push that zeroes the rest of ``dL/dδ``.

    The sideways (horizontal, across the throw) component of the hand's acceleration is a
    quadratic form of the joint speed ratios ``r`` (``dq = W r``, ``W`` the speed limits).
    From the gentlest ``r₀`` the ratios move along the form's gradient projected on the
    null space of ``J W`` (the ball's velocity stays exact) by the smaller root of the
    quadratic along that line; the in-plane component then fixes ``push`` (linear in it).

    Args:
        velocity: (M, 3) ball velocities [m/s]. ratios: (M, n) the gentlest ``dq / W``.
        flight: (M,) flight times [s]. jacobian, pinv_t: (M, 3, n) ``J`` and ``(J W)⁺ᵀ``.
        hessians: (M, 3, n, n) the hand's centripetal acceleration as ``dqᵀ H_i dq``.
        limits: the joint limits.

    Returns:
        ``(ratios, acceleration, push, violation)``: the new ratios (M, n), the hand's
        acceleration at release with the push (M, 3) [m/s²], the push (M,) [1/s] and how far
        each is from the bounds (the sideways residual over g, the push and overshoot limits).
    """
    w = limits.velocity
    m, n = ratios.shape
    weighted = jacobian * w

    def along_null(v: np.ndarray) -> np.ndarray:  # v projected on the null space of J W (M, n)
        return v - np.einsum("mkn,mk->mn", pinv_t, np.einsum("mkj,mj->mk", weighted, v))

    horizontal = np.hypot(velocity[:, 0], velocity[:, 1]) + 1e-12
    across = np.stack([-velocity[:, 1], velocity[:, 0], np.zeros(m)], axis=1) / horizontal[:, None]
    form = (across[:, None, :] @ hessians.reshape(m, 3, n * n)).reshape(m, n, n) * np.outer(w, w)  # in ratios
    r0 = ratios
    form_r0 = (form @ r0[:, :, None])[:, :, 0]
    c0 = np.sum(r0 * form_r0, axis=1)
    direction = along_null(2.0 * form_r0)
    b = np.linalg.norm(direction, axis=1)
    unit = direction / (b[:, None] + 1e-300)
    m2 = np.sum(unit * (form @ unit[:, :, None])[:, :, 0], axis=1)
    disc = b * b - 4.0 * m2 * c0
    root = -2.0 * c0 / (b + np.sqrt(np.maximum(disc, 0.0)) + 1e-300)  # the smaller root (b >= 0)
    t = np.where(disc >= 0.0, root, -b / (2.0 * m2 - 1e-300))
    r = r0 + t[:, None] * unit  # where the quadratic has no root, its vertex
    residual = np.abs(c0 + b * t + m2 * t * t)  # what is left of the sideways acceleration [m/s²]
    dq = r * w
    centripetal = np.sum((hessians.reshape(m, 3 * n, n) @ dq[:, :, None]).reshape(m, 3, n) * dq[:, None, :], axis=2)
    push, acceleration, violation = line_push(velocity, dq, centripetal, flight, limits)
    # (line_push counts the sideways acceleration it finds too: what is left weighs twice in the order)
    return r, acceleration, push, violation + residual / GRAVITY


def line_push(velocity: np.ndarray, dq: np.ndarray, centripetal: np.ndarray, flight: np.ndarray,
              limits: Limits) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The push [1/s] that zeroes ``dL/dδ`` along the throw for ``M`` releases of joint velocity
    ``dq`` (M, n), ball velocity (M, 3) and centripetal hand acceleration (M, 3) [m/s²], with
    the hand's acceleration it gives (M, 3) and how far each is from the bounds (the sideways
    acceleration it cannot remove, over g; the push and overshoot limits)."""
    horizontal = np.hypot(velocity[:, 0], velocity[:, 1]) + 1e-12
    v_z = velocity[:, 2]
    vz_land = v_z - GRAVITY * flight
    along = (centripetal[:, 0] * velocity[:, 0] + centripetal[:, 1] * velocity[:, 1]) / horizontal
    sideways = (centripetal[:, 1] * velocity[:, 0] - centripetal[:, 0] * velocity[:, 1]) / horizontal
    push = -(along * (-vz_land) + horizontal * (centripetal[:, 2] + GRAVITY)) / (horizontal * GRAVITY * flight)
    acceleration = centripetal + push[:, None] * velocity
    by_acceleration = np.max(np.abs(dq) / limits.acceleration, axis=1)
    by_jerk = np.max(np.abs(dq) / limits.jerk, axis=1)
    peak = np.max(np.abs(dq) / limits.velocity, axis=1) * (1.0 + 0.5 * push**2 * by_jerk)
    violation = (np.abs(sideways) / GRAVITY + np.maximum(np.abs(push) * by_acceleration - PUSH_SHARE, 0.0)
                 + np.maximum(peak - 1.0, 0.0))
    return push, acceleration, violation
