"""The atlas of the release table: which rows throw where, kept on disk, and what it changes."""

import contextlib
import math
import time

import numpy as np

from tossopt.errors import InfeasibleThrow
from tossopt.planning import atlas, reach, starts
from tossopt.planning.atlas import Atlas
from tossopt.planning.planner import Planner
from tossopt.planning.reach import Reach, ReachMap
from tossopt.robot import load_robot
from tossopt.validation import parse_approach_angle


def _around(book: Atlas, distance: float, height: float, angle: float) -> None:
    """Solve the nodes around one exact-angle request (as a completion would)."""
    i_d, i_h = math.floor(distance / atlas.DISTANCE_STEP), math.floor(height / reach.HEIGHT_STEP)
    i_a = math.floor((angle - math.radians(-85.0)) / reach.ANGLE_STEP)
    for key in [(d, h, a) for d in (i_d, i_d + 1) for h in (i_h, i_h + 1) for a in (i_a, i_a + 1)]:
        book.node(*key)


def test_the_candidates_around_a_request_hold_a_throw_where_the_whole_table_has_one(planner):
    """Where the whole table has a throw within its bounds, the atlas's candidates around the
    request nearly always have one too (the search falls back on the whole table where they
    have none)."""
    book = Atlas(planner.table, None)
    rng = np.random.default_rng(7)
    requests = [(rng.uniform(0.7, 1.5), rng.uniform(-0.3, 0.5), math.radians(rng.uniform(-60, -30)))
                for _ in range(40)]
    assert book.rows(1.2, 0.1, parse_approach_angle(requests[0][2])) is None  # not complete: the whole table
    for distance, height, angle in requests:
        _around(book, distance, height, angle)
    book.is_complete = True
    whole_has = both = 0
    for distance, height, angle in requests:
        rows = book.rows(distance, height, parse_approach_angle(angle))
        assert rows is not None and 0 < rows.size <= 8 * atlas.CANDIDATES
        whole = planner.table.score(distance, height, 0.4, np.array([angle]), count=8)
        some = planner.table.score(distance, height, 0.4, np.array([angle]), count=8, rows=rows)
        assert set(some.index.tolist()) <= set(rows.tolist())
        if whole.violation[0] <= 0:
            whole_has += 1
            if some.violation[0] <= 0:
                both += 1
                assert some.peak[0] <= 1.0
    assert whole_has >= 10 and both >= 0.8 * whole_has


def test_a_complete_atlas_is_kept_on_disk_and_a_corrupt_or_foreign_one_ignored(planner, cache):
    fingerprint = planner.problem.fingerprint()
    first = Atlas(planner.table, fingerprint)
    _around(first, 1.5, 0.0, math.radians(-45.0))
    first.is_complete = True
    first._save()
    files = list(cache.glob("atlas-*.npz"))
    assert len(files) == 1 and fingerprint in files[0].name and planner.table.fingerprint in files[0].name
    again = Atlas(planner.table, fingerprint)
    assert again.is_complete and set(again._nodes) == set(first._nodes)
    for key, rows in first._nodes.items():
        assert np.array_equal(again._nodes[key], rows)
    files[0].write_bytes(b"not an atlas")
    assert not Atlas(planner.table, fingerprint).is_complete
    np.savez(files[0], keys=np.zeros((1, 3), int), rows=np.full((1, atlas.CANDIDATES), 10**6), throws=[True],
             complete=True)
    assert not Atlas(planner.table, fingerprint).is_complete  # rows of another (larger) table


def test_the_table_takes_a_complete_maps_throws_and_its_atlas_is_of_that_table(cache):
    planner = Planner(load_robot("iiwa7"), table_size=256)
    plain = planner.table
    assert planner.atlas.table is plain
    found = planner.plan((1.6, 0.3, 0.0), math.radians(-45.0))
    known = ReachMap(planner)
    known._corners = {(0, 8): Reach(1.6, found.solution.copy())}
    known.is_complete = True
    planner.reach_map = known
    table = planner.table
    assert len(table) == len(plain) + 1 and table.fingerprint != plain.fingerprint
    q = found.solution[planner.problem.layout["q"]]
    assert np.allclose(table.q[-1, 1:], q[1:]) and table.q[-1, 0] == 0.0
    assert planner.atlas.table is table and planner.table is table  # built once


def test_a_planner_plans_the_same_requests_from_its_candidates_first(planner):
    rng = np.random.default_rng(11)
    requests = []
    while len(requests) < 4:  # requests the whole table has a throw within its bounds for
        distance, heading = rng.uniform(0.7, 1.5), rng.uniform(-math.pi, math.pi)
        target = np.array([distance * math.cos(heading), distance * math.sin(heading), rng.uniform(-0.3, 0.5)])
        angle = math.radians(rng.uniform(-60, -30))
        if starts.table_starts(planner, target, parse_approach_angle(angle), 1)[0].source == "table":
            requests.append((target, angle))
    book = Atlas(planner.table, None)
    for target, angle in requests:
        _around(book, math.hypot(*target[:2]), target[2], angle)
    book.is_complete = True
    quick = [starts.candidate_starts(_WithAtlas(planner, book), t, parse_approach_angle(a)) for t, a in requests]
    assert sum(bool(q) for q in quick) >= 3
    assert all(s.source == "table" and s.row is not None for q in quick for s in q)
    plain = [planner.plan(t, a) for t, a in requests]
    planner._tables = (planner.table, book, planner._prepared()[2])
    try:
        first = [planner.plan(t, a) for t, a in requests]
    finally:
        planner._tables = None
    for a, b in zip(plain, first):
        assert np.linalg.norm(a.landing - b.landing) < 1e-3 and b.solver.start == "table"


class _WithAtlas:
    """A planner whose atlas is the given one."""

    def __init__(self, planner, book):
        self._planner, self.atlas = planner, book

    def __getattr__(self, name):
        return getattr(self._planner, name)


def test_the_first_request_prepares_the_map_and_the_atlas_in_the_background(cache, monkeypatch):
    monkeypatch.setenv(reach.MAP_MODE, "background")
    monkeypatch.setattr(reach, "_ANGLES", 2)
    monkeypatch.setattr(reach, "MAP_ROWS", 0)
    monkeypatch.setattr(atlas, "_ANGLES", 2)
    monkeypatch.setattr(atlas, "MAP_ROWS", 0)
    monkeypatch.setattr(atlas, "MAX_DISTANCE", 1.0)
    planner = Planner(load_robot("iiwa7"), table_size=256)
    with contextlib.suppress(InfeasibleThrow):  # (a small map's angles: the first request starts it)
        planner.plan((0.8, 0.1, 0.0), math.radians(-82.0))
    deadline = time.time() + 120
    while not planner.atlas.is_complete and time.time() < deadline:
        time.sleep(0.2)
    assert planner.reach_map.is_complete and planner.atlas.is_complete
    assert list(cache.glob("reach-*.npz")) and list(cache.glob("atlas-*.npz"))
    assert planner.atlas.table is planner.table and len(planner.table) > 0


def test_a_preparation_in_the_background_is_stopped_and_joined_at_exit(cache, monkeypatch):
    import threading

    monkeypatch.setenv(reach.MAP_MODE, "background")
    planner = Planner(load_robot("iiwa7"), table_size=256)
    planner.plan((1.2, 0.2, 0.0), math.radians(-45.0))
    assert any(thread.name == "tossopt prepare" for thread in threading.enumerate())
    reach._stop_all()  # (what runs at exit)
    assert not any(thread.name == "tossopt prepare" for thread in threading.enumerate())
    assert not planner.reach_map.is_complete and list(cache.glob("reach-*.npz"))  # (the corners done kept)


def test_lazy_mode_prepares_nothing(cache, monkeypatch):
    monkeypatch.setenv(reach.MAP_MODE, "lazy")
    planner = Planner(load_robot("iiwa7"), table_size=256)
    planner.plan((1.2, 0.2, 0.0), math.radians(-45.0))
    time.sleep(0.5)
    assert not planner.reach_map.is_complete and not planner.atlas.is_complete
    assert not list(cache.glob("atlas-*.npz"))


def test_tossopt_prepare_completes_the_map_and_the_atlas_once(cache, monkeypatch, capsys):
    from tossopt.cli import main
    from tossopt.planning import planner as planning

    monkeypatch.setenv(reach.MAP_MODE, "lazy")  # (kept in the cache, not prepared in the background)
    for module in (reach, atlas):
        monkeypatch.setattr(module, "_ANGLES", 2)
        monkeypatch.setattr(module, "MAP_ROWS", 0)
    monkeypatch.setattr(atlas, "MAX_DISTANCE", 1.0)
    monkeypatch.setattr(planning, "_build_planner", planning._build_planner.__wrapped__)  # planners of this cache
    assert main(["prepare", "--robot", "iiwa7"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert [line.split(": ")[1].split(" ")[0] for line in out] == ["reach", "atlas"]
    assert all("completed in" in line for line in out)
    assert list(cache.glob("reach-*.npz")) and list(cache.glob("atlas-*.npz"))
    assert main(["prepare", "--robot", "iiwa7"]) == 0
    assert all("in the cache already" in line for line in capsys.readouterr().out.splitlines())


def test_off_mode_reads_nothing_from_the_cache(cache, monkeypatch):
    monkeypatch.setenv(reach.MAP_MODE, "lazy")
    kept = Planner(load_robot("iiwa7"), table_size=256)
    known = kept.reach_map
    known._corners = {(0, 8): Reach(1.0)}
    known.is_complete = True
    known._save()
    assert Planner(load_robot("iiwa7"), table_size=256).reach_map.is_complete
    monkeypatch.setenv(reach.MAP_MODE, "off")
    fresh = Planner(load_robot("iiwa7"), table_size=256)
    assert not fresh.reach_map.is_complete and not fresh.reach_map._corners


def test_a_requests_table_starts_come_from_distinct_configurations(cache):
    """Near-copies of a configuration (the reach map's throws at neighbouring corners) give a
    request one start between them, so they do not crowd out the other rows."""
    planner = Planner(load_robot("iiwa7"), table_size=256)
    target, request = np.array([1.5, 0.2, 0.0]), parse_approach_angle(math.radians(-45.0))
    first = starts.table_starts(planner, target, request, 8)
    best = planner.table.q[first[0].row]
    copies = best + np.r_[0.0, np.full(planner.robot.nq - 1, 0.01)] * np.arange(1, 4)[:, None]
    known = ReachMap(planner)
    known._corners = {(0, k): Reach(1.0, np.r_[q, np.zeros(planner.problem.size - q.size)])
                      for k, q in enumerate(copies)}
    known.is_complete = True
    planner.reach_map = known
    again = starts.table_starts(planner, target, request, 8)
    q = np.array([planner.table.q[s.row, 1:] for s in again])
    gaps = np.max(np.abs(q[:, None] - q[None]), axis=-1) + np.eye(len(q))
    assert len(again) == 8 and gaps.min() >= starts.DISTINCT
    cluster = {first[0].row, *range(len(planner.table) - 3, len(planner.table))}  # the copies are the last rows
    assert sum(s.row in cluster for s in again) == 1
    assert [s.row for s in again if s.row not in cluster] == [s.row for s in first[1:]]
