"""Which of the release table's configurations throw where: the table's best rows per cell.

The base joint only turns a throw, so which of the table's configurations throw best to a
target depends on its distance from the base axis, its height and the approach angle alone,
and changes little between neighbours. The atlas keeps, at the nodes of a grid of
:data:`DISTANCE_STEP` × :data:`.reach.HEIGHT_STEP` × :data:`.reach.ANGLE_STEP`, the rows of the
table's best :data:`CANDIDATES` throws there (by the table's score without its release-timing
term, :data:`.table.TIMING_WEIGHT`: those within every bound it scores first, the gentlest of
them next). A request is first scored on the rows of the nodes around it only (a few hundred
of the table's thousands; :func:`.starts.candidate_starts`); where none of them throws within
the table's bounds, or none of their throws plans, the whole table is scored as before. So
the atlas changes which start comes first and how fast, not what the search can find.

Made once per machine, after the reach map (:func:`prepare`; the table then holds the map's
throws too, see :attr:`tossopt.planning.planner.Planner.table`): every height from 0 up and
down to the first without a throw within the table's bounds, every angle, every distance out
to :data:`EMPTY_RUN` nodes past the last with one. Kept on disk beside the reach map, keyed by the problem's
fingerprint and the table's; until it is complete, every request scores the whole table.
"""

from __future__ import annotations

import contextlib
import math
import os
import threading
import weakref
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from ..codegen import cache_dir
from ..validation import AngleRequest
from .reach import ANGLE_STEP, EMPTY_ROWS, HEIGHT_STEP, MAP_MODE, MAP_ROWS, stop_at_exit

if TYPE_CHECKING:
    from .table import ReleaseTable

DISTANCE_STEP = 0.1
"""Distance spacing [m] of the atlas's nodes."""
CANDIDATES = 16
"""Table rows kept per node (distinct configurations, best first)."""
EMPTY_RUN = 3
"""Nodes without a throw within the table's bounds, past the last with one, that end a distance column."""
MAX_DISTANCE = 8.0
"""Farthest node [m] of a column (of the first, while no node has a throw yet)."""
ATLAS_VERSION = 2
"""Part of the cached atlas's name: an atlas made by other rules (or constants) is made again."""
_LOW_ANGLE = math.radians(-85.0)
_ANGLES = round(math.radians(80.0) / ANGLE_STEP) + 1


class Atlas:
    """The best rows of ``table`` at the grid's nodes (see the module's docstring), for a problem
    (``robust``: throws robust to the release instant) kept on disk when ``fingerprint`` names it."""

    def __init__(self, table: ReleaseTable, fingerprint: str | None, *, robust: bool = False) -> None:
        self.table, self._robust = table, robust
        self._nodes: dict[tuple[int, int, int], np.ndarray] = {}
        self._throws: set[tuple[int, int, int]] = set()  # the nodes with a throw within the table's bounds
        self._path = None if fingerprint is None else \
            cache_dir() / f"atlas-{ATLAS_VERSION}-{fingerprint}-{table.fingerprint}.npz"
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self.is_complete = False
        self._load()

    # -- asking it ---------------------------------------------------------------------------------
    def rows(self, distance: float, height: float, request: AngleRequest) -> np.ndarray | None:
        """The table rows kept at the nodes around the request (the two distances and heights
        that bracket it, the angles of its range or the two that bracket an exact one);
        ``None`` until the atlas is complete, or where those nodes keep none."""
        if not self.is_complete:
            return None
        i_d, i_h = math.floor(distance / DISTANCE_STEP), math.floor(height / HEIGHT_STEP)
        position = (np.clip(np.array(request.bounds), _LOW_ANGLE, math.radians(-5.0)) - _LOW_ANGLE) / ANGLE_STEP
        low, high = math.floor(position[0] + 1e-9), math.ceil(position[1] - 1e-9)
        angles = range(max(low, 0), min(max(high, low + 1), _ANGLES - 1) + 1)
        found = [self._nodes.get((d, h, a)) for d in (i_d, i_d + 1) for h in (i_h, i_h + 1) for a in angles]
        kept = [rows for rows in found if rows is not None and rows.size]
        return np.unique(np.concatenate(kept)) if kept else None

    # -- making it ---------------------------------------------------------------------------------
    def node(self, i_distance: int, i_height: int, i_angle: int) -> bool:
        """Solve a node (once): keep the rows of its best throws, best first (within the table's
        bounds or not: a request between nodes may be within them where a node is not); whether
        its best is within them."""
        key = (i_distance, i_height, i_angle)
        if key not in self._nodes:
            angle = np.array([_LOW_ANGLE + i_angle * ANGLE_STEP])
            scored = self.table.score(i_distance * DISTANCE_STEP, i_height * HEIGHT_STEP, 0.0, angle,
                                      count=4 * CANDIDATES, robust=self._robust, timing_weight=0.0)
            rows = np.array(list(dict.fromkeys(int(r) for r in scored.index))[:CANDIDATES], np.int32)
            with self._lock:
                self._nodes[key] = rows
                if len(scored) and scored.feasible[0]:
                    self._throws.add(key)
        return key in self._throws

    def complete(self, *, progress: Callable[[int], None] | None = None) -> None:
        """Solve every node (see the module's docstring); ``progress(nodes so far)`` after each
        height. Kept on disk: later processes load it."""
        if self.is_complete:
            return
        if self.table.direction is not None:  # a fixed line's table is small: always scored whole
            self.is_complete = True
            return
        if self._complete_nodes(progress):
            self.is_complete = True
            self._save()

    def _complete_nodes(self, progress: Callable[[int], None] | None) -> bool:
        """Every node of the atlas solved (False if stopped first)."""
        seen = False
        for heights in (range(0, MAP_ROWS + 1), range(-1, -MAP_ROWS - 1, -1)):
            empty = 0
            for i_height in heights:
                found = False
                for i_angle in range(_ANGLES):
                    column = self._column(i_height, i_angle)
                    if column is None:
                        return False
                    found |= column
                if progress is not None:
                    progress(len(self._nodes))
                self._save(complete=False)
                seen |= found
                empty = 0 if found else empty + 1
                if (empty and seen) or empty >= EMPTY_ROWS:
                    break
        return True

    def _column(self, i_height: int, i_angle: int) -> bool | None:
        """The nodes of one height and angle out to :data:`EMPTY_RUN` past the last with a throw
        within the table's bounds (in a column without any, that far past the farthest such node
        yet): whether any has one (``None`` if stopped)."""
        last, i_distance = None, 1
        farthest = max((key[0] for key in self._throws), default=None)
        end = MAX_DISTANCE if farthest is None else (farthest + EMPTY_RUN) * DISTANCE_STEP
        while i_distance * DISTANCE_STEP <= (MAX_DISTANCE if last is not None else end):
            if self._stop.is_set():
                return None
            if self.node(i_distance, i_height, i_angle):
                last = i_distance
            elif last is not None and i_distance - last >= EMPTY_RUN:
                break
            i_distance += 1
        return last is not None

    def stop(self) -> None:
        """Stop a completion (after the node in progress; the heights done are kept)."""
        self._stop.set()

    # -- on disk -------------------------------------------------------------------------------------
    def _load(self) -> None:
        """The nodes on disk (a corrupt or foreign file is ignored)."""
        path = self._path
        if path is None:
            return
        with contextlib.suppress(OSError, ValueError, KeyError, EOFError):
            with np.load(path) as data:
                keys, rows, throws, complete = data["keys"], data["rows"], data["throws"], bool(data["complete"])
            if keys.ndim != 2 or keys.shape[1] != 3 or rows.shape != (keys.shape[0], CANDIDATES) \
                    or throws.shape != (keys.shape[0],):
                return
            if rows.size and (rows.max() >= len(self.table) or rows.min() < -1):
                return
            with self._lock:
                for key, kept, throw in zip(keys, rows, throws):
                    node = (int(key[0]), int(key[1]), int(key[2]))
                    self._nodes.setdefault(node, kept[kept >= 0].astype(np.int32))
                    if throw:
                        self._throws.add(node)
                self.is_complete |= complete

    def _save(self, complete: bool | None = None) -> None:
        """Write the nodes (``complete``: whether the atlas is, default its state)."""
        path = self._path
        if path is None:
            return
        with self._lock:
            keys = sorted(self._nodes)
            rows = np.full((len(keys), CANDIDATES), -1, np.int32)
            for k, key in enumerate(keys):
                rows[k, :self._nodes[key].size] = self._nodes[key]
            throws = np.array([key in self._throws for key in keys], bool)
        with contextlib.suppress(OSError):
            path.parent.mkdir(parents=True, exist_ok=True)
            temporary = path.with_name(f"{path.name}.{os.getpid()}.{threading.get_ident()}.part.npz")
            np.savez(temporary, keys=np.array(keys, int).reshape(-1, 3), rows=rows, throws=throws,
                     complete=self.is_complete if complete is None else complete)
            os.replace(temporary, path)


# -- made once per machine ---------------------------------------------------------------------------
def prepare(planner: Any) -> None:
    """Complete a planner's reach map, then its atlas (of the table that, once the map is complete,
    holds the map's throws too: :attr:`tossopt.planning.planner.Planner.table`)."""
    planner.reach_map.complete()
    if planner.reach_map.is_complete:  # (not stopped)
        planner.atlas.complete()


class _Preparation:
    """:func:`prepare` of one planner in a background thread, stopped and joined at exit
    (:func:`.reach.stop_at_exit`): the map's corners and the atlas's heights done are kept."""

    def __init__(self, planner: Any) -> None:
        self._map = planner.reach_map
        self._atlas: Atlas | None = None
        self._stopped = threading.Event()
        self._thread = threading.Thread(target=self._run, args=(weakref.ref(planner),), daemon=True,
                                        name="tossopt prepare")

    def start(self) -> None:
        stop_at_exit(self)
        self._thread.start()

    def _run(self, planner_ref: weakref.ref[Any]) -> None:
        self._map.complete()
        planner = planner_ref()
        if planner is None or self._stopped.is_set() or not self._map.is_complete:
            return
        self._atlas = planner.atlas
        del planner
        if not self._stopped.is_set():
            self._atlas.complete()

    def stop(self, timeout: float | None = 10.0) -> None:
        """Stop the map's completion and the atlas's, then wait up to ``timeout`` [s] for the thread
        (its solve in progress)."""
        self._stopped.set()
        self._map.stop()
        if self._atlas is not None:
            self._atlas.stop()
        self._thread.join(timeout)


_STARTED: weakref.WeakSet[Any] = weakref.WeakSet()
_STARTED_LOCK = threading.Lock()


def prepare_in_background(planner: Any) -> None:
    """:func:`prepare` as :data:`.reach.MAP_MODE` says: in a background thread (once per planner;
    the default), now (``sync``), or not (``lazy``, ``off``)."""
    mode = os.environ.get(MAP_MODE, "background")
    with _STARTED_LOCK:
        if mode in ("lazy", "off") or planner in _STARTED:
            return
        _STARTED.add(planner)
    if mode == "sync":
        prepare(planner)
        return
    _Preparation(planner).start()
