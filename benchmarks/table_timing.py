"""The measurement behind the release table's ``TIMING_WEIGHT``: what ranking table throws by
how fast their landing moves with the release instant costs and buys.

For each weight, the same requests are planned by the same prepared planners (reach map and
atlas complete, from the cache): the planner-domain sample (``planner_domain.sample_requests``,
every robot × profile × stroke, exact angles, ranges and ``None``) and the small reach grid at
−45° (iiwa 7, datasheet limits: the robustness benchmark's targets). For each plan its
``checks.release_sensitivity`` [mm per ms] (the landing's speed with the release instant),
whether the table's throw was taken as it stood, and the call's time. Weight 0 ranks by the peak
joint speed ratio alone (the gentlest first).

    python benchmarks/table_timing.py [--requests 96] [--weights 0 0.01 0.02 0.04 0.08 0.16]

Writes benchmarks/results/table_timing.{json,md}.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from planner_common import Progress, environment, header, markdown_table, percentile, write_results  # noqa: E402
from planner_domain import CONFIGS, planner_for, sample_requests  # noqa: E402

from tossopt.errors import InfeasibleThrow  # noqa: E402
from tossopt.eval.grids import reach_grid  # noqa: E402
from tossopt.planning import table  # noqa: E402

WEIGHTS = (0.0, 0.01, 0.02, 0.04, 0.08, 0.16)


def jobs(n: int, seed: int) -> list[tuple[str, tuple[str, str, str], np.ndarray, Any]]:
    """(group, planner key, target, approach-angle argument) of every request, in order."""
    out = [("domain", (r.robot, r.limits, r.stroke), np.array(r.target), r.angle)
           for r in sample_requests(np.random.default_rng([seed, 7]), n)]
    out += [("reach grid", ("iiwa7", "datasheet", "free"), np.array(t, float), math.radians(-45.0))
            for t in reach_grid(small=True)]
    return out


def run(weight: float, requests: list, ticker: Progress) -> list[dict[str, Any]]:
    table.TIMING_WEIGHT = weight
    rows = []
    for group, key, target, angle in requests:
        began = time.perf_counter()
        try:
            plan = planner_for(*key).plan(target, angle)
        except InfeasibleThrow:
            plan = None
        rows.append({"group": group, "planned": plan is not None, "time": time.perf_counter() - began,
                     "sensitivity": plan.checks.release_sensitivity if plan else math.nan,
                     "as_is": bool(plan and plan.solver.iterations == 0)})
        ticker.step()
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--requests", type=int, default=96, help="planner-domain requests")
    parser.add_argument("--weights", type=float, nargs="+", default=list(WEIGHTS))
    parser.add_argument("--seed", type=int, default=11)
    args = parser.parse_args()
    env = environment()
    began = time.time()
    for key in CONFIGS:
        planner_for(*key).prepare()
    requests = jobs(args.requests, args.seed)
    chosen = table.TIMING_WEIGHT
    ticker = Progress(len(requests) * len(args.weights), "weights")
    # Interleaved rounds, so that the machine's load falls on every weight alike.
    results: dict[float, list] = {w: [] for w in args.weights}
    for start in range(0, len(requests), 8):
        for weight in args.weights:
            results[weight] += run(weight, requests[start:start + 8], ticker)
    table.TIMING_WEIGHT = chosen
    summary = []
    for weight in args.weights:
        for group in ("domain", "reach grid"):
            rows = [r for r in results[weight] if r["group"] == group]
            planned = [r for r in rows if r["planned"]]
            sens = [r["sensitivity"] for r in planned]
            summary.append({"weight": weight, "group": group, "requests": len(rows), "planned": len(planned),
                            "as_is": sum(r["as_is"] for r in planned),
                            "sensitivity_median": percentile(sens, 50) if sens else math.nan,
                            "sensitivity_p90": percentile(sens, 90) if sens else math.nan,
                            "time_median": percentile([r["time"] for r in rows], 50)})
    command = "python benchmarks/table_timing.py" + (f" --requests {args.requests}" if args.requests != 96 else "") + (
        f" --seed {args.seed}" if args.seed != 11 else "") + (
        " --weights " + " ".join(f"{w:g}" for w in args.weights) if tuple(args.weights) != WEIGHTS else "")
    md = [header("Ranking table throws by their release timing", command, env),
          f"{args.requests} planner-domain requests (seed {args.seed}; every robot, profile and stroke) and the "
          f"small reach grid at −45° (iiwa 7, datasheet limits), planned at each weight of the landing's speed "
          f"with the release instant beside the peak joint speed ratio in the table's score (the package's: "
          f"{chosen:g}); rounds of 8 requests interleaved between the weights. Sensitivity: the plan's "
          f"`checks.release_sensitivity` [mm per ms]. As it stood: the table's throw passed every check "
          f"without IPOPT. Total {(time.time() - began) / 60:.1f} min.\n",
          markdown_table(["weight [s/m]", "requests", "planned", "as it stood", "sensitivity median [mm/ms]",
                          "p90", "time median [ms]"],
                         [[f"{s['weight']:g}", f"{s['group']}: {s['requests']}", s["planned"], s["as_is"],
                           f"{s['sensitivity_median']:.1f}", f"{s['sensitivity_p90']:.1f}",
                           f"{s['time_median'] * 1e3:.1f}"] for s in summary])]
    paths = write_results("table_timing", False, {"benchmark": "table_timing", "env": env, "args": vars(args),
                                                  "summary": summary, "rows": results}, "\n".join(md))
    print("\n".join(md))
    print("wrote", *paths)


if __name__ == "__main__":
    main()
