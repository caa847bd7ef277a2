"""One shared planner called from eight threads at once answers as it does one call at a time.

The requests (seeded) span the iiwa 7's datasheet domain: 0.4–3.3 m from the base axis, any
heading, heights −1..1 m, exact angles, angle ranges and ``None``, so plans and refusals (with
their diagnosis solves) both run concurrently; on the free stroke and on the seed's line. Each
thread's answers are compared with a sequential run of the same requests: the same ``solution``
array bit for bit, or a refusal.
About two minutes (the refusals' diagnosis solves dominate), hence ``slow``.
"""

from __future__ import annotations

import math
import threading
import traceback

import numpy as np
import pytest

from tossopt.errors import InfeasibleThrow
from tossopt.planning.planner import Planner, get_planner
from tossopt.robot import load_robot

THREADS = 8
PER_THREAD = 10


def _requests() -> list[tuple[np.ndarray, float | tuple[float, float] | None]]:
    rng = np.random.default_rng(20)
    requests = []
    for i in range(THREADS * PER_THREAD):
        distance, heading = rng.uniform(0.4, 3.3), rng.uniform(-math.pi, math.pi)
        target = np.array([distance * math.cos(heading), distance * math.sin(heading), rng.uniform(-1.0, 1.0)])
        angle: float | tuple[float, float] | None = None
        if i % 3 == 0:
            angle = math.radians(rng.uniform(-80.0, -15.0))
        elif i % 3 == 1:
            width = rng.uniform(10.0, 40.0)
            low = rng.uniform(-85.0, -5.0 - width)
            angle = (math.radians(low), math.radians(low + width))
        requests.append((target, angle))
    return requests


def _answer(planner, target, angle) -> tuple[str, object]:
    try:
        return "plan", np.array(planner.plan(target, angle).solution)
    except InfeasibleThrow:
        return "refused", None


pytestmark = pytest.mark.slow


@pytest.fixture(scope="module", params=["free", "seed"])
def runs(request):
    """The free stroke's planner, answering one at a time first; the seed's line, a planner of its
    own answering from the threads first (they build its line's family at once, :mod:`.line`)."""
    if request.param == "free":
        planner = get_planner("iiwa7", "datasheet", "free")
    else:
        planner = Planner(load_robot("iiwa7"), stroke="seed")
    requests = _requests()
    sequential = [_answer(planner, target, angle) for target, angle in requests] if request.param == "free" else []
    threaded: list[tuple[str, object] | None] = [None] * len(requests)
    crashes: list[str] = []
    barrier = threading.Barrier(THREADS)

    def work(k: int) -> None:
        barrier.wait()
        for i in range(k, len(requests), THREADS):
            try:
                threaded[i] = _answer(planner, *requests[i])
            except Exception:  # noqa: BLE001 - any other error fails the test, with its traceback
                crashes.append(traceback.format_exc())

    workers = [threading.Thread(target=work, args=(k,)) for k in range(THREADS)]
    for w in workers:
        w.start()
    for w in workers:
        w.join()
    if not sequential:
        sequential = [_answer(planner, target, angle) for target, angle in requests]
    return requests, sequential, threaded, crashes


def test_the_requests_give_both_plans_and_refusals(runs):
    _, sequential, _, _ = runs
    kinds = {kind for kind, _ in sequential}
    assert kinds == {"plan", "refused"}


def test_eight_threads_through_one_planner_raise_nothing_but_refusals(runs):
    _, _, threaded, crashes = runs
    assert not crashes, crashes[0]
    assert all(answer is not None for answer in threaded)


def test_eight_threads_through_one_planner_answer_exactly_as_one_at_a_time(runs):
    requests, sequential, threaded, _ = runs
    differ = []
    for (target, angle), a, b in zip(requests, sequential, threaded):
        if b is None or a[0] != b[0] or (a[0] == "plan" and not np.array_equal(a[1], b[1])):
            differ.append((tuple(target.round(4)), angle, a[0], None if b is None else b[0]))
    assert not differ, f"{len(differ)} of {len(requests)} answers differ, first: {differ[0]}"
