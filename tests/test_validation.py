import math

import numpy as np
import pytest

import tossopt


@pytest.mark.parametrize(
    "target, match",
    [
        ((np.nan, 1.0, 0.0), "finite"),
        ((1.0, 2.0), "shape"),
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
        tossopt.plan((1.5, 0.0, 0.0), -0.7, robot="ur5")
    with pytest.raises(tossopt.UnknownRobot):
        tossopt.plan((1.5, 0.0, 0.0), -0.7, limits="fast")
    with pytest.raises(tossopt.InvalidRequest):
        tossopt.plan((1.5, 0.0, 0.0), -0.7, stroke="overhand")


def test_every_error_is_a_tossopt_error():
    for cls in (tossopt.InvalidRequest, tossopt.UnknownRobot, tossopt.InfeasibleThrow, tossopt.PlanCheckFailed):
        assert issubclass(cls, tossopt.TossoptError)


def test_the_cli_takes_a_budget_and_reports_a_spent_one_without_a_traceback(capsys):
    from tossopt.cli import main

    assert main(["plan", "2.2", "-0.4", "0.2", "--approach-deg", "-50", "--budget", "1"]) == 2
    err = capsys.readouterr().err
    assert "budget" in err and "Traceback" not in err
    with pytest.raises(SystemExit):
        main(["plan", "2.2", "-0.4", "0.2", "--budget", "lots"])
