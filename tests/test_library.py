"""The shipped start libraries: real solutions of the throw problem, found where they belong."""

import math

import numpy as np
import pytest

from tossopt import problem as pr
from tossopt.library import load_library
from tossopt.planner import get_planner


@pytest.fixture(scope="module")
def library():
    lib = load_library("iiwa7", "datasheet", "free")
    assert lib is not None and len(lib) > 500
    return lib


def _params(planner, key, heading=0.0):
    distance, height, angle = key
    target = np.array([distance * math.cos(heading), distance * math.sin(heading), height])
    return pr.parameters(target, math.tan(angle), math.tan(angle), **planner.release_settings)


def test_library_throws_and_their_mirror_images_solve_the_problem_at_their_keys(library):
    planner = get_planner()
    rng = np.random.default_rng(0)
    picks = rng.choice(len(library), 25, replace=False)
    mirrored = 0
    for i in picks:
        params = _params(planner, library.keys[i])
        assert planner.problem.violation(library.solutions[i], params, exact_angle=True) < 1e-6
        if library.has_mirrored(i):
            mirrored += 1
            assert planner.problem.violation(library.mirrored[i], params, exact_angle=True) < 1e-6
            assert np.allclose(library.mirrored[i], pr.mirrored(library.solutions[i]), atol=1e-3)
    assert mirrored >= 10  # the sample's images were checked above
    # Most throws have their image (A1's range needs it for about half the headings).
    assert np.mean([library.has_mirrored(i) for i in range(len(library))]) > 0.8


def test_farthest_gives_the_longest_throws_of_the_nearest_cell(library):
    height, angle = 0.1, math.radians(-44.0)
    picks = library.farthest(height, angle, count=3)
    cell = library.keys[picks[0], 1:]
    assert cell == pytest.approx([0.0, math.radians(-45.0)])
    same = np.flatnonzero(np.all(np.isclose(library.keys[:, 1:], cell), axis=1))
    assert library.keys[picks[0], 0] == pytest.approx(library.keys[same, 0].max())
    assert list(library.keys[picks, 0]) == sorted(library.keys[picks, 0], reverse=True)


def test_a_request_near_a_library_throw_is_solved_by_newtons_method_from_it(library):
    planner = get_planner()
    i = library.nearest(2.0, 0.0, math.radians(-45.0), count=1)[0]
    distance, height, angle = library.keys[i]
    heading = math.radians(100.0)
    target = ((distance + 0.03) * math.cos(heading), (distance + 0.03) * math.sin(heading), height + 0.02)
    plan = planner.plan(target, angle)
    assert plan.solver.start.startswith("library")
    assert plan.solver.status.startswith("Newton")


def test_a_request_far_beyond_the_librarys_throws_is_refused_within_a_second_saying_why(library):
    import time

    import tossopt

    assert not library.covers(5.0, 0.0, math.radians(-45.0))
    assert library.covers(2.0, 0.1, math.radians(-44.0))
    get_planner().plan((1.5, 0.3, 0.0), math.radians(-45.0))  # the planner is built and warm
    start = time.perf_counter()
    with pytest.raises(tossopt.InfeasibleThrow) as err:
        tossopt.plan((4.0, 3.0, 0.0), math.radians(-45.0))
    assert time.perf_counter() - start < 1.0
    assert err.value.reason.startswith("too far")
    assert 3.0 < err.value.max_distance < 3.5


@pytest.mark.parametrize("config", [("iiwa7", "datasheet", "free"), ("iiwa7", "seed", "free"),
                                    ("iiwa14", "datasheet", "free")])
def test_the_grid_lookups_agree_with_the_searches_they_shortcut(config):
    """The nearest entry as a grid lookup (each coordinate rounded to the grid) and the farthest
    throw of the nearest cell, against the kd-tree search and the scan over the cells, at random
    requests inside and around the grid, on it and halfway between its points."""
    lib = load_library(*config)
    assert lib._lattice is not None
    origin, steps, _ = lib._lattice
    rng = np.random.default_rng(3)
    low, high = lib.keys.min(axis=0) - [0.5, 0.6, 0.3], lib.keys.max(axis=0) + [0.5, 0.6, 0.3]
    shortcuts = 0
    for k in range(3000):
        request = rng.uniform(low, high)
        if k % 3 == 0:
            request[1:] = lib.keys[rng.integers(len(lib)), 1:]  # on a grid height and angle
        if k % 7 == 0:
            request[0] = origin[0] + (rng.integers(0, 20) + 0.5) * steps[0]  # halfway: two nearest
        scaled = np.linalg.norm((lib.keys - request) * np.array([1.0, 2.0, 1.0 / math.radians(30.0)]), axis=1)
        assert lib.nearest(*request, count=1) == [int(np.lexsort((np.arange(len(lib)), scaled))[0])]
        assert lib.nearest(*request, count=1) == lib.nearest(*request, count=5)[:1]
        cell = lib._farthest_at_cell(request[1], request[2])
        if cell is not None:
            shortcuts += 1
            assert cell == lib.farthest(request[1], request[2], count=1)[0]
        assert lib.covers(*request) == _covers_by_scan(lib, *request)
    assert shortcuts > 1000


def _covers_by_scan(lib, distance, height, angle):
    """:meth:`StartLibrary.covers` (its default margins) through the scan over the cells."""
    far = lib.farthest(height, angle, count=1)[0]
    d, h, a = lib.keys[far]
    return abs(h - height) <= 0.15 and abs(a - angle) <= math.radians(5.0) and distance <= d + 0.15
