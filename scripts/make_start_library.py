"""Write the planner's start libraries (``robots/starts-*.json``).

Each entry is a throw solved by the planner's own multi-start (without any library), at
heading 0, on a grid of distance, height and approach angle. Deterministic: rerunning gives
the same files. Usage: ``python scripts/make_start_library.py [--config iiwa7-datasheet-free]``.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np

from tossopt.errors import TossoptError
from tossopt.library import StartLibrary, library_path
from tossopt.planner import Planner
from tossopt.robot import load_robot, robots_dir

GRIDS = {
    "datasheet-free": {"distance": np.arange(0.6, 3.41, 0.3), "height": [-1.0, -0.5, 0.0, 0.5, 1.0]},
    "datasheet-seed": {"distance": np.arange(0.6, 1.21, 0.2), "height": [-0.5, 0.0, 0.5]},
    "seed-free": {"distance": np.arange(0.6, 7.61, 1.0), "height": [-4.0, -2.0, 0.0, 2.0, 4.0]},
}
ANGLES_DEG = [-15.0, -30.0, -45.0, -60.0, -75.0]
CONFIGS = ["iiwa7-datasheet-free", "iiwa7-seed-free", "iiwa7-datasheet-seed", "iiwa14-datasheet-free"]
# iiwa14 uses the iiwa7 grid of its limits profile.


def build(robot_name: str, limits: str, stroke: str) -> StartLibrary:
    planner = Planner(load_robot(robot_name, limits), stroke=stroke, library=False)
    grid = GRIDS[f"{limits}-{stroke}"]
    # The seed's stroke throws over the arm's back (A1 = heading − π): solve it at heading π.
    heading = math.pi if stroke == "seed" else 0.0
    keys, xs, lg, lx = [], [], [], []
    total = len(grid["distance"]) * len(grid["height"]) * len(ANGLES_DEG)
    done, t0 = 0, time.perf_counter()
    for distance in grid["distance"]:
        for height in grid["height"]:
            for angle_deg in ANGLES_DEG:
                done += 1
                angle = math.radians(angle_deg)
                try:
                    target = (float(distance) * math.cos(heading), float(distance) * math.sin(heading), float(height))
                    plan = planner.plan(target, angle, diagnose=False)
                except TossoptError:
                    continue
                keys.append([float(distance), float(height), angle])
                xs.append(plan.solution)
                lg.append(plan.multipliers["lam_g"])
                lx.append(plan.multipliers["lam_x"])
                print(f"\r  {robot_name}-{limits}-{stroke}: {done}/{total}, {len(keys)} solved, "
                      f"{time.perf_counter() - t0:.0f} s", end="", file=sys.stderr, flush=True)
    print(file=sys.stderr)
    return StartLibrary(np.array(keys), np.array(xs), np.array(lg), np.array(lx), heading=heading)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--config", nargs="*", default=CONFIGS)
    args = parser.parse_args()
    for config in args.config:
        robot_name, limits, stroke = config.split("-")
        library = build(robot_name, limits, stroke)
        path = robots_dir() / library_path(robot_name, limits, stroke)
        path.write_text(library.to_json())
        print(f"wrote {path.name}: {library.keys.shape[0]} throws")


if __name__ == "__main__":
    main()
