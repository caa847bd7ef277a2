"""Is a controller trajectory safe to send to a real arm? Checked on the very numbers exported.

:func:`check_safe` refuses (:class:`~tossopt.errors.UnsafeTrajectory`) a trajectory unless

- its first point is ``q_pre`` at rest (zero velocity and acceleration): the robot must be
  brought there first, and the trajectory takes it from there;
- its last point is at rest (zero velocity, acceleration and jerk) at ``q_post``;
- at every point, each joint is inside its range and within its speed, acceleration, jerk and
  torque limits (the torque from ``pinocchio.rnea`` with the ball's mass), and so is what a
  controller derives between consecutive points at the export rate: the mean speed from two
  positions, the mean acceleration from two velocities, the mean jerk from two accelerations.

The limits are the arm's physical ones: the plan's own profile, or the datasheet profile for a
plan made under a profile that is not physical (``"seed"``), which a real arm cannot follow.
The jerk limits are the project's assumption (KUKA publishes none: ``robots/limits.json``).
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np

from ..errors import UnsafeTrajectory
from ..robot import Limits
from .samples import ControllerTrajectory

LIMIT_TOLERANCE = 1e-6
"""Slack on each limit: absolute for positions [rad], relative for the rest (the planner's own)."""
REST_TOLERANCE = 1e-9
"""Largest |velocity| [rad/s], |acceleration| [rad/s²], |jerk| [rad/s³] that counts as rest, and the
largest distance [rad] from ``q_pre`` or ``q_post`` that counts as being there."""
NOT_PHYSICAL = ("seed",)
"""Limit profiles a real arm cannot follow; such plans are checked against :data:`PHYSICAL_PROFILE`."""
PHYSICAL_PROFILE = "datasheet"


def physical_limits(robot: Any) -> Limits:
    """The limits a real arm of this kind keeps: the robot's own, unless its profile is not physical."""
    if robot.limits.name in NOT_PHYSICAL:
        from ..robot import load_robot

        return load_robot(robot.name, PHYSICAL_PROFILE).limits
    return robot.limits


def _worst(what: str, values: np.ndarray, limit: np.ndarray, unit: str, times: np.ndarray,
           names: tuple[str, ...]) -> Iterator[str]:
    """The joints whose |values| (N, n) exceed ``limit`` (n,) beyond the tolerance, each at its worst point."""
    ratio = np.abs(values) / limit
    for joint in np.flatnonzero(np.max(ratio, axis=0) > 1 + LIMIT_TOLERANCE):
        k = int(np.argmax(ratio[:, joint]))
        yield (f"{what} of A{joint + 1} ({names[joint]}) {abs(values[k, joint]):.6g} {unit} at t = {times[k]:.4f} s, "
               f"beyond its limit {limit[joint]:.6g} {unit}")


def _rest(where: str, k: int, samples: ControllerTrajectory, at: np.ndarray, at_name: str,
          derivatives: tuple[str, ...]) -> Iterator[str]:
    """Whether point ``k`` is at rest at ``at``: the conditions it breaks."""
    offset = float(np.max(np.abs(samples.positions[k] - at)))
    if not offset <= REST_TOLERANCE:
        yield f"the {where} point is {offset:.3g} rad from {at_name}"
    for name in derivatives:
        value = float(np.max(np.abs(getattr(samples, name)[k])))
        if not value <= REST_TOLERANCE:
            yield f"the {where} point is not at rest: |{name[:-1]}| up to {value:.3g}"


def safety_violations(samples: ControllerTrajectory, limits: Limits, torques: np.ndarray | None = None) -> list[str]:
    """Every safety condition ``samples`` breaks (empty when it is safe), in words.

    Args:
        samples: the trajectory as it will be exported.
        limits: the arm's physical limits (:func:`physical_limits`).
        torques: (N, n) joint torques at the points [N·m]; ``None`` skips the torque check.
    """
    arrays = (samples.positions, samples.velocities, samples.accelerations, samples.jerks)
    if not all(np.all(np.isfinite(a)) for a in arrays):
        return ["the trajectory has values that are not finite numbers"]
    times, names, rate = samples.times, samples.joint_names, samples.rate_hz
    found: list[str] = []
    if not np.allclose(times, np.arange(times.size) / rate, rtol=0.0, atol=1e-12):
        found.append(f"the points are not 1/{rate:g} s apart from t = 0")
    found += _rest("first", 0, samples, samples.q_pre, "q_pre", ("velocities", "accelerations"))
    found += _rest("last", -1, samples, samples.q_post, "q_post", ("velocities", "accelerations", "jerks"))
    q = samples.positions
    beyond = np.maximum(q - limits.position_upper, limits.position_lower - q)
    for joint in np.flatnonzero(np.max(beyond, axis=0) > LIMIT_TOLERANCE):
        k = int(np.argmax(beyond[:, joint]))
        found.append(f"position of A{joint + 1} ({names[joint]}) {q[k, joint]:.6g} rad at t = {times[k]:.4f} s, "
                     f"outside its range [{limits.position_lower[joint]:.6g}, {limits.position_upper[joint]:.6g}] rad")
    between = times[1:]
    checks = [
        ("velocity", samples.velocities, limits.velocity, "rad/s", times),
        ("acceleration", samples.accelerations, limits.acceleration, "rad/s²", times),
        ("jerk", samples.jerks, limits.jerk, "rad/s³", times),
        ("mean velocity between points", np.diff(q, axis=0) * rate, limits.velocity, "rad/s", between),
        ("mean acceleration between points", np.diff(samples.velocities, axis=0) * rate, limits.acceleration,
         "rad/s²", between),
        ("mean jerk between points", np.diff(samples.accelerations, axis=0) * rate, limits.jerk, "rad/s³", between),
    ]
    if torques is not None:
        checks.append(("torque", torques, limits.effort, "N·m", times))
    for what, values, limit, unit, at in checks:
        found += _worst(what, values, limit, unit, at, names)
    return found


def check_safe(samples: ControllerTrajectory, robot: Any) -> None:
    """Refuse ``samples`` unless it is safe for ``robot`` (:class:`tossopt.Robot`), as the module says.

    Raises:
        UnsafeTrajectory: with every broken condition in ``violations``.
    """
    limits = physical_limits(robot)
    torques = None
    if all(np.all(np.isfinite(a)) for a in (samples.positions, samples.velocities, samples.accelerations)):
        torques = robot.torques(samples.positions, samples.velocities, samples.accelerations)
    found = safety_violations(samples, limits, torques)
    if found:
        profile = (f" (the plan's {robot.limits.name!r} limits are not physical: checked against {limits.name!r}; "
                   f"plan the throw under limits={limits.name!r})" if limits is not robot.limits else "")
        raise UnsafeTrajectory(
            f"refusing to export a trajectory that is not safe to run on a real {robot.name}{profile}: "
            + "; ".join(found[:5]) + (f"; and {len(found) - 5} more" if len(found) > 5 else "")
            + ". Nothing was written.", violations=tuple(found))
