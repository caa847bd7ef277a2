"""What the planner asks of an arm: a base joint that turns throws, joint ranges clear of
self-collision, limit profiles that relax one another, and the seed's stroke where it fits."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..checks import safety_checker
from ..errors import InvalidRequest, TossoptError
from ..robot import ROBOT_NAMES, Limits, Robot, load_robot
from .problem import Stroke


def collision_free_limits(robot: Robot) -> Limits:
    """The robot's limits with each joint range narrowed to where the links that joint alone
    moves stay clear of each other, so that the collision check after a solve seldom refuses."""
    lower, upper = robot.limits.position_lower.copy(), robot.limits.position_upper.copy()
    for joint, (low, high) in safety_checker(robot).joint_ranges().items():
        lower[joint], upper[joint] = max(lower[joint], low), min(upper[joint], high)
    return replace(robot.limits, position_lower=lower, position_upper=upper)


def relaxes(loose: Limits, strict: Limits) -> bool:
    """Whether every limit of ``loose`` is at least that of ``strict``, on the same joint ranges."""
    return bool(np.array_equal(loose.position_lower, strict.position_lower)
                and np.array_equal(loose.position_upper, strict.position_upper)
                and all(np.all(getattr(loose, k) >= getattr(strict, k)) for k in ("velocity", "acceleration", "jerk",
                                                                                   "effort")))


def base_turns_throws(robot: Robot) -> bool:
    """Whether the first joint turns the whole arm about the vertical axis through the origin."""
    model = robot.model
    if model.njoints < 2 or model.joints[1].nq != 1:
        return False
    placement = model.jointPlacements[1]
    name = model.joints[1].shortname()
    axis = {"JointModelRZ": np.array([0.0, 0.0, 1.0])}.get(name)
    if axis is None and name == "JointModelRevoluteUnaligned":
        axis = np.asarray(model.joints[1].extract().axis, float)
    if axis is None:
        return False
    world_axis = placement.rotation @ axis
    return bool(abs(abs(world_axis[2]) - 1.0) < 1e-9 and np.allclose(placement.translation[:2], 0.0, atol=1e-9))


def seed_stroke_line(robot: Robot) -> Stroke:
    """The seed's A4/A6 stroke (between its pre- and post-throw poses, the base joint for heading)."""
    from ..baselines.seed import SEED_POST, SEED_PRE

    low, high = robot.limits.position_lower, robot.limits.position_upper
    if robot.nq != len(SEED_PRE) or not all(np.all((low <= q) & (q <= high)) for q in (SEED_PRE, SEED_POST)):
        raise InvalidRequest(f"the seed stroke is the iiwa's A4/A6 stroke, outside {robot.name}'s joint ranges: "
                             "use stroke='free'")
    return Stroke("seed", np.array(SEED_PRE, float), np.array(SEED_POST, float))


def shipped(robot: Robot) -> bool:
    """Whether ``robot`` is a shipped arm as :func:`load_robot` gives it (not another arm that took
    a shipped one's name): then the shared planners of its name serve it."""
    if robot.name not in ROBOT_NAMES:
        return False
    try:
        return robot is load_robot(robot.name, robot.limits.name)
    except TossoptError:
        return False
