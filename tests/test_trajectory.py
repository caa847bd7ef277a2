import numpy as np
import pytest

from tossopt.robot import load_robot
from tossopt.trajectory import PathLimits, ThrowTrajectory, limit_violations, ramp_distance

Q_PRE = np.array([-2.95, -1.81, -1.33, 1.71, -0.17, -0.3, 0.93])
Q_POST = np.array([-2.51, -1.38, -1.78, 1.14, 0.43, 0.5, 0.93])


@pytest.fixture(scope="module")
def traj():
    return ThrowTrajectory.build(Q_PRE, Q_POST, 0.5, 0.4, load_robot().limits)


def test_trajectory_passes_through_the_release_state_at_release_time(traj):
    q, dq, ddq = traj.at(traj.release_time)
    assert np.allclose(q, Q_PRE + 0.5 * (Q_POST - Q_PRE), atol=1e-12)
    assert np.allclose(dq, (Q_POST - Q_PRE) / 0.4, atol=1e-12)
    assert np.allclose(ddq, 0, atol=1e-9)


def test_trajectory_starts_and_ends_at_rest_on_the_stroke_ends(traj):
    q0, dq0, _ = traj.at(0.0)
    q1, dq1, _ = traj.at(traj.duration)
    assert np.allclose(q0, Q_PRE) and np.allclose(dq0, 0)
    assert np.allclose(q1, Q_POST, atol=1e-9) and np.allclose(dq1, 0, atol=1e-9)


def test_vectorised_samples_equal_ruckig_at_time(traj):
    times = np.linspace(0, traj.duration, 97)
    q, dq, ddq, _ = traj.sample(times)
    for k, t in enumerate(times):
        segment, offset = (traj.segments[0], 0.0) if t < traj.release_time else (traj.segments[1], traj.release_time)
        p, v, a = segment.trajectory.at_time(t - offset)
        u = Q_POST - Q_PRE
        assert np.allclose(q[k], Q_PRE + p[0] * u, atol=1e-12)
        assert np.allclose(dq[k], v[0] * u, atol=1e-12)
        assert np.allclose(ddq[k], a[0] * u, atol=1e-10)


def test_samples_stay_within_every_joint_limit(traj):
    assert limit_violations(traj, load_robot().limits, traj.times(1e-3)) == []


def test_velocity_is_the_finite_difference_of_position(traj):
    t = np.linspace(0.01, traj.duration - 0.01, 50)
    h = 1e-6
    q_plus, q_minus = traj.sample(t + h)[0], traj.sample(t - h)[0]
    assert np.allclose((q_plus - q_minus) / (2 * h), traj.sample(t)[1], atol=1e-5)


def test_ramp_distance_is_exact_when_the_acceleration_limit_is_reached():
    limits = load_robot().limits
    path = PathLimits(velocity=10.0, acceleration=2.0, jerk=20.0)
    traj = ThrowTrajectory.build(Q_PRE, Q_POST, 0.6, 1 / 1.5, limits)
    # A direct 1-DOF check: with v = 1.5 and a = 2, j = 20 the ramp covers v²/2a + va/2j.
    assert ramp_distance(1.5, path.acceleration, path.jerk) == pytest.approx(1.5**2 / 4 + 1.5 * 2 / 40)
    assert traj.duration > 0


def test_a_limit_violation_is_reported_by_joint():
    limits = load_robot().limits
    traj = ThrowTrajectory.build(Q_PRE, Q_POST, 0.5, 0.4, limits)
    slow = load_robot("iiwa7").limits.__class__(
        position_lower=limits.position_lower, position_upper=limits.position_upper,
        velocity=limits.velocity * 0.1, acceleration=limits.acceleration, jerk=limits.jerk,
        effort=limits.effort)
    assert any(p.startswith("velocity of A") for p in limit_violations(traj, slow, traj.times()))


def test_at_refuses_times_outside_the_trajectory(traj):
    with pytest.raises(ValueError):
        traj.at(traj.duration + 1.0)
