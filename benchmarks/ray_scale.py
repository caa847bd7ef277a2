"""Ray against the local pool: the robustness benchmark's jobs both ways, wall time and throughput per worker.

    python benchmarks/ray_scale.py              # the robustness quick grid (6 targets), once each way
    python benchmarks/ray_scale.py --repeats 2  # alternating local, Ray, local, Ray; medians
    python benchmarks/ray_scale.py --full       # the whole reach grid (168 targets), written as ray_scale_full.*

The same jobs (each target of the reach grid under every scenario of
:data:`tossopt.eval.robustness.SCENARIOS`, with the compensated, seed and closed-loop controllers) run
on the local pool of ``--workers`` spawned processes and on a local Ray cluster of ``--workers``
CPUs started for the run (its start timed apart, and stopped after). Both runs' records must be
the same but for their measured times. Throughput per worker: throws (one per target, scenario and
controller; a closed-loop one is two throws and a re-plan) per second of the run's wall time per
worker, the figure to size a cluster by. Writes ``benchmarks/results/ray_scale[_full].md`` and ``.json``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))
from planner_common import environment, header, markdown_table, write_results  # noqa: E402
from robustness import robustness_jobs, run  # noqa: E402

from tossopt.eval.cluster import connect  # noqa: E402
from tossopt.eval.grids import reach_grid  # noqa: E402
from tossopt.eval.robustness import CONTROLLERS  # noqa: E402

BOUND = 1.2
"""The Ray run's wall time, its cluster's start included, wanted within this factor of the local pool's."""
TIMES = {"wall_time", "plan_time"}
"""The records' measured times: the only fields the executor may change."""


def outcome(records: list[Any]) -> list[str]:
    """Every field but the measured times, exactly (``repr`` keeps every bit of a float, and NaN)."""
    return [repr({k: v for k, v in asdict(r).items() if k not in TIMES}) for r in records]


def differences(local: list[Any], other: list[Any]) -> list[str]:
    """The fields (but the measured times) in which ``other``'s records differ from ``local``'s."""
    fields = set()
    for a, b in zip(local, other):
        fields |= {k for k, v in asdict(a).items() if k not in TIMES and repr(v) != repr(getattr(b, k))}
    return sorted(fields) + (["count"] if len(local) != len(other) else [])


def local_run(jobs: list[Any], workers: int) -> dict[str, Any]:
    started = time.perf_counter()
    records = run(jobs, workers)
    return {"records": records, "start": 0.0, "run": time.perf_counter() - started}


def ray_run(jobs: list[Any], workers: int) -> dict[str, Any]:
    started = time.perf_counter()
    ray = connect(None, workers)
    start = time.perf_counter() - started
    try:
        records = run(jobs, workers, "ray")
    finally:
        ray.shutdown()
    return {"records": records, "start": start, "run": time.perf_counter() - started - start}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true", help="the whole reach grid (168 targets) instead of 6")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=1, help="runs each way, alternating (medians reported)")
    args = parser.parse_args()
    env = environment()
    import ray

    env["ray"] = ray.__version__
    controllers = CONTROLLERS[:3]
    targets = reach_grid(small=not args.full)
    jobs = robustness_jobs(targets, controllers, 0)
    print(f"ray scale: {len(jobs)} targets, {args.workers} workers, {args.repeats} run(s) each way", flush=True)
    runs: dict[str, list[dict[str, Any]]] = {"local": [], "ray": []}
    for _ in range(args.repeats):
        runs["local"].append(local_run(jobs, args.workers))
        runs["ray"].append(ray_run(jobs, args.workers))
        print(f"  local {runs['local'][-1]['run']:.1f} s; Ray start {runs['ray'][-1]['start']:.1f} s + "
              f"run {runs['ray'][-1]['run']:.1f} s", flush=True)
    reference = outcome(runs["local"][0]["records"])
    identical = all(outcome(r["records"]) == reference for way in runs.values() for r in way)
    differing = [differences(runs["local"][0]["records"], r["records"]) for r in runs["ray"]]
    throws = len(runs["local"][0]["records"])

    def median(way: str, key: str) -> float:
        return statistics.median(r[key] for r in runs[way])

    local_wall = median("local", "run")
    ray_start, ray_run_time = median("ray", "start"), median("ray", "run")
    ray_wall = statistics.median(r["start"] + r["run"] for r in runs["ray"])
    ratio = ray_wall / local_wall
    rows = [
        ["local pool (spawned processes)", f"{local_wall:.1f}", "—", f"{local_wall:.1f}", "1.00",
         f"{throws / local_wall / args.workers:.2f}", f"{len(jobs) / local_wall / args.workers * 60:.1f}"],
        ["Ray, local cluster started for the run", f"{ray_wall:.1f}", f"{ray_start:.1f}", f"{ray_run_time:.1f}",
         f"{ratio:.2f}", f"{throws / ray_run_time / args.workers:.2f}",
         f"{len(jobs) / ray_run_time / args.workers * 60:.1f}"],
    ]
    command = "python benchmarks/ray_scale.py" + (" --full" if args.full else "") + (
        f" --workers {args.workers}" if args.workers != 2 else "") + (
        f" --repeats {args.repeats}" if args.repeats != 1 else "")
    md = header("Evaluations on Ray beside the local pool", command, env)
    md += (
        f"\nThe robustness benchmark's jobs ({'reach grid' if args.full else 'reach grid (small)'}: "
        f"{len(jobs)} targets × {len(jobs[0][5])} scenarios × {len(controllers)} controllers = {throws} throws), "
        f"run on {args.workers} workers each way, {args.repeats} time(s), alternating (medians): tossopt's local "
        f"pool of spawned processes, and a local Ray {env['ray']} cluster of {args.workers} CPUs started for the "
        f"run (`executor=\"ray\"`; the start is Ray's own, paid once per process; on an existing cluster it is "
        f"a connection). Throughput per worker: throws per second of the run per worker (a closed-loop throw "
        f"is two simulations and a re-plan), and targets per minute per worker, to size a cluster by: N "
        f"workers this fast run about N times as many, while there are more targets than workers (a job is one "
        f"target; this machine cannot measure more than 2).\n\n"
        f"**Ray's wall time, its cluster's start included: {ratio:.2f}× the local pool's (wanted: ≤ {BOUND:g}×, "
        f"{'met' if ratio <= BOUND else 'NOT met'}); records identical to the local pool's but for their "
        f"measured times: {'yes' if identical else 'NO, in ' + ', '.join(sorted(set(sum(differing, []))))} "
        f"({throws} throws); "
        f"{throws / ray_run_time / args.workers:.2f} throws/s per Ray worker.**\n\n"
        + markdown_table(["executor", "wall [s]", "of which cluster start [s]", "run [s]", "wall / local pool's",
                          "throws/s per worker", "targets/min per worker"], rows) + "\n"
        + "\nEach run [s], in order: " + "; ".join(f"local {lo['run']:.1f}, Ray {ra['start']:.1f} + {ra['run']:.1f}"
                                                     for lo, ra in zip(runs["local"], runs["ray"]))
        + f". Load average at the end {os.getloadavg()[0]:.2f}: on a shared machine wall times drift with the "
        f"others' load, so compare the two executors within a run.\n"
    )
    print()
    print(md)
    data = {"benchmark": "ray_scale", "full": args.full, "workers": args.workers, "repeats": args.repeats,
            "environment": env, "command": command, "targets": len(jobs), "throws": throws,
            "identical": identical, "differing_fields": differing, "bound": BOUND,
            "met": ratio <= BOUND and identical,
            "summary": {"local_wall": local_wall, "ray_wall": ray_wall, "ray_start": ray_start,
                        "ray_run": ray_run_time, "ratio": ratio,
                        "throws_per_second_per_worker_local": throws / local_wall / args.workers,
                        "throws_per_second_per_worker_ray": throws / ray_run_time / args.workers},
            "runs": {way: [{"start": r["start"], "run": r["run"]} for r in rs] for way, rs in runs.items()}}
    name = "ray_scale_full" if args.full else "ray_scale"
    paths = write_results(name, False, data, md)
    print("wrote", *(p.name for p in paths))


if __name__ == "__main__":
    main()
