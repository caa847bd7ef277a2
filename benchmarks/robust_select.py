"""What the robust release's preselection keeps: robust plans with every throw of the table's
first step given the robust release, and with only the gentlest of them (``timing.ROBUST_SELECT``).

Requests (iiwa 7, datasheet limits, free stroke, ``release_jitter`` = 20 ms): the reach grid at
−45° (as ``benchmarks/robust_plans.py``) and a seeded sample of the domain (distance 0.3–2.5 m,
any heading, height ±0.6 m; a third exact angles −75°..−20°, a third ranges, a third ``None``).
Each preselection size plans every request in one process, one size after another; the sizes'
times are comparable with each other (one run, one machine), not with other runs.

    python benchmarks/robust_select.py [--sizes 4096 1024 512] [--requests 60]

Writes benchmarks/results/robust_select.{json,md}.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from planner_common import Progress, environment, header, markdown_table, percentile, write_results  # noqa: E402

import tossopt  # noqa: E402
from tossopt.eval.grids import reach_grid  # noqa: E402
from tossopt.planning import timing  # noqa: E402
from tossopt.planning.planner import get_planner  # noqa: E402

JITTER = 0.02


def requests(count: int, seed: int = 11) -> list[tuple[tuple[float, float, float], object]]:
    out: list[tuple[tuple[float, float, float], object]] = [
        (tuple(map(float, t)), math.radians(-45.0)) for t in reach_grid()]
    rng = np.random.default_rng(seed)
    for i in range(count):
        distance, heading, height = rng.uniform(0.3, 2.5), rng.uniform(-math.pi, math.pi), rng.uniform(-0.6, 0.6)
        angle: object
        if i % 3 == 0:
            angle = math.radians(rng.uniform(-75.0, -20.0))
        elif i % 3 == 1:
            low = rng.uniform(-80.0, -30.0)
            angle = (math.radians(low), math.radians(low + rng.uniform(10.0, 30.0)))
        else:
            angle = None
        out.append(((distance * math.cos(heading), distance * math.sin(heading), height), angle))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[4096, 1024, 512])
    parser.add_argument("--requests", type=int, default=60, help="domain requests beside the reach grid")
    args = parser.parse_args()
    env = environment()
    jobs = requests(args.requests)
    planner = get_planner("iiwa7", "datasheet", robust=True)
    planner.prepare()
    default = timing.ROBUST_SELECT
    rows, data = [], []
    started = time.perf_counter()
    for size in args.sizes:
        timing.ROBUST_SELECT = size
        progress = Progress(len(jobs), f"preselect {size}")
        planned, times = [], []
        for target, angle in jobs:
            t0 = time.perf_counter()
            try:
                tossopt.plan(target, angle, release_jitter=JITTER)
                planned.append(True)
            except tossopt.InfeasibleThrow:
                planned.append(False)
            times.append(time.perf_counter() - t0)
            progress.step()
        data.append({"size": size, "planned": planned, "times": times})
    timing.ROBUST_SELECT = default
    wall = time.perf_counter() - started
    everything = data[0]["planned"]
    for row in data:
        planned = row["planned"]
        lost = sum(a and not b for a, b in zip(everything, planned))
        gained = sum(b and not a for a, b in zip(everything, planned))
        plan_times = [t for t, p in zip(row["times"], planned) if p]
        rows.append([row["size"], sum(planned), lost, gained, f"{percentile(plan_times, 50) * 1e3:.1f}",
                     f"{percentile(row['times'], 50) * 1e3:.0f}"])
    command = "python benchmarks/robust_select.py" + (f" --sizes {' '.join(map(str, args.sizes))}"
                                                      if args.sizes != [4096, 1024, 512] else "") + (
        f" --requests {args.requests}" if args.requests != 60 else "")
    md = (header("The robust release's preselection", command, env) +
          f"\n{len(jobs)} robust requests (release_jitter = {JITTER * 1e3:.0f} ms; the reach grid at −45° and "
          f"{args.requests} domain requests), iiwa 7, datasheet limits, free stroke; the first size of each "
          f"row's comparison is the reference (`lost`/`gained`: requests it planned and this size did not, "
          f"and the other way). Default `timing.ROBUST_SELECT` = {default}. Wall time {wall:.0f} s.\n\n"
          + markdown_table(["throws given the robust release", "planned", "lost", "gained",
                            "plan() median, planned [ms]", "plan() median, all [ms]"], rows))
    write_results("robust_select", False, {"environment": env, "command": command, "default": default,
                                           "requests": [[list(t), a] for t, a in jobs], "runs": data,
                                           "wall_time": wall}, md)
    print(md)


if __name__ == "__main__":
    main()
