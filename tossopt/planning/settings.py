"""Margins of the throw problem (:class:`ProblemSettings`), kept apart from the problem itself."""

from __future__ import annotations

import math
from dataclasses import dataclass

DRIFT_SHARE = 0.5
"""The ball's sideways drift at release is kept to this share of the fingers' opening acceleration."""


@dataclass(frozen=True)
class ProblemSettings:
    """Margins of the throw problem.

    Attributes:
        position_margin: kept from each end of every joint range [rad].
        clean_release_angle: the ball's motion relative to the gripper at release must stay within
            this angle [rad] of the plane between the finger pads (at 30° the simulated ball
            rode a finger pad after release).
        palm_angle: ... and must not point into the palm by more than this angle [rad].
        max_finger_drift: largest sideways (finger-normal) relative acceleration of the ball at
            release [m/s²], below the fingers' own acceleration, so the opening finger moves away
            faster than the ball drifts towards it.
        min_height: lowest allowed ball-centre height above the base plane [m] at five points
            of the stroke (the checks sample it all).
        min_flight_time: [s]. stroke_margin: spare share of the stroke in each ramp.
        max_stroke_time: longest ``wind`` or ``follow`` [s].
    """

    position_margin: float = 0.02
    clean_release_angle: float = math.radians(5.0)
    palm_angle: float = math.radians(30.0)
    max_finger_drift: float = 2.5
    min_height: float = 0.15
    min_flight_time: float = 0.05
    stroke_margin: float = 0.005
    max_stroke_time: float = 10.0

    @classmethod
    def for_gripper(cls, finger_acceleration: float) -> ProblemSettings:
        """The default settings with the drift bound at half the fingers' opening acceleration
        [m/s²] (a WSG 50's 5 m/s² gives the default 2.5)."""
        return cls(max_finger_drift=DRIFT_SHARE * float(finger_acceleration))
