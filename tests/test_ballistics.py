import math

import numpy as np
import pytest

from tossopt import ballistics as b


def test_flight_time_and_speed_land_exactly_on_the_target():
    dx, dy, theta = 3.0, -1.0, math.radians(20)
    t = b.flight_time(dx, dy, theta)
    v = b.launch_speed(dx, theta, t)
    x = t * v * math.cos(theta)
    y = t * v * math.sin(theta) - 0.5 * b.GRAVITY * t**2
    assert x == pytest.approx(dx, abs=1e-12)
    assert y == pytest.approx(dy, abs=1e-12)


def test_flight_time_refuses_a_launch_angle_that_cannot_reach():
    with pytest.raises(ValueError):
        b.flight_time(1.0, 2.0, math.radians(30))


def test_appendix_a_launch_angle_gives_the_requested_approach_angle():
    rng = np.random.default_rng(0)
    for _ in range(100):
        dx, dy = rng.uniform(0.5, 8), rng.uniform(-3, 3)
        sight = math.atan2(dy, dx)
        land = rng.uniform(math.radians(-85), min(math.radians(-5), sight - math.radians(1)))
        launch = b.launch_angle_for_approach(dx, dy, land)
        t = b.flight_time(dx, dy, launch)
        v = b.launch_speed(dx, launch, t)
        v0 = np.array([v * math.cos(launch), 0.0, v * math.sin(launch)])
        assert b.approach_angle(v0, t) == pytest.approx(land, abs=1e-10)


def test_appendix_a_is_symmetric_in_launch_and_landing_angles():
    dx, dy, land = 2.0, 0.5, math.radians(-50)
    launch = b.launch_angle_for_approach(dx, dy, land)
    # The inverse relation swaps the two angles: tan θ_land = 2 dy/dx − tan θ_launch.
    assert math.tan(land) == pytest.approx(2 * dy / dx - math.tan(launch), abs=1e-12)


def test_release_velocity_hits_a_3d_target_and_its_heading():
    p0, target = np.array([0.3, -0.2, 1.1]), np.array([-1.5, 2.0, 0.0])
    v0 = b.release_velocity(p0, target, math.radians(25))
    crossing = b.descending_crossing(p0, v0, target[2])
    assert crossing is not None
    assert np.allclose(crossing.position, target, atol=1e-10)
    assert math.atan2(v0[1], v0[0]) == pytest.approx(b.heading(p0, target))


def test_descending_crossing_is_none_when_the_ball_never_reaches_the_height():
    assert b.descending_crossing(np.zeros(3), np.array([1.0, 0, 1.0]), 5.0) is None


def test_seed_prediction_matches_eqs_18_to_20_closed_form():
    p0, target = np.zeros(3), np.array([2.0, 0.0, -0.5])
    v0 = np.array([4.0, 0.0, 1.0])
    dz, phi = b.seed_prediction(p0, v0, target)
    t = 2.0 / 4.0
    assert dz == pytest.approx(1.0 * t - 0.5 * b.GRAVITY * t**2)
    assert phi == pytest.approx(math.atan((1.0 - b.GRAVITY * t) / 4.0))


def test_appendix_a_refuses_an_approach_above_the_line_of_sight():
    with pytest.raises(ValueError, match="line of sight"):
        b.launch_angle_for_approach(2.0, -1.0, math.radians(-5))
