"""The fixed stroke line's verdicts in closed form (tossopt.planning.line)."""

import math

import numpy as np
import pytest

from tossopt.errors import InfeasibleThrow
from tossopt.planning import line, reference
from tossopt.planning.planner import Planner
from tossopt.planning.problem import ThrowProblem, parameters
from tossopt.robot import load_robot
from tossopt.validation import parse_approach_angle


@pytest.fixture(scope="module")
def seed_line():
    """The iiwa 7's planner on the seed's A4/A6 line (datasheet limits)."""
    return Planner(load_robot("iiwa7"), stroke="seed")


def test_the_closed_form_bounds_agree_with_the_problem(seed_line):
    """At points of the family thrown to random targets, the closed-form bounds all hold exactly
    where the problem's own constraints do (each point's throw built as the problem's vector)."""
    family = line.family(seed_line)
    request = parse_approach_angle(None)
    rng = np.random.default_rng(0)
    verdicts = []
    for _ in range(80):
        distance, height = rng.uniform(0.4, 3.0), rng.uniform(-1.0, 1.0)
        d, _ = line.crossings(family, distance)
        values, u = line.bounds(seed_line.problem, family, d, height, request.tan_low, request.tan_high)
        worst = np.max(np.stack(list(values.values())), axis=0)
        met = np.argwhere(worst < 0)
        picked = met[rng.integers(0, len(met), 10)] if len(met) else np.zeros((0, 2), int)
        for k, b in [*picked, *zip(rng.integers(0, line.POINTS, 10), rng.integers(0, 2, 10), strict=True)]:
            if abs(worst[k, b]) < 1e-6 or d[k, b] <= 0:
                continue  # (on a bound, or behind the release: either answer is right)
            heading = rng.uniform(-np.pi, np.pi)
            target = np.array([distance * math.cos(heading), distance * math.sin(heading), height])
            x = line.solution_vector(seed_line, family, int(k), float(d[k, b]), float(u[k, b]), target)
            if x is None:
                continue
            params = parameters(target, request.tan_low, request.tan_high, settings=seed_line.problem.settings)
            holds = seed_line.problem.violation(x, params, exact_angle=False) <= 1e-9
            verdicts.append((bool(worst[k, b] < 0), holds))
    assert sum(closed for closed, _ in verdicts) >= 10 and sum(not closed for closed, _ in verdicts) >= 10
    assert all(closed == holds for closed, holds in verdicts)


def test_a_request_the_line_cannot_meet_is_refused_without_a_solve(seed_line, monkeypatch):
    """A steep throw to a near target on the seed's line: the verdict refuses it with no IPOPT
    solve, and the refusal's approach angles are thrown when asked for."""
    target, angle = np.array([-0.03, 0.53, -0.19]), math.radians(-73.7)
    assert line.excludes(line.throws_to(seed_line, target, parse_approach_angle(angle)))

    def no_solve(*args, **kwargs):
        raise AssertionError("the verdict solved a problem")

    monkeypatch.setattr(ThrowProblem, "solve", no_solve)
    with pytest.raises(InfeasibleThrow) as refusal:
        seed_line.plan(target, angle)
    monkeypatch.undo()
    low, high = refusal.value.feasible_angles
    assert not low <= angle <= high
    plan = seed_line.plan(target, 0.5 * (low + high) if high - low > 1e-3 else (low - 1e-3, high + 1e-3))
    assert plan.checks.landing_error < 1e-3


def test_the_verdict_refuses_only_what_no_search_plans(seed_line, monkeypatch):
    """Of random exact-angle requests on the seed's line, none the verdict refuses is planned by
    the search without the verdict, nor (the first few) by the slow multi-start reference."""
    rng = np.random.default_rng(4)
    refused = 0
    for _ in range(24):
        distance, heading, height = rng.uniform(0.4, 2.5), rng.uniform(-np.pi, np.pi), rng.uniform(-0.6, 0.6)
        target = np.array([distance * math.cos(heading), distance * math.sin(heading), height])
        angle = math.radians(rng.uniform(-80, -15))
        request = parse_approach_angle(angle)
        excluded = line.excludes(line.throws_to(seed_line, target, request))
        with monkeypatch.context() as patch:
            patch.setattr(line, "excludes", lambda *args: False)
            try:
                seed_line.plan(target, angle, diagnose=False)
                planned = True
            except InfeasibleThrow:
                planned = False
        assert not (excluded and planned), (target, angle)
        if excluded:
            refused += 1
            if refused <= 3:
                assert reference.exhaustive(seed_line, target, request, starts=16) is None
    assert refused >= 4
