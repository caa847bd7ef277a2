"""Write the planner's start libraries (``robots/starts-*.npz``).

Each entry is a throw solved by the planner itself, at one heading, on a grid of distance,
height and approach angle; with it, its mirror image about the vertical plane of the throw,
solved again so that it carries its own multipliers (:mod:`tossopt.library`). The grid is
walked outwards in distance for each height and angle, each throw warm-started from the one
before (then, and for the first of a walk, the planner's own pattern starts; no library);
a walk ends after three targets in a row that cannot be planned (for a sparse grid, only once
it has found its first throw). Deterministic:
rerunning gives the same files. Usage::

    python scripts/make_start_library.py [--config iiwa7-datasheet-free ...]
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time

import numpy as np

from tossopt import problem as pr
from tossopt.errors import TossoptError
from tossopt.library import StartLibrary, library_path
from tossopt.planner import Plan, Planner
from tossopt.robot import load_robot, robots_dir

GRIDS = {
    # Heights from 2.5 m below the base to 2 m above it; a walk may miss its first six targets
    # (below the arm, a steep throw cannot land close in).
    "datasheet-free": {"distance": np.arange(0.5, 3.45, 0.1), "height": np.arange(-2.5, 2.01, 0.25),
                       "angle_deg": np.arange(-15.0, -82.6, -7.5), "start_misses": 6},
    "datasheet-seed": {"distance": np.arange(0.6, 1.21, 0.1), "height": [-0.5, 0.0, 0.5],
                       "angle_deg": np.arange(-45.0, -90.0, -7.5)},
    # Far below the arm a throw arriving at a shallow angle needs a long flight: the first
    # distances of such a walk fail and must not end it.
    # Sparse on purpose: a request outside a library's span gets full-length solves and all the
    # stroke patterns, which the seed grid's far targets need (a 1 m × 7.5° grid put them
    # inside the span, where the short solves planned 151 of its 175 targets instead of 167).
    "seed-free": {"distance": np.arange(0.6, 7.61, 0.5), "height": [-4.0, -2.0, 0.0, 2.0, 4.0],
                  "angle_deg": np.arange(-15.0, -76.0, -15.0), "start_misses": 15},
}
CONFIGS = ["iiwa7-datasheet-free", "iiwa7-seed-free", "iiwa7-datasheet-seed", "iiwa14-datasheet-free"]
# iiwa14 uses the iiwa7 grid of its limits profile.


def _plan(planner: Planner, target: tuple[float, float, float], angle: float, previous: Plan | None) -> Plan | None:
    if previous is not None and previous.release_tightening < 1.0:
        # Each throw with the default release first (a warm start's tighter release would be
        # tried first otherwise): the library holds the gentlest throw wherever it leaves cleanly.
        previous = dataclasses.replace(previous, release_tightening=1.0)
    try:  # the warm start first, then the planner's own pattern starts
        return planner.plan(target, angle, warm_start=previous, diagnose=False, budget=None)
    except TossoptError:
        return None


def _mirror(planner: Planner, plan: Plan, angle: float) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """The plan's mirror image, re-solved from the image itself for its multipliers.

    Tried in turn: Newton's method (then IPOPT) from the plan's multipliers with the bound
    multipliers of the mirrored joints' variables flipped (their bounds are symmetric); IPOPT
    warm from zero multipliers; IPOPT cold. The first that stays on the image counts."""
    target = np.array(plan.target) * np.array([1.0, -1.0, 1.0])
    params = pr.parameters(target, math.tan(angle), math.tan(angle), **planner.release_settings)
    x0 = pr.mirrored(plan.solution)
    lam_g, lam_x = plan.multipliers["lam_g"], plan.multipliers["lam_x"]
    guesses = [{"lam_g": lam_g, "lam_x": lam_x * pr.mirrored(np.ones(pr.N_X))},
               {"lam_g": np.zeros_like(lam_g), "lam_x": np.zeros_like(lam_x)}, None]
    for warm in guesses:
        x, mult, ok, _, _ = planner.problem.solve(x0, params, exact_angle=True, warm=warm)
        if ok and np.max(np.abs(x - x0)) <= 1e-3:  # else a different throw: not the image
            return x, mult["lam_g"], mult["lam_x"]
    return None


def build(robot_name: str, limits: str, stroke: str) -> StartLibrary:
    # No library, the pattern starts given IPOPT's full 400 iterations and no search budget:
    # thoroughness over speed.
    planner = Planner(load_robot(robot_name, limits), stroke=stroke, library=False, pattern_max_iter=None)
    grid = GRIDS[f"{limits}-{stroke}"]
    # The seed's stroke throws over the arm's back (A1 = heading − π): solve it at heading π.
    heading = math.pi if stroke == "seed" else 0.0
    rows: dict[str, list[np.ndarray]] = {k: [] for k in ("keys", "x", "lg", "lx", "mx", "mlg", "mlx")}
    walks = len(grid["height"]) * len(grid["angle_deg"])
    t0, done = time.perf_counter(), 0
    for height in grid["height"]:
        for angle_deg in grid["angle_deg"]:
            done += 1
            angle = math.radians(float(angle_deg))
            previous, misses = None, 0
            for distance in grid["distance"]:
                target = (float(distance) * math.cos(heading), float(distance) * math.sin(heading), float(height))
                plan = _plan(planner, target, angle, previous)
                if plan is None:
                    misses += 1
                    if misses >= (3 if previous is not None else grid.get("start_misses", 3)):
                        break
                    continue
                previous, misses = plan, 0
                image = _mirror(planner, plan, angle)
                nan = np.full(pr.N_X, np.nan)
                mx, mlg, mlx = image or (nan, np.full(plan.multipliers["lam_g"].size, np.nan), nan)
                for key, value in zip(rows, ([float(distance), float(height), angle], plan.solution,
                                             plan.multipliers["lam_g"], plan.multipliers["lam_x"], mx, mlg, mlx)):
                    rows[key].append(np.asarray(value, float))
            print(f"\r  {robot_name}-{limits}-{stroke}: walk {done}/{walks}, {len(rows['keys'])} throws, "
                  f"{time.perf_counter() - t0:.0f} s", end="", file=sys.stderr, flush=True)
    print(file=sys.stderr)
    arrays = {k: np.array(v) for k, v in rows.items()}
    return StartLibrary(arrays["keys"], arrays["x"], arrays["lg"], arrays["lx"], arrays["mx"], arrays["mlg"],
                        arrays["mlx"], heading=heading)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--config", nargs="*", default=CONFIGS)
    args = parser.parse_args()
    for config in args.config:
        robot_name, limits, stroke = config.split("-")
        library = build(robot_name, limits, stroke)
        path = robots_dir() / library_path(robot_name, limits, stroke)
        path.write_bytes(library.to_bytes())
        mirrored = sum(library.has_mirrored(i) for i in range(len(library)))
        print(f"wrote {path.name}: {len(library)} throws, {mirrored} with their mirror image, "
              f"{path.stat().st_size / 1e6:.2f} MB")


if __name__ == "__main__":
    main()
