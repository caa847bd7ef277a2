"""The plan checks in order: against independent evaluations, and from many threads at once."""

import contextlib
import math
import sys
from concurrent.futures import ThreadPoolExecutor

import pytest

import tossopt
from tossopt.checks import verify_plan
from tossopt.checks.release import exit_gaps
from tossopt.planning.settings import ProblemSettings


@pytest.fixture(scope="module")
def plans():
    targets = [((1.8, 0.6, 0.0), -0.785), ((2.2, -0.4, 0.2), math.radians(-50)), ((1.5, 1.1, -0.2), -0.7),
               ((2.5, 0.2, 0.1), math.radians(-40))]
    return [tossopt.plan(target, angle) for target, angle in targets]


@contextlib.contextmanager
def _often_switching():
    """Threads take turns between almost every two calls (to show a shared workspace if any)."""
    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    try:
        yield
    finally:
        sys.setswitchinterval(interval)


def _verify(plan):
    return verify_plan(plan.robot, plan.trajectory, plan.target, plan.requested_angle, ProblemSettings())


def test_eight_threads_verifying_the_same_plans_get_the_sequential_checks(plans):
    sequential = [_verify(plan).to_dict() for plan in plans]
    with _often_switching(), ThreadPoolExecutor(8) as pool:
        threaded = list(pool.map(lambda plan: _verify(plan).to_dict(), plans * 16))
    assert threaded == sequential * 16


def test_eight_threads_on_a_robot_seen_for_the_first_time_build_its_checks_once():
    """The checks' compiled functions and collision model are built on a robot's first check; eight
    threads asking at once share one of each and agree with a later sequential check."""
    plan = tossopt.plan((1.8, 0.6, 0.0), -0.785)
    robot = plan.robot.__class__(**{k: getattr(plan.robot, k) for k in (
        "name", "model", "full_model", "object_frame", "limits", "ball", "urdf_path", "gripper")})
    request = plan.requested_angle

    def check(_):
        return verify_plan(robot, plan.trajectory, plan.target, request, ProblemSettings()).to_dict()

    with _often_switching(), ThreadPoolExecutor(8) as pool:
        threaded = list(pool.map(check, range(8)))
    assert threaded == [check(0)] * 8
    assert exit_gaps(robot) is exit_gaps(robot)
