"""The reach map: completed once, kept on disk, and the quick refusals it gives."""

import math
import time

import numpy as np
import pytest

import tossopt
from tossopt.planning import reach, search
from tossopt.planning.planner import Planner
from tossopt.planning.reach import Reach, ReachMap
from tossopt.robot import load_robot


@pytest.fixture()
def small_map(monkeypatch):
    """A map of three angles at two heights (0 and 0.25 m): the whole completion in seconds."""
    monkeypatch.setattr(reach, "_ANGLES", 3)
    monkeypatch.setattr(reach, "MAP_ROWS", 1)


def test_a_completed_map_is_kept_on_disk_and_loaded_by_the_next_planner(planner, cache, small_map):
    fingerprint = planner.problem.fingerprint()
    first = ReachMap(planner, fingerprint)
    assert not first.is_complete
    first.complete()
    assert first.is_complete
    files = list(cache.glob("reach-*.npz"))
    assert len(files) == 1 and fingerprint in files[0].name
    again = ReachMap(planner, fingerprint)
    assert again.is_complete
    for key in [(h, a) for h in (0, 1) for a in range(3)]:
        assert again.corner(*key).distance == pytest.approx(first.corner(*key).distance)
    solved = again.corner(0, 2)
    assert solved.distance > 0 and solved.solution is not None and solved.multipliers is not None


def test_the_completed_map_sweep_never_shortens_a_corner(planner, cache, small_map):
    lazy = ReachMap(planner)  # not on disk
    cold = {key: lazy.corner(*key).distance for key in [(h, a) for h in (0, 1) for a in range(3)]}
    lazy.complete()
    for key, distance in cold.items():
        assert lazy.corner(*key).distance >= distance - 1e-9


def test_a_corrupt_or_foreign_map_file_is_ignored(planner, cache, small_map):
    fingerprint = planner.problem.fingerprint()
    path = cache / f"reach-{reach.MAP_VERSION}-{fingerprint}.npz"
    path.write_bytes(b"not a map")
    assert not ReachMap(planner, fingerprint).is_complete
    np.savez(path, keys=np.zeros((1, 2), int), distance=[1.0], solved=[True], x=np.zeros((1, 3)),
             lam_x=np.zeros((1, 3)), lam_g=np.zeros((1, 2)), complete=True)
    foreign = ReachMap(planner, fingerprint)
    assert not foreign.is_complete and foreign.corners(0.1, search.ANY_ANGLE, solve=False) is None


def test_a_fingerprint_changes_with_the_limits(planner):
    relaxed = Planner(load_robot("iiwa7", "seed"))
    assert planner.problem.fingerprint() != relaxed.problem.fingerprint()
    assert planner.problem.fingerprint() == Planner(load_robot("iiwa7")).problem.fingerprint()


def _known_map(planner, distance):
    """A map whose every corner (near the heights the tests use) reaches ``distance`` with the
    farthest throw solved at 0 m, -45°."""
    found = reach.solve(planner, 0.0, 0.0, tossopt.validation.parse_approach_angle(math.radians(-45)))
    known = ReachMap(planner)
    for h in range(-2, 3):
        for a in range(reach._ANGLES):
            known._corners[(h, a)] = Reach(distance, found.solution, found.multipliers)
    known.is_complete = True
    return known


def test_a_target_beyond_the_completed_map_is_refused_without_trying_the_table(planner, monkeypatch):
    monkeypatch.setattr(planner, "reach_map", _known_map(planner, 3.0))
    runs = []
    monkeypatch.setattr(search, "run", lambda *a, **k: runs.append(1))
    started = time.perf_counter()
    with pytest.raises(tossopt.InfeasibleThrow) as info:
        planner.plan((4.5, 0.3, 0.1), math.radians(-45))
    assert runs == [], "the table's throws were tried"
    assert "too far" in str(info.value) and 3.0 < info.value.max_distance < 4.5
    assert time.perf_counter() - started < 5.0


def test_a_map_that_falls_short_does_not_refuse_what_the_table_throws(planner, monkeypatch):
    # Every corner says 0.5 m; the table has throws within every bound to 1.5 m: it plans.
    monkeypatch.setattr(planner, "reach_map", _known_map(planner, 0.5))
    found = planner.plan((1.5, 0.2, 0.0), math.radians(-45))
    assert np.linalg.norm(found.landing - np.array([1.5, 0.2, 0.0])) < 1e-3
