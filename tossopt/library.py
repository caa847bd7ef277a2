"""A library of solved throws, used to warm-start new requests.

Solving the throw problem from a rough start takes IPOPT 40–200 iterations; from the solution
of a nearby request Newton's method on the KKT conditions takes a handful (:mod:`tossopt.newton`).
The library holds solutions, with their multipliers, on a grid of (distance, height, approach
angle) at one heading, made by ``scripts/make_start_library.py``. The robot is symmetric about
its base axis, so a solution is turned to any heading by adding the heading to A1; where that
would take A1 out of its range, the throw's mirror image (which turns the other way) is used,
and the library keeps that image's own multipliers too. Files live beside the robot files
(``robots/starts-<robot>-<limits>-<stroke>.npz``); a configuration without one plans from the
pattern starts alone.
"""

from __future__ import annotations

import functools
import io
import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from .robot import robots_dir

# Scale of each grid coordinate when looking for the nearest entry: 1 m of distance counts as
# much as 0.5 m of height or 30° of approach angle.
_SCALE = np.array([1.0, 2.0, 1.0 / math.radians(30.0)])
_FIELDS = ("keys", "solutions", "lam_g", "lam_x", "mirrored", "mirrored_lam_g", "mirrored_lam_x")


def library_path(robot: str, limits: str, stroke: str) -> str:
    return f"starts-{robot}-{limits}-{stroke}.npz"


@dataclass(frozen=True)
class StartLibrary:
    """Solved throws at ``heading``.

    Attributes:
        keys: (n, 3) distance [m], height [m] and approach angle [rad] of each throw.
        solutions, lam_g, lam_x: (n, ·) solution vectors and their constraint and bound multipliers.
        mirrored, mirrored_lam_g, mirrored_lam_x: the same for each throw's mirror image about its
            vertical plane (rows of NaN where the image was not solved).
        heading: the heading [rad] the throws were solved at (the seed's stroke throws over its back: π).
    """

    keys: np.ndarray
    solutions: np.ndarray
    lam_g: np.ndarray
    lam_x: np.ndarray
    mirrored: np.ndarray
    mirrored_lam_g: np.ndarray
    mirrored_lam_x: np.ndarray
    heading: float = 0.0

    def __post_init__(self) -> None:
        n = self.keys.shape[0]
        for name in _FIELDS:
            if getattr(self, name).shape[0] != n:
                raise ValueError(f"library field {name} has {getattr(self, name).shape[0]} rows, keys have {n}")

    def __len__(self) -> int:
        return int(self.keys.shape[0])

    @functools.cached_property
    def _tree(self) -> cKDTree:
        return cKDTree(self.keys * _SCALE)

    @functools.cached_property
    def _cells(self) -> tuple[np.ndarray, list[np.ndarray]]:
        """The (height, angle) grid cells and each cell's entries, farthest first (ties by index)."""
        cells, inverse = np.unique(self.keys[:, 1:3], axis=0, return_inverse=True)
        inverse = inverse.ravel()
        members = []
        for c in range(cells.shape[0]):
            own = np.flatnonzero(inverse == c)
            members.append(own[np.argsort(-self.keys[own, 0], kind="stable")])
        return cells, members

    @functools.cached_property
    def _lattice(self) -> tuple[np.ndarray, np.ndarray, dict[tuple[int, ...], int]] | None:
        """The grid the keys lie on, if they do: its origin and steps per key column, and the
        entry at each of its points (the lowest index where several share one)."""
        if self.keys.shape[0] == 0:
            return None
        origin, steps = self.keys.min(axis=0), np.ones(3)
        for c in range(3):
            values = np.unique(self.keys[:, c])
            if values.size > 1:
                steps[c] = np.diff(values).min()
        cells = (self.keys - origin) / steps
        points = np.round(cells)
        if np.max(np.abs(cells - points)) > 1e-6:
            return None
        entries: dict[tuple[int, ...], int] = {}
        for i, point in enumerate(points.astype(int).tolist()):
            entries.setdefault(tuple(point), i)
        return origin, steps, entries

    def _on_lattice(self, request: tuple[float, ...], columns: slice) -> tuple[int, ...] | None:
        """The grid point nearest to ``request`` (key columns ``columns``) when it is the only
        nearest one (no coordinate halfway between two), else None. The scaled distance is a sum
        over the columns, so the nearest grid point is each coordinate rounded on its own."""
        lattice = self._lattice
        if lattice is None:
            return None
        origin, steps, _ = lattice
        point = []
        for value, o, step in zip(request, origin[columns], steps[columns]):
            cell = (value - o) / step
            nearest = round(cell)
            if abs(abs(cell - nearest) - 0.5) < 1e-9:
                return None
            point.append(nearest)
        return tuple(point)

    def nearest(self, distance: float, height: float, angle: float, count: int = 2) -> list[int]:
        """Indices of the ``count`` entries nearest to a request, nearest first (ties by index)."""
        n = self.keys.shape[0]
        if n == 0:
            return []
        if count == 1:  # the nearest grid point's entry, if it has one: the nearest entry
            point = self._on_lattice((distance, height, angle), slice(0, 3))
            if point is not None and self._lattice is not None and point in self._lattice[2]:
                return [self._lattice[2][point]]
        request = np.array([distance, height, angle])
        # Candidates from the tree, a few more than asked (grid keys tie, and ties go by index);
        # their distances computed as for the whole library.
        found = np.atleast_1d(self._tree.query(request * _SCALE, k=min(count + 8, n))[1])
        d = np.linalg.norm((self.keys[found] - request) * _SCALE, axis=1)
        order = np.lexsort((found, d))
        if found.size == n or d[order[min(count, found.size) - 1]] < d[order[-1]] - 1e-12:
            return [int(found[i]) for i in order[:count]]
        d = np.linalg.norm((self.keys - request) * _SCALE, axis=1)  # ties beyond the few: all
        return [int(i) for i in np.lexsort((np.arange(n), d))[:count]]

    def _nearest_cell(self, columns: slice, point: tuple[float, float], among: np.ndarray) -> np.ndarray:
        """The entries (of ``among``) whose keys in ``columns`` are nearest to ``point``: a grid cell."""
        cell = np.linalg.norm((self.keys[among, columns] - np.array(point)) * _SCALE[columns], axis=1)
        return among[cell <= cell.min() + 1e-9]

    def farthest(self, height: float, angle: float, count: int = 2) -> list[int]:
        """Indices of the ``count`` farthest throws of the grid cell (height, angle) nearest to
        the request, farthest first."""
        if self.keys.shape[0] == 0:
            return []
        cells, members = self._cells
        d = np.linalg.norm((cells - np.array([height, angle])) * _SCALE[1:3], axis=1)
        near = np.flatnonzero(d <= d.min() + 1e-9)
        if near.size == 1:
            order = members[int(near[0])]
        else:  # equidistant cells: their entries together, farthest first, ties by index
            joined = np.sort(np.concatenate([members[int(c)] for c in near]))
            order = joined[np.argsort(-self.keys[joined, 0], kind="stable")]
        return [int(i) for i in order[:count]]

    @functools.cached_property
    def _farthest_by_cell(self) -> dict[tuple[int, ...], int]:
        """The farthest entry of each (height, angle) grid cell (see :meth:`farthest`)."""
        lattice = self._lattice
        if lattice is None:
            return {}
        origin, steps, _ = lattice
        cells, members = self._cells
        points = np.round((cells - origin[1:3]) / steps[1:3]).astype(int).tolist()
        return {tuple(point): int(own[0]) for point, own in zip(points, members)}

    def _farthest_at_cell(self, height: float, angle: float) -> int | None:
        """:meth:`farthest` with ``count=1`` where the request's nearest cell is one grid cell."""
        point = self._on_lattice((height, angle), slice(1, 3))
        return None if point is None else self._farthest_by_cell.get(point)

    def covers(self, distance: float, height: float, angle: float, *, beyond: float = 0.15,
               off_height: float = 0.15, off_angle: float = math.radians(5.0)) -> bool:
        """Whether a request lies inside the region the library's throws span: a grid cell within
        ``off_height`` [m] and ``off_angle`` [rad] of it, and no more than ``beyond`` [m] past that
        cell's farthest throw."""
        if self.keys.shape[0] == 0:
            return False
        far = self._farthest_at_cell(height, angle)
        if far is None:
            far = self.farthest(height, angle, count=1)[0]
        d, h, a = self.keys[far]
        return abs(h - height) <= off_height and abs(a - angle) <= off_angle and distance <= d + beyond

    def gentlest(self, distance: float, height: float, low: float, high: float, peak_index: int,
                 count: int = 2) -> list[int]:
        """Indices of the ``count`` gentlest throws (lowest ``solutions[:, peak_index]``, the peak
        joint-speed ratio) of the (distance, height) cell nearest to a request, among those whose
        approach angle lies in ``[low, high]`` [rad]; empty if none does."""
        inside = np.flatnonzero((self.keys[:, 2] >= low - 1e-9) & (self.keys[:, 2] <= high + 1e-9))
        if inside.size == 0:
            return []
        members = self._nearest_cell(slice(0, 2), (distance, height), inside)
        order = members[np.argsort(self.solutions[members, peak_index], kind="stable")]
        return [int(i) for i in order[:count]]

    def has_mirrored(self, index: int) -> bool:
        return bool(np.all(np.isfinite(self.mirrored[index])))

    def to_bytes(self) -> bytes:
        """The library as a compressed ``.npz`` file's contents."""
        out = io.BytesIO()
        np.savez_compressed(out, heading=np.array(self.heading), **{k: getattr(self, k) for k in _FIELDS})
        return out.getvalue()


@functools.lru_cache(maxsize=16)
def load_library(robot: str, limits: str, stroke: str) -> StartLibrary | None:
    """The shipped library for a configuration, or ``None`` if there is none."""
    path = robots_dir() / library_path(robot, limits, stroke)
    if not path.is_file():
        return None
    with np.load(path) as data:
        fields = {k: np.array(data[k], dtype=float) for k in _FIELDS}
        return StartLibrary(**fields, heading=float(data["heading"]))
