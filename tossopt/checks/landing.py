"""Where the released ball lands, in closed form, against the target and the requested angle.

The optimiser's own model is not trusted here: the ball's release state comes from numeric
Pinocchio (:meth:`tossopt.robot.Robot.object_state`) and the landing from the closed-form
descending crossing of the target's height (:func:`tossopt.ballistics.descending_crossing`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..ballistics import descending_crossing
from ..errors import PlanCheckFailed

if TYPE_CHECKING:
    from ..validation import AngleRequest

LANDING_TOLERANCE = 1e-3
"""Largest accepted distance [m] between predicted landing and target."""
ANGLE_TOLERANCE = math.radians(0.1)
"""Largest accepted approach-angle error [rad] for an exact request."""


@dataclass(frozen=True)
class Landing:
    """Where and how the ball comes down through the target's height.

    Attributes:
        position: (3,) the predicted landing point [m].
        approach_angle: the descent's angle below the horizontal there [rad] (negative).
        landing_error: |predicted landing − target| [m].
        angle_error: distance of the approach angle from the request [rad] (0 inside a range).
    """

    position: np.ndarray
    approach_angle: float
    landing_error: float
    angle_error: float


def check_landing(position: np.ndarray, velocity: np.ndarray, target: np.ndarray,
                  request: AngleRequest) -> Landing:
    """The landing of a ball released at ``position`` (3,) [m] with ``velocity`` (3,) [m/s].

    Args:
        position, velocity: the ball's state at release, in the world frame.
        target: (3,) the target [m].
        request: the requested approach angle (exact or a range).

    Returns:
        The :class:`Landing`.

    Raises:
        PlanCheckFailed: if the ball never comes down through the target's height, lands more
            than :data:`LANDING_TOLERANCE` from the target, or arrives more than
            :data:`ANGLE_TOLERANCE` off the requested angle.
    """
    crossing = descending_crossing(position, velocity, float(target[2]))
    if crossing is None:
        raise PlanCheckFailed("the ball never comes down through the target height")
    landing_error = float(np.linalg.norm(crossing.position - target))
    if landing_error > LANDING_TOLERANCE:
        raise PlanCheckFailed(f"predicted landing misses the target by {landing_error * 1e3:.2f} mm")
    angle = crossing.approach_angle
    angle_error = max(request.low - angle, angle - request.high, 0.0)
    if angle_error > ANGLE_TOLERANCE:
        raise PlanCheckFailed(f"approach angle {math.degrees(angle):.3f}° is off the request {request.describe()}")
    return Landing(crossing.position, angle, landing_error, angle_error)
