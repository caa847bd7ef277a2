"""Playback export: size and write time of the self-contained HTML playback.

Plans, simulates and exports one throw (the README's, (1.8, 0.6, 0) at −45°) several times and
reports the HTML size and the time ``tossopt.viz.save_html`` takes (server start included), for
the plan and for its simulation. Writes ``benchmarks/results/viz_export.{md,json}``.
Usage: ``python benchmarks/viz_export.py [--repeats N]``.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import tempfile
import time
from pathlib import Path

import tossopt
from tossopt.viz import save_html

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from planner_common import environment, header  # noqa: E402

TARGET = (1.8, 0.6, 0.0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    env = environment()
    plan = tossopt.plan(TARGET, math.radians(-45))
    result = tossopt.simulate(plan)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, what in (("plan", plan), ("simulation", result)):
            times, sizes = [], []
            for k in range(args.repeats):
                path = Path(tmp) / f"{name}{k}.html"
                t0 = time.perf_counter()
                save_html(what, path, plan=plan)
                times.append(time.perf_counter() - t0)
                sizes.append(path.stat().st_size)
            rows.append({"input": name, "size_mb": max(sizes) / 1e6, "median_s": statistics.median(times),
                         "max_s": max(times)})
    command = "python benchmarks/viz_export.py" + (f" --repeats {args.repeats}" if args.repeats != 5 else "")
    lines = [
        header("Playback export", command, env),
        f"Throw to {TARGET} at −45°, {args.repeats} exports each. Wanted: ≤ 3 MB written in ≤ 2 s.",
        "",
        "| input | HTML size [MB] | write time median [s] | write time max [s] | ≤ 3 MB and ≤ 2 s |",
        "|---|---|---|---|---|",
    ]
    for row in rows:
        ok = "yes" if row["size_mb"] <= 3 and row["max_s"] <= 2 else "NO"
        lines.append(f"| {row['input']} | {row['size_mb']:.2f} | {row['median_s']:.2f} | {row['max_s']:.2f} | {ok} |")
    text = "\n".join(lines) + "\n"
    print(text)
    out = HERE / "results"
    (out / "viz_export.md").write_text(text)
    (out / "viz_export.json").write_text(json.dumps({"environment": env, "command": command, "rows": rows}, indent=2))


if __name__ == "__main__":
    main()
