"""Simulate planned throws on a small reachable grid and print the seed's error figures.

    python benchmarks/sim_throws.py                      # the planner as shipped
    python benchmarks/sim_throws.py --clean-release-deg 5  # a tighter clean-release cone

Targets: radii 1.2, 1.8 and 2.4 m at 8 headings, z = 0, approach −45°, datasheet limits.
Prints RMS XY error [cm], RMS angle error [deg], RMS φ error [deg], the mean release-state
errors, how many throws touched the fingers after separating, and the wall time per throw.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

import tossopt
from tossopt.planner import Planner
from tossopt.problem import ProblemSettings


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clean-release-deg", type=float, default=None,
                        help="planner's clean-release cone [deg] (default: the planner's own)")
    parser.add_argument("--release", default="compensated", choices=("compensated", "seed"))
    parser.add_argument("--threshold-deg", type=float, default=0.0)
    args = parser.parse_args()

    robot = tossopt.load_robot("iiwa7", "datasheet")
    settings = ProblemSettings()
    if args.clean_release_deg is not None:
        settings = ProblemSettings(clean_release_angle=math.radians(args.clean_release_deg))
    planner = Planner(robot, settings=settings)
    rows = []
    skipped = 0
    for radius in (1.2, 1.8, 2.4):
        for heading in np.radians(np.arange(0, 360, 45)):
            target = np.array([radius * math.cos(heading), radius * math.sin(heading), 0.0])
            try:
                plan = planner.plan(target, approach_angle=math.radians(-45))
            except tossopt.TossoptError:
                skipped += 1
                continue
            started = time.perf_counter()
            result = tossopt.simulate(plan, release=args.release, threshold_deg=args.threshold_deg)
            rows.append((result, time.perf_counter() - started))
    results = [r for r, _ in rows]
    landed = [r for r in results if r.landed]

    def rms(values: list[float]) -> float:
        return float(np.sqrt(np.mean(np.square(values)))) if values else math.nan

    recontact = sum(r.free_flight_time - r.separation_time > 1.5e-3 for r in landed)
    print(f"throws simulated {len(results)} (planner refused {skipped}), landed {len(landed)}")
    print(f"RMS XY error     {100 * rms([r.xy_error for r in landed]):.2f} cm "
          f"(worst {100 * max(r.xy_error for r in landed):.2f} cm)")
    print(f"RMS angle error  {math.degrees(rms([r.angle_error for r in landed])):.3f} deg")
    print(f"RMS phi error    {math.degrees(rms([r.heading_error for r in landed])):.3f} deg")
    print(f"release timing   mean |dt| {1e3 * np.mean([abs(r.release_time_error) for r in landed]):.1f} ms")
    print(f"release state    mean |dp| {1e3 * np.mean([np.linalg.norm(r.release_position_error) for r in landed]):.1f}"
          f" mm, mean |dv| {1e3 * np.mean([np.linalg.norm(r.release_velocity_error) for r in landed]):.0f} mm/s")
    print(f"finger contact after separation: {recontact} of {len(landed)} throws")
    print(f"limit violations: {sum(bool(r.limit_violations()) for r in results)} throws")
    print(f"wall time per throw: mean {np.mean([w for _, w in rows]):.3f} s, max {max(w for _, w in rows):.3f} s")


if __name__ == "__main__":
    main()
