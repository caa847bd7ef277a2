"""Export speed: ``plan.export(path, rate_hz=...)`` per format, and whether each file reads back exactly.

For a few plans of the iiwa 7 (near, the README's, far), times ``plan.export`` to ``.csv``,
``.json``, ``.yaml`` and ``.mcap``: sampling at the rate, the safety check (torques included)
and writing, together, the way a user calls it. The first export of a plan also measures the
gripper's delay in MuJoCo's release rig (then cached) and imports the writers' libraries: that
one-off cost is reported apart, and the timed repeats follow it. Each file is then read back
with its own library (csv, json, PyYAML, rosbags) and compared with the samples to the last digit.
Wanted: ≤ 50 ms per format (median), and every round trip exact.

Writes ``benchmarks/results/export_speed[_quick].{md,json}``.
Usage: ``python benchmarks/export_speed.py [--repeats N] [--rate HZ] [--quick]``.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import tossopt

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from planner_common import environment, header, write_results  # noqa: E402

TARGETS = {"near (1.0, 0.5, 0)": (1.0, 0.5, 0.0), "README (1.8, 0.6, 0)": (1.8, 0.6, 0.0),
           "far (2.8, -0.8, 0)": (2.8, -0.8, 0.0)}
"""The plans, all at −45°: their strokes last from about half a second to about a second."""
FORMATS = (".csv", ".json", ".yaml", ".mcap")
WANTED_MS = 50.0


def read_back(path: Path) -> dict[str, np.ndarray]:
    """The times, positions, velocities and accelerations a file holds, read with its own library."""
    if path.suffix == ".csv":
        with path.open(newline="") as file:
            rows = list(csv.reader(line for line in file if not line.startswith("#")))
        table = np.array([[float(v) for v in row] for row in rows[1:]])
        n = (table.shape[1] - 2) // 3
        return {"times": table[:, 0], "positions": table[:, 1:1 + n], "velocities": table[:, 1 + n:1 + 2 * n],
                "accelerations": table[:, 1 + 2 * n:1 + 3 * n]}
    if path.suffix == ".json":
        document = json.loads(path.read_text())
        return {key: np.array(document[key]) for key in ("times", "positions", "velocities", "accelerations")}
    if path.suffix == ".yaml":
        import yaml

        points = yaml.safe_load(path.read_text())["points"]
        times = [p["time_from_start"]["sec"] + p["time_from_start"]["nanosec"] * 1e-9 for p in points]
        return {"times": np.array(times), **{key: np.array([p[key] for p in points])
                                             for key in ("positions", "velocities", "accelerations")}}
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    with Reader(path) as reader:
        message = next(store.deserialize_cdr(raw, c.msgtype) for c, _, raw in reader.messages()
                       if c.msgtype == "trajectory_msgs/msg/JointTrajectory")
    times = [p.time_from_start.sec + p.time_from_start.nanosec * 1e-9 for p in message.points]
    return {"times": np.array(times), **{key: np.array([getattr(p, key) for p in message.points])
                                         for key in ("positions", "velocities", "accelerations")}}


def exact(samples: tossopt.export.ControllerTrajectory, read: dict[str, np.ndarray]) -> bool:
    """Whether a file holds the samples to the last digit (ROS times: to the nanosecond they are written in)."""
    same = all(np.array_equal(read[key], getattr(samples, key)) for key in ("positions", "velocities", "accelerations"))
    return same and bool(np.allclose(read["times"], samples.times, rtol=0, atol=0.5e-9))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=20, help="timed exports per plan and format (default 20)")
    parser.add_argument("--rate", type=float, default=1000.0, help="the export rate [Hz] (default 1000)")
    parser.add_argument("--quick", action="store_true", help="3 repeats (a smoke run, written as _quick)")
    args = parser.parse_args()
    repeats = 3 if args.quick else args.repeats
    env = environment()
    rows, first = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for name, target in TARGETS.items():
            plan = tossopt.plan(target, math.radians(-45))
            for suffix in FORMATS:
                path = Path(tmp) / f"throw{suffix}"
                t0 = time.perf_counter()
                samples = plan.export(path, rate_hz=args.rate)
                first.append({"plan": name, "format": suffix, "first_ms": (time.perf_counter() - t0) * 1e3})
                times, cpu = [], []
                for _ in range(repeats):
                    t0, c0 = time.perf_counter(), time.process_time()
                    plan.export(path, rate_hz=args.rate)
                    times.append((time.perf_counter() - t0) * 1e3)
                    cpu.append((time.process_time() - c0) * 1e3)
                rows.append({"plan": name, "format": suffix, "points": samples.times.size,
                             "size_kb": path.stat().st_size / 1e3, "median_ms": statistics.median(times),
                             "max_ms": max(times), "cpu_median_ms": statistics.median(cpu),
                             "exact": exact(samples, read_back(path))})
            print(f"{name}: " + ", ".join(f"{r['format']} {r['median_ms']:.1f} ms" for r in rows[-len(FORMATS):]),
                  flush=True)
    flags = [f" --repeats {args.repeats}"] if args.repeats != 20 and not args.quick else []
    flags += [f" --rate {args.rate:g}"] if args.rate != 1000 else []
    command = "python benchmarks/export_speed.py" + "".join(flags) + (" --quick" if args.quick else "")
    worst = {suffix: max(r["median_ms"] for r in rows if r["format"] == suffix) for suffix in FORMATS}
    worst_cpu = {suffix: max(r["cpu_median_ms"] for r in rows if r["format"] == suffix) for suffix in FORMATS}
    lines = [
        header("Export to a robot: speed and round trip", command, env),
        f"`plan.export(path, rate_hz={args.rate:g})` (sampling, the safety check with its torques, writing) for "
        f"{len(TARGETS)} plans of the iiwa 7 at −45°, {repeats} timed exports per plan and format after a first one. "
        f"Each file is read back with its own library (csv, json, PyYAML, rosbags) and compared with the samples. "
        f"Wanted: ≤ {WANTED_MS:g} ms per format (median), every round trip exact. Wall time is what a caller "
        f"waits; on a shared machine it also counts other processes' turns, which the process's CPU time does not.",
        "",
        "| format | slowest plan's median, wall [ms] | ≤ 50 ms | slowest plan's median, CPU [ms] | ≤ 50 ms "
        "| round trips exact |",
        "|---|---|---|---|---|---|",
    ]
    for suffix in FORMATS:
        ok = "met" if worst[suffix] <= WANTED_MS else "NOT met"
        ok_cpu = "met" if worst_cpu[suffix] <= WANTED_MS else "NOT met"
        mine = [r for r in rows if r["format"] == suffix]
        lines.append(f"| {suffix} | {worst[suffix]:.1f} | {ok} | {worst_cpu[suffix]:.1f} | {ok_cpu} | "
                     f"{sum(r['exact'] for r in mine)}/{len(mine)} |")
    lines += ["", "## Per plan and format", "",
              "| plan | format | points | file [kB] | wall median [ms] | wall max [ms] | CPU median [ms] | exact |",
              "|---|---|---|---|---|---|---|---|"]
    lines += [f"| {r['plan']} | {r['format']} | {r['points']} | {r['size_kb']:.0f} | {r['median_ms']:.1f} | "
              f"{r['max_ms']:.1f} | {r['cpu_median_ms']:.1f} | {'yes' if r['exact'] else 'NO'} |" for r in rows]
    lines += ["", "## First export of each plan and format (not in the medians)", "",
              "The first export of a plan measures the gripper's delay in MuJoCo's release rig (cached after); the "
              "first of the run also imports MuJoCo and the writers' libraries.", "",
              "| plan | format | first export [ms] |", "|---|---|---|"]
    lines += [f"| {r['plan']} | {r['format']} | {r['first_ms']:.1f} |" for r in first]
    text = "\n".join(lines) + "\n"
    print(text)
    write_results("export_speed", args.quick, {"environment": env, "command": command, "rate_hz": args.rate,
                                               "repeats": repeats, "rows": rows, "first": first}, text)


if __name__ == "__main__":
    main()
