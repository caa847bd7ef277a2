from types import SimpleNamespace

import numpy as np
import pytest

from tossopt.errors import InvalidRequest
from tossopt.robot import load_robot
from tossopt.trajectory import PathLimits, ThrowTrajectory, limit_ratios, limit_violations, ramp_distance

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
    assert limit_violations(traj, load_robot().limits) == []  # and the whole motion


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
    assert any(p.startswith("velocity of A") for p in limit_violations(traj, slow))


def test_at_refuses_times_outside_the_trajectory(traj):
    with pytest.raises(ValueError):
        traj.at(traj.duration + 1.0)


def _random_strokes(count, seed):
    """Random strokes of the iiwa within its range: short and long, early and late releases."""
    limits = load_robot().limits
    rng = np.random.default_rng(seed)
    for _ in range(count):
        q_pre = rng.uniform(limits.position_lower, limits.position_upper) * 0.8
        q_post = np.clip(q_pre + rng.normal(0.0, 0.8, 7), limits.position_lower, limits.position_upper)
        yield ThrowTrajectory.build(q_pre, q_post, rng.uniform(0.05, 0.95), rng.uniform(0.2, 3.0), limits)


def _at_time(trajectory, t):
    """(s, ṡ, s̈) from Ruckig's own at_time on the segment holding ``t``."""
    ramp, stop = trajectory.segments
    segment, t0 = (ramp, 0.0) if t < trajectory.release_time else (stop, trajectory.release_time)
    return tuple(x[0] for x in segment.trajectory.at_time(t - t0))


def test_the_vectorised_path_is_ruckigs_at_time_on_random_strokes():
    """The one evaluation of the jerk phases against Ruckig: on a grid, at every phase's start
    and end, at the release and past both ends (held at rest)."""
    for trajectory in _random_strokes(40, 1):
        ramp, stop = trajectory.segments
        edges = np.concatenate([ramp.phase_starts, trajectory.release_time + stop.phase_starts])
        times = np.concatenate([np.linspace(0.0, trajectory.duration, 301), edges, edges + 1e-9])
        times = np.clip(times, 0.0, trajectory.duration)
        s, ds, dds, _ = trajectory.sample_path(times)
        expected = np.array([_at_time(trajectory, t) for t in times])
        scale = np.array([1.0, 1.0 / trajectory.throw_time, trajectory.path_limits.acceleration])
        assert np.allclose(np.stack([s, ds, dds], axis=1) / scale, expected / scale, rtol=0, atol=1e-12)
        beyond = trajectory.sample_path(np.array([-1.0, trajectory.duration + 1.0]))
        assert np.allclose(np.stack(beyond[:3], axis=1), [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]], atol=1e-12)


def test_the_sampled_jerk_is_the_derivative_of_ruckigs_acceleration():
    h = 1e-7
    for trajectory in _random_strokes(10, 2):
        times = np.linspace(h, trajectory.duration - h, 200)
        jerk = trajectory.sample_path(times)[3]
        difference = np.array([(_at_time(trajectory, t + h)[2] - _at_time(trajectory, t - h)[2]) / (2 * h)
                               for t in times])
        # Away from a phase change the central difference is exact up to rounding.
        smooth = np.abs(difference - jerk) < 1e-3 * trajectory.path_limits.jerk
        assert smooth.mean() > 0.95
        assert np.all(np.abs(jerk) <= trajectory.path_limits.jerk * (1 + 1e-12))


def test_the_release_state_is_read_off_ruckigs_ramp():
    for trajectory in _random_strokes(10, 3):
        q, dq = trajectory.release_state()
        assert np.allclose(q, trajectory.q_pre + trajectory.release_fraction * trajectory.stroke, atol=1e-12)
        assert np.allclose(dq, trajectory.stroke / trajectory.throw_time, atol=1e-9)


def test_path_extrema_bound_a_dense_sampling_and_are_reached_by_it():
    """Ruckig's extrema of the whole motion hold every sample of a 20 µs grid (from at_time) and
    that grid comes within its resolution of them."""
    for trajectory in _random_strokes(12, 4):
        (s_lo, s_hi), (speed, acceleration, jerk) = trajectory.path_extrema
        times = np.arange(0.0, trajectory.duration, 2e-5)
        dense = np.array([_at_time(trajectory, t) for t in times])
        assert s_lo <= dense[:, 0].min() + 1e-12 and dense[:, 0].max() <= s_hi + 1e-12
        assert np.abs(dense[:, 1]).max() <= speed * (1 + 1e-12)
        assert np.abs(dense[:, 2]).max() <= acceleration * (1 + 1e-12)
        assert np.abs(dense[:, 1]).max() == pytest.approx(speed, rel=1e-6)
        assert np.abs(dense[:, 2]).max() == pytest.approx(acceleration, rel=1e-3)
        assert jerk == pytest.approx(np.abs(trajectory.sample_path(times)[3]).max(), rel=1e-12)


def test_the_limit_ratios_of_the_whole_motion_hold_every_samples_ratios():
    limits = load_robot().limits
    for trajectory in _random_strokes(12, 5):
        whole = limit_ratios(trajectory, limits)
        sampled = limit_ratios(trajectory, limits, trajectory.times(1e-3))
        for field in ("position", "velocity", "acceleration", "jerk"):
            assert np.all(getattr(whole, field) >= getattr(sampled, field) - 1e-12), field
        assert np.allclose(whole.velocity, sampled.velocity, rtol=1e-3)  # the 1 ms grid comes close


def test_a_six_joint_stroke_is_sampled_on_its_line():
    """Nothing assumes seven joints: a stroke of six with six joints' limits."""
    six = SimpleNamespace(velocity=np.full(6, 2.0), acceleration=np.full(6, 10.0), jerk=np.full(6, 100.0))
    q_pre, q_post = np.linspace(-0.5, 0.5, 6), np.linspace(0.3, -0.2, 6)
    trajectory = ThrowTrajectory.build(q_pre, q_post, 0.5, 0.6, six)
    q, dq, ddq, dddq = trajectory.sample(trajectory.times())
    assert q.shape == (trajectory.times().size, 6)
    assert np.allclose(q[0], q_pre) and np.allclose(q[-1], q_post, atol=1e-9)
    assert np.allclose(trajectory.release_state()[1], (q_post - q_pre) / 0.6, atol=1e-9)


def test_a_turning_point_ruckigs_position_extrema_skip_still_counts():
    """Ruckig's ``position_extrema`` misses where the speed crosses zero in a phase of constant
    deceleration (the stop overshooting s = 1 and coming back); the trajectory's extrema do not."""
    trajectory = next(iter(_random_strokes(1, 4)))
    stop = trajectory.segments[1]
    times = np.arange(0.0, stop.duration, 1e-5)
    dense = max(stop.trajectory.at_time(t)[0][0] for t in times)
    assert stop.trajectory.position_extrema[0].max < dense - 1e-3  # Ruckig's own figure is short
    assert trajectory.path_extrema[0][1] == pytest.approx(dense, abs=1e-9)


@pytest.mark.parametrize("t", [float("nan"), -1.0, 1e9, "0.1"])
def test_a_time_outside_the_trajectory_or_not_a_number_is_an_invalid_request(t):
    import tossopt

    plan = tossopt.plan((1.8, 0.6, 0.0), -0.785)
    with pytest.raises(tossopt.InvalidRequest):
        plan.trajectory.at(t)


@pytest.mark.parametrize("rate_hz", [1000, 500, 333.0, 7.5])
def test_rate_samples_are_ruckigs_at_time_from_rest_at_q_pre_to_rest_one_tick_after_the_end(traj, rate_hz):
    samples = traj.sample(rate_hz=rate_hz)
    times = samples.times
    assert np.array_equal(times, np.arange(times.size) / rate_hz)
    assert times[-1] >= traj.duration > times[-2]
    assert np.array_equal(samples.q[0], Q_PRE) and not np.any(samples.dq[0]) and not np.any(samples.ddq[0])
    assert not np.any(samples.dq[-1]) and not np.any(samples.ddq[-1]) and not np.any(samples.dddq[-1])
    assert np.allclose(samples.q[-1], Q_POST, atol=1e-12, rtol=0)
    u = Q_POST - Q_PRE
    for k, t in enumerate(times[:-1]):
        s, ds, dds = _at_time(traj, t)
        assert np.allclose(samples.q[k], Q_PRE + s * u, atol=1e-12) and np.allclose(samples.dq[k], ds * u, atol=1e-10)
        assert np.allclose(samples.ddq[k], dds * u, atol=1e-8)


def test_sampling_at_given_times_still_unpacks_into_four_arrays(traj):
    q, dq, ddq, dddq = traj.sample(traj.times())
    named = traj.sample(traj.times())
    assert named.q is not None and np.array_equal(named.dq, dq) and len(named) == 4
    q_rate, dq_rate, ddq_rate, dddq_rate, times = traj.sample(rate_hz=1000)
    assert q_rate.shape == (times.size, 7)


@pytest.mark.parametrize("arguments", [{"rate_hz": 0}, {"rate_hz": -1.0}, {"rate_hz": float("nan")},
                                       {"rate_hz": 1e6}, {"rate_hz": "fast"}, {},
                                       {"times": np.array([0.1]), "rate_hz": 1000}])
def test_a_rate_that_is_not_a_positive_number_or_given_with_times_is_an_invalid_request(traj, arguments):
    with pytest.raises(InvalidRequest):
        traj.sample(**arguments)
