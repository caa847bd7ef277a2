"""How far the robot throws: the reach problem, and a map of it over height and approach angle.

The reach problem is the throw problem with the target's distance along a heading set free and
maximised (IPOPT; a local optimum, so every figure is the distance of a throw that exists).
The base joint only turns a throw, so the reach does not depend on the heading (but for the
base joint's range, which the solve at the request's heading respects). :class:`ReachMap`
keeps the reach at the corners of cells of :data:`HEIGHT_STEP` × :data:`ANGLE_STEP`; a target
beyond :data:`BEYOND` times the reach its cell's corners give at its height and angle is
refused from the reach solved there, warm-started from the farthest corner, without trying
the table's throws (which would all fail, slowly), unless the table has a throw that meets
every bound it scores (a corner is a local optimum: it may fall short).

The map is completed once per machine (:meth:`ReachMap.complete`: every corner from height 0 up
and down to the first height without a throw, then each corner solved again from its
neighbours' throws where they reach farther) and cached on disk beside the compiled code
(``$TOSSOPT_CACHE``), keyed by a fingerprint of the problem. By default a planner's first
request starts completing it, and then the release table's atlas (:func:`.atlas.prepare`), in
a background thread (:data:`MAP_MODE`); until it is complete, the corners a refusal needs are
solved when it needs them, and kept.
"""

from __future__ import annotations

import atexit
import contextlib
import math
import os
import threading
import weakref
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..codegen import cache_dir
from ..validation import AngleRequest
from .problem import parameters
from .starts import scored_angles, start_vector, turned

if TYPE_CHECKING:
    from .starts import PlannerParts

HEIGHT_STEP = 0.25
"""Height spacing [m] of the map's corners."""
ANGLE_STEP = math.radians(5.0)
"""Approach-angle spacing [rad] of the map's corners (from −85° to −5°)."""
BEYOND_ANY_ANGLE = 1.1
"""... and, for a request that is refused at any angle too, farther than this share of the map's
reach at any angle there (a refusal says that no angle was found: the searches at any angle
to the target itself find throws the reach problem at any angle misses, so a margin)."""
BEYOND = 0.97
"""A target farther than this share of the reach its cell's corners give at its height and angle
(interpolated) is refused from the reach solved there (if beyond that too, and the table has no
throw within its bounds): the interpolation errs by a few per cent either way."""
PROBES = (0.75, 1.25, 1.75, 2.25, 2.75, 3.25, 4.0, 5.0, 6.5, 8.0)
"""Distances [m] at which the table is asked for throws before a reach solve from the farthest."""
MAX_ITER = 250
"""IPOPT's iteration cap of one reach solve (it converges slowly; a feasible point counts)."""
WARM_ITER = 60
"""... of a reach solve warm-started from a corner of the map."""
MAP_ROWS = 16
"""Heights (of :data:`HEIGHT_STEP`) the complete map spans at most each way from 0 (±4 m); it stops
at the first height where no corner has a throw."""
EMPTY_ROWS = 4
"""Heights without a throw the complete map tries each way before it gives up, where it has found
none yet (past a height with throws, the first without one ends that direction)."""
SWEEPS = 3
"""Passes of the complete map in which each corner is solved again from a neighbour that reaches
farther (a local optimum seldom survives its neighbours' throws: one pass moved most)."""
MAP_MODE = "TOSSOPT_REACH_MAP"
"""Environment variable: ``background`` (default) completes the map and the atlas in a thread
from a planner's first request on; ``sync`` completes them at the first request; ``lazy`` solves
only the corners refusals need (and the table is scored whole until the atlas is complete);
``off``: as ``lazy``, and nothing is read from or kept in the cache (a planner as on a fresh
machine, whatever this one has prepared: the tests' mode)."""
MAP_VERSION = 1
"""Part of the cached map's name: a map made by other rules (or constants) is made again."""
_ANGLES = round(math.radians(80.0) / ANGLE_STEP) + 1


@dataclass(frozen=True)
class Reach:
    """The farthest throw found at a heading, height and angle request: its distance [m] (0 if
    none), its solution vector and multipliers (``None`` if none)."""

    distance: float
    solution: np.ndarray | None = None
    multipliers: dict[str, np.ndarray] | None = None


def solve(planner: PlannerParts, heading: float, height: float, request: AngleRequest, *,
          warm: Reach | None = None, warm_heading: float = 0.0, fallback: bool = True) -> Reach:
    """The reach at ``heading`` [rad] and ``height`` [m]: from ``warm`` (a reach solved at
    ``warm_heading``, nearby) if given, else from the table's best throws at the farthest of
    :data:`PROBES` where it has some (and at the next one out); a warm start that fails is
    followed by the table's (unless not ``fallback``)."""
    problem, layout = planner.problem, planner.problem.layout
    params = parameters(np.array([0.0, 0.0, height]), request.tan_low, request.tan_high, heading=heading,
                        objective="reach", settings=problem.settings)
    starts: list[tuple[np.ndarray, dict[str, np.ndarray] | None]] = []
    if warm is not None and warm.solution is not None:
        starts.append((turned(planner, warm.solution, warm_heading, heading), warm.multipliers))
    else:
        angles = scored_angles(request)
        feasible: list[np.ndarray] = []
        beyond: list[np.ndarray] = []
        for distance in PROBES:
            scored = planner.table.score(distance, height, heading, angles, count=4, robust=problem.robust)
            if not len(scored):
                break
            throws = [start_vector(planner, scored, k) for k in range(len(scored))]
            for x in throws:
                x[layout["reach"]] = distance
            if scored.violation[0] <= 0.0:
                feasible = throws
            else:
                beyond = throws
                break
        starts = [(x, None) for x in (feasible[:2] + beyond[:1] if feasible else beyond[:3])]
    best = Reach(0.0)
    for x0, multipliers in starts:
        solution = problem.solve(x0, params, exact_angle=request.exact, free_reach=True, multipliers=multipliers,
                                 max_iter=WARM_ITER if multipliers is not None else MAX_ITER)
        found = float(solution.x[layout["reach"]][0])
        if (solution.success or solution.violation < 1e-8) and found > best.distance:
            best = Reach(found, solution.x, solution.multipliers)
    if warm is not None and best.distance == 0.0 and fallback:  # the warm start failed: solve from the table
        return solve(planner, heading, height, request)
    return best


class ReachMap:
    """The reach at the corners of height × approach-angle cells, each solved on first use (or
    all at once, :meth:`complete`) and kept on disk when ``fingerprint`` names the problem."""

    def __init__(self, planner: PlannerParts, fingerprint: str | None = None) -> None:
        self._planner = planner
        self._corners: dict[tuple[int, int], Reach] = {}
        self._lock = threading.Lock()
        self._path = cache_dir() / f"reach-{MAP_VERSION}-{fingerprint}.npz" if fingerprint else None
        self.is_complete = False
        self._stop = threading.Event()
        self._read_at: int | None = None
        self._load()

    def corner(self, i_height: int, i_angle: int) -> Reach:
        """The reach at height ``i_height·HEIGHT_STEP`` and exact angle ``−85° + i_angle·ANGLE_STEP``."""
        key = (i_height, i_angle)
        found = self._corners.get(key)
        if found is None:
            angle, height = corner_request(i_height, i_angle)
            found = solve(self._planner, 0.0, height, angle)
            with self._lock:
                found = self._corners.setdefault(key, found)
            self._save()
        return found

    def corners(self, height: float, request: AngleRequest, *, solve: bool = True) -> list[Reach] | None:
        """The corners of the cells around ``height`` whose angles lie in the request (the two
        that bracket an exact angle), the lower height's first; with ``solve=False``, ``None``
        unless all are known."""
        keys, _, _ = _cell(height, request)
        if not solve and any(key not in self._corners for key in keys):
            self._load()  # another planner or process may have solved them meanwhile
            if any(key not in self._corners for key in keys):
                return None
        return [self.corner(h, a) for h, a in keys]

    def clearly_beyond(self, distance: float, height: float, request: AngleRequest, *,
                       factor: float = BEYOND) -> Reach | None:
        """The farthest corner of the request's cells if they are known (refusals near them
        solve them), one has a throw and ``distance`` is beyond ``factor`` times the reach
        they give here (interpolated in height, and in angle for an exact one; the largest over
        a range's angles), else ``None``: a request that may plan never waits for the map (nor
        is refused by corners without a throw: the reach problem fails more often than a throw
        to one target)."""
        corners = self.corners(height, request, solve=False)
        if corners is None:
            return None
        _, w_height, w_angle = _cell(height, request)
        n = len(corners) // 2
        column = [(1 - w_height) * corners[k].distance + w_height * corners[n + k].distance for k in range(n)]
        here = (1 - w_angle) * column[0] + w_angle * column[-1] if w_angle is not None else max(column)
        farthest = max(corners, key=lambda r: r.distance)
        return farthest if distance > factor * here and farthest.solution is not None else None

    def configurations(self) -> np.ndarray:
        """The release configurations of the corners' farthest throws, (corners with a throw, nq),
        in the corners' order: configurations known to throw far (the release table takes them)."""
        with self._lock:
            found = [self._corners[key].solution for key in sorted(self._corners)]
        q = self._planner.problem.layout["q"]
        return np.array([x[q] for x in found if x is not None]).reshape(-1, q.stop - q.start)

    # -- the whole map --------------------------------------------------------------------------
    def complete(self, *, progress: Callable[[int], None] | None = None) -> None:
        """Solve every corner (heights from 0 up, then down, each to the first height without a
        throw past one with throws, at most :data:`MAP_ROWS`), then each again from its
        neighbours (:data:`SWEEPS`);
        ``progress(corners solved so far)`` after each. Kept on disk: later processes load it."""
        if self.is_complete:
            return
        done, seen = 0, False
        for rows in (range(0, MAP_ROWS + 1), range(-1, -MAP_ROWS - 1, -1)):
            empty = 0
            for i_height in rows:
                found = False
                for i_angle in range(_ANGLES):
                    if self._stop.is_set():
                        return
                    found |= self.corner(i_height, i_angle).distance > 0.0
                    done += 1
                    if progress is not None:
                        progress(done)
                seen |= found
                empty = 0 if found else empty + 1
                if (empty and seen) or empty >= EMPTY_ROWS:
                    break
        for _ in range(SWEEPS):
            if not self._sweep() or self._stop.is_set():
                break
        if not self._stop.is_set():
            self.is_complete = True
            self._save()

    def _sweep(self) -> bool:
        """Each known corner solved again from each neighbour that reaches farther (by a
        centimetre); True if any moved."""
        moved = False
        for key in sorted(self._corners):
            for step in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                if self._stop.is_set():
                    return moved
                neighbour = self._corners.get((key[0] + step[0], key[1] + step[1]))
                own = self._corners[key]
                if neighbour is None or neighbour.solution is None or neighbour.distance < own.distance + 0.01:
                    continue
                angle, height = corner_request(*key)
                found = solve(self._planner, 0.0, height, angle, warm=neighbour, fallback=False)
                if found.distance > own.distance + 1e-3:
                    with self._lock:
                        self._corners[key] = found
                    moved = True
        if moved:
            self._save()
        return moved

    def stop(self) -> None:
        """Stop a completion in another thread (after its solve in progress; what it solved is kept)."""
        self._stop.set()

    # -- on disk --------------------------------------------------------------------------------
    def _load(self) -> None:
        """Merge the corners on disk in, unless the map is complete already (see :meth:`_merge`)."""
        if not self.is_complete:
            self._merge()

    def _merge(self) -> None:
        """Merge the corners on disk in (the farther of each), if the file changed since last read."""
        if self._path is None:
            return
        with contextlib.suppress(OSError, ValueError, KeyError, EOFError):
            changed = self._path.stat().st_mtime_ns
            if changed == self._read_at:
                return
            theirs, complete = _read(self._path, self._planner.problem.size)
            with self._lock:
                for key, found in theirs.items():
                    if key not in self._corners or found.distance > self._corners[key].distance:
                        self._corners[key] = found
                self.is_complete |= complete
                self._read_at = changed

    def _save(self) -> None:
        """Write the known corners, merged with what another process wrote meanwhile (the farther of each)."""
        if self._path is None:
            return
        self._merge()
        with self._lock:
            corners, complete = dict(self._corners), self.is_complete
        with contextlib.suppress(OSError):
            _write(self._path, corners, complete, self._planner.problem.size)
            self._read_at = self._path.stat().st_mtime_ns


def _cell(height: float, request: AngleRequest) -> tuple[list[tuple[int, int]], float, float | None]:
    """The keys of the corners around ``height`` for the request (:meth:`ReachMap.corners`), the
    height's place between the two corner heights (0–1) and, for an exact angle, its place
    between the two corner angles (``None`` for a range)."""
    below = math.floor(height / HEIGHT_STEP)
    position = (np.clip(np.array(request.bounds), math.radians(-85.0), math.radians(-5.0)) - math.radians(-85.0))
    low, high = math.floor(position[0] / ANGLE_STEP + 1e-9), math.ceil(position[1] / ANGLE_STEP - 1e-9)
    angles = range(max(low, 0), min(max(high, low + 1), _ANGLES - 1) + 1)
    w_angle = None
    if request.exact:
        w_angle = float(np.clip(position[0] / ANGLE_STEP - angles[0], 0.0, 1.0)) if len(angles) > 1 else 0.0
    keys = [(h, a) for h in (below, below + 1) for a in angles]
    return keys, height / HEIGHT_STEP - below, w_angle


def corner_request(i_height: int, i_angle: int) -> tuple[AngleRequest, float]:
    """The exact-angle request and the height [m] of a corner of the map."""
    angle = math.radians(-85.0) + i_angle * ANGLE_STEP
    return AngleRequest(angle, angle), i_height * HEIGHT_STEP


def _read(path: Path, size: int) -> tuple[dict[tuple[int, int], Reach], bool]:
    with np.load(path) as data:
        keys, distance, solved, x = data["keys"], data["distance"], data["solved"], data["x"]
        lam_x, lam_g = data["lam_x"], data["lam_g"]
        complete = bool(data["complete"])
    if x.shape[1] != size:
        raise ValueError("a map of another problem")
    corners = {}
    for k in range(keys.shape[0]):
        corners[(int(keys[k, 0]), int(keys[k, 1]))] = Reach(
            float(distance[k]), x[k].copy(), {"lam_x": lam_x[k].copy(), "lam_g": lam_g[k].copy()}) \
            if solved[k] else Reach(float(distance[k]))
    return corners, complete


def _write(path: Path, corners: dict[tuple[int, int], Reach], complete: bool, size: int) -> None:
    keys = sorted(corners)
    m = next((len(r.multipliers["lam_g"]) for r in corners.values() if r.multipliers is not None), 0)
    x, lam_x, lam_g = np.zeros((len(keys), size)), np.zeros((len(keys), size)), np.zeros((len(keys), m))
    solved = np.zeros(len(keys), bool)
    for k, key in enumerate(keys):
        reach = corners[key]
        if reach.solution is not None and reach.multipliers is not None:
            x[k], lam_x[k], lam_g[k], solved[k] = reach.solution, reach.multipliers["lam_x"], \
                reach.multipliers["lam_g"], True
    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = path.with_name(f"{path.name}.{os.getpid()}.{threading.get_ident()}.part.npz")
    np.savez(temporary, keys=np.array(keys, int).reshape(-1, 2), distance=[corners[k].distance for k in keys],
             solved=solved, x=x, lam_x=lam_x, lam_g=lam_g, complete=complete)
    os.replace(temporary, path)


_RUNNING: weakref.WeakSet[Any] = weakref.WeakSet()


def stop_at_exit(completion: Any) -> None:
    """Stop a background completion (anything with ``stop(timeout=)``: :mod:`.atlas`'s preparation
    of a map and an atlas) at exit, and wait for it."""
    _RUNNING.add(completion)


@atexit.register
def _stop_all() -> None:
    """Background completions stop at exit (after their solve in progress): the corners are kept."""
    for running in list(_RUNNING):
        running.stop(timeout=5.0)


def nearest_corner(planner: PlannerParts, height: float, request: AngleRequest) -> Reach | None:
    """The reach map's farthest corner around ``height`` for the request (a warm start)."""
    typical = AngleRequest(request.typical, request.typical)  # a range's corners at one angle: few solves
    corners = [c for c in planner.reach_map.corners(height, typical) or [] if c.solution is not None]
    return max(corners, key=lambda c: c.distance) if corners else None
