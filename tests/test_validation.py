import math

import numpy as np
import pytest

import tossopt
from tossopt.errors import InvalidRequest
from tossopt.validation import check_target, parse_approach_angle


@pytest.mark.parametrize(
    "target, match",
    [
        ((np.nan, 1.0, 0.0), "finite"),
        ((1.0, 2.0), "three numbers"),
        ("far away", "three numbers"),
        ((0.1, 0.1, 0.0), "at least"),
        ((2.0, 0.0, 50.0), "height"),
    ],
)
def test_bad_targets_raise_invalid_request_naming_the_value(target, match):
    with pytest.raises(tossopt.InvalidRequest, match=match):
        tossopt.plan(target, approach_angle=-0.7)


@pytest.mark.parametrize("angle", [math.pi / 2, -math.pi / 2, -2.0, float("nan"), -45])
def test_angles_of_90_degrees_or_more_are_refused(angle):
    with pytest.raises(tossopt.InvalidRequest):
        tossopt.plan((1.5, 0.0, 0.0), approach_angle=angle)


def test_a_rising_approach_angle_is_refused_with_advice():
    with pytest.raises(tossopt.InvalidRequest, match="negative"):
        tossopt.plan((1.5, 0.0, 0.0), approach_angle=0.3)


def test_an_inverted_range_is_refused():
    with pytest.raises(tossopt.InvalidRequest, match="low > high"):
        tossopt.plan((1.5, 0.0, 0.0), approach_angle=(-0.3, -0.9))


def test_unknown_robot_and_limits_and_stroke_names_are_refused():
    with pytest.raises(tossopt.UnknownRobot):
        tossopt.plan((1.5, 0.0, 0.0), -0.7, robot="ur10")
    with pytest.raises(tossopt.UnknownRobot):
        tossopt.plan((1.5, 0.0, 0.0), -0.7, limits="fast")
    with pytest.raises(tossopt.InvalidRequest):
        tossopt.plan((1.5, 0.0, 0.0), -0.7, stroke="overhand")


def test_every_error_is_a_tossopt_error():
    for cls in (tossopt.InvalidRequest, tossopt.UnknownRobot, tossopt.InfeasibleThrow, tossopt.PlanCheckFailed):
        assert issubclass(cls, tossopt.TossoptError)


def test_the_cli_takes_a_budget_and_reports_a_refusal_without_a_traceback(capsys):
    from tossopt.cli import main

    # A spent budget ends the table's throws; the refusal's evidence still plans this one.
    assert main(["plan", "2.2", "-0.4", "0.2", "--approach-deg", "-50", "--budget", "1"]) == 0
    capsys.readouterr()
    assert main(["plan", "6", "0", "0", "--approach-deg", "-50", "--budget", "1"]) == 2
    err = capsys.readouterr().err
    assert "too far" in err and "Traceback" not in err
    with pytest.raises(SystemExit):
        main(["plan", "2.2", "-0.4", "0.2", "--budget", "lots"])


@pytest.mark.parametrize("target", [["1.8", "0.6", "0"], [True, True, False], (10**400, 0, 0), (1.0, 2.0), 5,
                                    [[1.8], [0.6], [0.0]]])
def test_a_target_that_is_not_three_real_numbers_is_an_invalid_request_with_a_short_message(target):
    with pytest.raises(InvalidRequest) as info:
        check_target(target)
    assert len(str(info.value)) < 200


def test_a_zero_dimensional_array_is_an_approach_angle():
    assert parse_approach_angle(np.array(-0.78)).low == pytest.approx(-0.78)


def test_a_horizontal_approach_is_called_horizontal_and_a_positive_one_rising():
    with pytest.raises(InvalidRequest, match="horizontal"):
        parse_approach_angle(0.0)
    with pytest.raises(InvalidRequest, match="rising"):
        parse_approach_angle(0.3)


def test_a_range_wholly_below_the_steepest_planned_approach_is_refused_not_inverted():
    with pytest.raises(InvalidRequest, match="below"):
        parse_approach_angle((np.radians(-89.9), np.radians(-89.5)))
