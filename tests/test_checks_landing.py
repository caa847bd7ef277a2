"""The landing check: the closed-form landing of the released ball against the target and the angle."""

import math

import numpy as np
import pytest

import tossopt
from tossopt.checks import ANGLE_TOLERANCE, check_landing, verify_plan
from tossopt.planning.settings import ProblemSettings
from tossopt.validation import AngleRequest, parse_approach_angle

POSITION, VELOCITY = np.array([0.0, 0.0, 1.0]), np.array([3.0, 0.0, 2.0])


def _by_hand():
    """Where and at what angle the ball of POSITION, VELOCITY comes down through z = 0 (g = 9.81)."""
    t = (2.0 + math.sqrt(2.0**2 + 2 * 9.81 * 1.0)) / 9.81
    return np.array([3.0 * t, 0.0, 0.0]), math.atan2(2.0 - 9.81 * t, 3.0)


def test_the_landing_is_the_descending_crossing_worked_out_by_hand():
    target, angle = _by_hand()
    landing = check_landing(POSITION, VELOCITY, target, AngleRequest(angle, angle))
    assert landing.landing_error < 1e-12 and landing.angle_error < 1e-12
    assert landing.approach_angle == pytest.approx(angle, abs=1e-12)
    np.testing.assert_allclose(landing.position, target, atol=1e-12)


def test_an_angle_inside_a_range_is_no_error_and_one_off_an_exact_request_fails():
    target, angle = _by_hand()
    assert check_landing(POSITION, VELOCITY, target, AngleRequest(angle - 0.1, angle + 0.1)).angle_error == 0.0
    off = angle + 2 * ANGLE_TOLERANCE
    with pytest.raises(tossopt.PlanCheckFailed, match="is off the request"):
        check_landing(POSITION, VELOCITY, target, AngleRequest(off, off))


def test_a_target_above_the_flights_top_is_never_reached():
    with pytest.raises(tossopt.PlanCheckFailed, match="never comes down through the target height"):
        check_landing(POSITION, VELOCITY, np.array([0.5, 0.0, 2.0]), parse_approach_angle(None))


@pytest.fixture(scope="module")
def plan():
    return tossopt.plan((1.8, 0.6, 0.0), -0.785)


def test_a_plan_for_another_target_fails_the_landing_check(plan):
    with pytest.raises(tossopt.PlanCheckFailed, match="misses the target"):
        verify_plan(plan.robot, plan.trajectory, plan.target + np.array([0.05, 0.0, 0.0]),
                    parse_approach_angle(None), ProblemSettings())
