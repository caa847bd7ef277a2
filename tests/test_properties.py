"""Property tests: any request gives a plan that passes independent checks, or a typed error."""

import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import tossopt
from tossopt.ballistics import descending_crossing

angles = st.one_of(
    st.none(),
    st.floats(math.radians(-85), math.radians(-5)),
    st.tuples(st.floats(math.radians(-85), math.radians(-40)), st.floats(math.radians(-39), math.radians(-1))),
)


def _independent_checks(plan, target, request):
    p, v = plan.robot.object_state(plan.release.q, plan.release.dq)
    crossing = descending_crossing(p, v, target[2])
    assert crossing is not None
    assert np.linalg.norm(crossing.position - target) < 1e-3
    if isinstance(request, float):
        assert abs(crossing.approach_angle - request) < math.radians(0.1)
    elif isinstance(request, tuple):
        assert request[0] - 1e-6 <= crossing.approach_angle <= request[1] + 1e-6
    times = plan.trajectory.times(1e-3)
    q, dq, ddq, _ = plan.trajectory.sample(times)
    lim = plan.robot.limits
    assert np.all(np.abs(dq) <= lim.velocity * (1 + 1e-6))
    assert np.all((q >= lim.position_lower - 1e-9) & (q <= lim.position_upper + 1e-9))
    assert np.all(np.abs(plan.robot.torques(q[::10], dq[::10], ddq[::10])) <= lim.effort)


OUTCOMES: list[str] = []


@settings(max_examples=25, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(
    distance=st.floats(0.5, 3.6),
    heading=st.floats(-math.pi, math.pi),
    height=st.floats(-0.8, 0.8),
    request=angles,
)
def test_every_request_gives_a_checked_plan_or_a_refusal_that_says_why(distance, heading, height, request):
    target = np.array([distance * math.cos(heading), distance * math.sin(heading), height])
    try:
        plan = tossopt.plan(target, approach_angle=request)
    except tossopt.InfeasibleThrow as err:
        assert err.reason and str(err)
        OUTCOMES.append("refused")
        return
    OUTCOMES.append("planned")
    _independent_checks(plan, target, request)
    again = tossopt.plan(target, approach_angle=request)
    assert np.array_equal(again.solution, plan.solution)  # the same request, the same plan


def test_the_property_run_planned_most_of_its_requests():
    """A planner that refused everything would pass the test above: most of its requests are
    within the iiwa's reach (0.5–3.6 m, heights ±0.8 m), so at least half must have planned."""
    if not OUTCOMES:
        test_every_request_gives_a_checked_plan_or_a_refusal_that_says_why()
    assert OUTCOMES.count("planned") >= len(OUTCOMES) / 2, OUTCOMES


@settings(max_examples=30, deadline=None, derandomize=True)
@given(target=st.lists(st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(), st.text(max_size=2)),
                       min_size=0, max_size=4),
       request=st.one_of(st.none(), st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=3),
                         st.tuples(st.floats(allow_nan=True), st.floats(allow_nan=True))))
def test_malformed_input_raises_only_tossopt_errors(target, request):
    try:
        plan = tossopt.plan(target, approach_angle=request)
    except tossopt.TossoptError as err:
        assert str(err)  # a typed error that says something
    else:
        _independent_checks(plan, np.asarray(target, float), request)
