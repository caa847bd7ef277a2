"""The target grids of an evaluation: the seed's Fig. 5 grid and a grid the real iiwa 7 reaches.

``seed``: the 175 integer targets of the seed's Fig. 5 in [−5,−1]×[1,5]×[−3,3] m, thrown at with
the seed's request (an approach angle of at most −45°). ``reach``: radii 0.8–3 m at 8 headings and
heights −0.5/0/0.5 m at approach −45°. Each has a ``small`` subset of 6 targets for CI.
:func:`scaled_reach_grid` is the ``reach`` grid of another arm: the same headings, heights and
number of radii, the radii running from 0.8 m up to that arm's own reach at each height.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..errors import InvalidRequest

GRIDS = ("seed", "reach")
REACH_RADII = (0.8, 1.2, 1.6, 2.0, 2.4, 2.8, 3.0)
REACH_HEADINGS_DEG = tuple(range(0, 360, 45))
REACH_HEIGHTS = (-0.5, 0.0, 0.5)
REACH_APPROACH = math.radians(-45.0)
SEED_APPROACH = (math.radians(-89.0), math.radians(-45.0))
"""The seed's request: approach angle at most −45° (it bounded the angle, never targeted it)."""


def seed_grid(small: bool = False) -> np.ndarray:
    """(N, 3) targets [m]: the seed's 175 integer points in [−5,−1]×[1,5]×[−3,3] (x, then y, then z).

    ``small`` gives 6 of them: 3 within 3 m and 3 beyond, at low, level and high heights.
    """
    full = np.array([(x, y, z) for x in range(-5, 0) for y in range(1, 6) for z in range(-3, 4)], dtype=float)
    if not small:
        return full
    return np.array([(-1, 1, 0), (-2, 2, -3), (-1, 2, 3), (-3, 3, 0), (-4, 2, -3), (-2, 4, 1)], dtype=float)


def reach_grid(small: bool = False) -> np.ndarray:
    """(N, 3) targets [m]: radii 0.8–3 m × 8 headings × heights −0.5/0/0.5 m (168 targets).

    ``small`` gives 6: radii 1.2 and 2.4 m, headings 45°, 180° and 270°, one height each.
    """
    if small:
        picks = [(1.2, 45, 0.0), (2.4, 45, -0.5), (1.2, 180, 0.5), (2.4, 180, 0.0), (1.2, 270, -0.5),
                 (2.4, 270, 0.5)]
    else:
        picks = [(r, h, z) for z in REACH_HEIGHTS for r in REACH_RADII for h in REACH_HEADINGS_DEG]
    return np.array([(r * math.cos(math.radians(h)), r * math.sin(math.radians(h)), z) for r, h, z in picks])


def scaled_reach_grid(reach: Mapping[float, float], small: bool = False) -> np.ndarray:
    """(N, 3) targets [m]: the ``reach`` grid with its radii running up to an arm's reach at each height.

    At each height ``z`` of :data:`REACH_HEIGHTS`: :data:`REACH_RADII`'s number of radii evenly
    from its first (0.8 m) to ``reach[z]``, at the 8 headings of :data:`REACH_HEADINGS_DEG`
    (168 targets, as the iiwa's grid). ``small`` gives 6 of them at headings 45°, 180° and 270°:
    the outermost radius at each height, the second and the fifth radius once each.

    Args:
        reach: the arm's reach [m] at each height [m] of :data:`REACH_HEIGHTS` (at least the
            first radius; other heights are ignored).

    Raises:
        InvalidRequest: a height missing, or a reach that is not a finite number of at least 0.8 m.
    """
    radii: dict[float, np.ndarray] = {}
    for z in REACH_HEIGHTS:
        value = reach.get(z) if isinstance(reach, Mapping) else None
        if not isinstance(value, (int, float)) or not math.isfinite(value) or value < REACH_RADII[0]:
            raise InvalidRequest(f"reach must give a finite reach of at least {REACH_RADII[0]:g} m at each height "
                                 f"{REACH_HEIGHTS} m, got {value!r} at {z:g} m")
        radii[z] = np.linspace(REACH_RADII[0], float(value), len(REACH_RADII))
    if small:
        last = len(REACH_RADII) - 1
        picks = [(1, 45, 0.0), (last, 45, -0.5), (4, 180, 0.5), (last, 180, 0.0), (1, 270, -0.5),
                 (last, 270, 0.5)]
    else:
        picks = [(k, h, z) for z in REACH_HEIGHTS for k in range(len(REACH_RADII)) for h in REACH_HEADINGS_DEG]
    return np.array([(radii[z][k] * math.cos(math.radians(h)), radii[z][k] * math.sin(math.radians(h)), z)
                     for k, h, z in picks])


def grid_targets(grid: str, small: bool = False) -> tuple[np.ndarray, float | tuple[float, float]]:
    """The targets (N, 3) [m] of a named grid and the approach-angle request [rad] thrown at them."""
    if grid == "seed":
        return seed_grid(small), SEED_APPROACH
    if grid == "reach":
        return reach_grid(small), REACH_APPROACH
    raise InvalidRequest(f"grid must be one of {GRIDS}, got {grid!r}")


def check_targets(targets: Any) -> np.ndarray:
    """``targets`` as a read-only (N, 3) float array [m], N >= 1, or :class:`InvalidRequest`."""
    try:
        array = np.array(targets, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidRequest(f"targets must be an (N, 3) array of points [m], got {targets!r}") from exc
    if array.ndim != 2 or array.shape[1] != 3 or len(array) == 0:
        raise InvalidRequest(f"targets must be an (N, 3) array of points [m] with N >= 1, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise InvalidRequest("targets must be finite")
    array.setflags(write=False)
    return array


def approach_text(approach: float | tuple[float, float]) -> str:
    """An approach request [rad] in degrees: ``-45.0°`` or ``-89.0° to -45.0°``."""
    if isinstance(approach, tuple):
        return f"{math.degrees(approach[0]):.1f}° to {math.degrees(approach[1]):.1f}°"
    return f"{math.degrees(approach):.1f}°"
