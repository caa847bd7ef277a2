"""A library of solved throws, used to warm-start new requests.

Solving the throw problem from a rough start takes IPOPT 40–200 iterations; from the solution
of a nearby request it takes a handful. The library holds solutions on a grid of (distance,
height, approach angle) at heading 0, made by ``scripts/make_start_library.py`` with the
planner's own multi-start; the robot is symmetric about its base axis, so a solution is turned
to any heading by adding the heading to A1. Files live beside the robot files
(``robots/starts-<robot>-<limits>-<stroke>.json``); a configuration without one plans from the
pattern starts alone.
"""

from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass

import numpy as np

from .robot import robots_dir

# Scale of each grid coordinate when looking for the nearest entry: 1 m of distance counts as
# much as 0.5 m of height or 30° of approach angle.
_SCALE = np.array([1.0, 2.0, 1.0 / math.radians(30.0)])


def library_path(robot: str, limits: str, stroke: str) -> str:
    return f"starts-{robot}-{limits}-{stroke}.json"


@dataclass(frozen=True)
class StartLibrary:
    """Solved throws: ``keys`` (n, 3) of (distance [m], height [m], approach angle [rad]) at ``heading``,
    their solution vectors ``solutions`` (n, N_X) and multipliers ``lam_g``, ``lam_x``."""

    keys: np.ndarray
    solutions: np.ndarray
    lam_g: np.ndarray
    lam_x: np.ndarray
    heading: float = 0.0
    """The heading [rad] the throws were solved at (the seed's stroke throws over its back: π)."""

    def nearest(self, distance: float, height: float, angle: float, count: int = 2) -> list[int]:
        """Indices of the ``count`` entries nearest to a request, nearest first."""
        if self.keys.shape[0] == 0:
            return []
        d = np.linalg.norm((self.keys - np.array([distance, height, angle])) * _SCALE, axis=1)
        return [int(i) for i in np.argsort(d, kind="stable")[:count]]

    def to_json(self) -> str:
        return json.dumps({
            "keys": self.keys.tolist(), "solutions": self.solutions.tolist(),
            "lam_g": self.lam_g.tolist(), "lam_x": self.lam_x.tolist(), "heading": self.heading,
        })


@functools.lru_cache(maxsize=16)
def load_library(robot: str, limits: str, stroke: str) -> StartLibrary | None:
    """The shipped library for a configuration, or ``None`` if there is none."""
    path = robots_dir() / library_path(robot, limits, stroke)
    if not path.is_file():
        return None
    data = json.loads(path.read_text())
    keys, solutions, lam_g, lam_x = (np.array(data[k], dtype=float) for k in ("keys", "solutions", "lam_g", "lam_x"))
    return StartLibrary(keys, solutions, lam_g, lam_x, heading=float(data.get("heading", 0.0)))
