"""Many threads through one shared planner at once: no crash, and the answers of a sequential run.

``--threads`` threads (8) each make ``-n`` requests (200) through one ``get_planner(robot, limits,
stroke)`` at the same time (they start together at a barrier). The requests are drawn from the
domain of ``planner_domain.py`` for that planner (seeded): distance 0.4 m to the reach, any
heading, the profile's heights, approach angles a third exact, a third ranges, a third ``None``.
The same requests are first planned one after the other in this thread (the reference), then by
the threads. Each answer must be the same: a plan with exactly the same ``solution`` array, or a
refusal (``InfeasibleThrow``) for a refusal. Anything else raised is a crash. Reported: crashes,
differing answers (with their requests), and the wall time of both runs.

    python benchmarks/planner_threads.py --quick    # 8 threads x 20 requests
    python benchmarks/planner_threads.py            # 8 threads x 200 requests
"""

from __future__ import annotations

import argparse
import math
import sys
import threading
import time
import traceback
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from planner_common import Progress, environment, header, markdown_table, write_results  # noqa: E402
from planner_domain import Request, clean_traceback, sample_requests  # noqa: E402


def answer(planner: Any, request: Request) -> tuple[str, Any]:
    """``("plan", solution)``, ``("refused", reason)`` or ``("crash", traceback)`` of one request."""
    from tossopt.errors import InfeasibleThrow

    try:
        plan = planner.plan(np.array(request.target), request.angle)
    except InfeasibleThrow as exc:
        return "refused", exc.reason
    except Exception:  # noqa: BLE001 - an untyped error is a finding, reported with its traceback
        return "crash", clean_traceback(traceback.format_exc())
    return "plan", np.array(plan.solution)


def same(a: tuple[str, Any], b: tuple[str, Any]) -> bool:
    """Whether two answers are the same: equal plans (bit for bit), or two refusals."""
    if a[0] != b[0]:
        return False
    if a[0] == "plan":
        return bool(a[1].shape == b[1].shape and np.array_equal(a[1], b[1]))
    return a[0] == "refused"


def threaded(planner: Any, requests: list[Request], threads: int) -> tuple[list[tuple[str, Any]], float]:
    """The answers of ``requests`` made by ``threads`` threads at once (thread k makes every
    ``threads``-th request from k), and the wall time from the barrier to the last answer."""
    answers: list[tuple[str, Any] | None] = [None] * len(requests)
    barrier = threading.Barrier(threads + 1)
    lock, ticker = threading.Lock(), Progress(len(requests), "threads")

    def work(k: int) -> None:
        barrier.wait()
        for i in range(k, len(requests), threads):
            answers[i] = answer(planner, requests[i])
            with lock:
                ticker.step()

    workers = [threading.Thread(target=work, args=(k,)) for k in range(threads)]
    for w in workers:
        w.start()
    barrier.wait()
    t0 = time.perf_counter()
    for w in workers:
        w.join()
    wall = time.perf_counter() - t0
    return [a if a is not None else ("crash", "no answer (the thread died)") for a in answers], wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="20 requests per thread")
    parser.add_argument("-n", type=int, default=None, help="requests per thread (default 200, quick 20)")
    parser.add_argument("--threads", type=int, default=8)
    parser.add_argument("--robot", default="iiwa7")
    parser.add_argument("--limits", default="datasheet")
    parser.add_argument("--stroke", default="free")
    parser.add_argument("--seed", type=int, default=12)
    args = parser.parse_args()
    per_thread = args.n or (20 if args.quick else 200)
    env = environment()
    from tossopt.planning.planner import get_planner

    planner = get_planner(args.robot, args.limits, args.stroke)
    planner.table  # noqa: B018 - built before either run
    planner.prepare()  # (once per machine; a map or atlas completing between the runs would change answers)
    answer(planner, Request(args.robot, args.limits, args.stroke, (1.5, -0.5, 0.1), math.radians(-40), "exact"))
    requests = sample_requests(np.random.default_rng(args.seed), args.threads * per_thread,
                               ((args.robot, args.limits, args.stroke),))
    print(f"threads: {len(requests)} requests to {args.robot}/{args.limits}/{args.stroke}, first one after the "
          f"other, then {args.threads} threads at once", flush=True)
    ticker, reference = Progress(len(requests), "sequential"), []
    t0 = time.perf_counter()
    for request in requests:
        reference.append(answer(planner, request))
        ticker.step()
    sequential_wall = time.perf_counter() - t0
    answers, threaded_wall = threaded(planner, requests, args.threads)

    crashes = [(i, a[1]) for i, a in enumerate(answers) if a[0] == "crash"]
    crashes += [(i, a[1]) for i, a in enumerate(reference) if a[0] == "crash"]
    differ = [i for i, (a, b) in enumerate(zip(reference, answers)) if not same(a, b)]
    counts = {kind: sum(a[0] == kind for a in reference) for kind in ("plan", "refused", "crash")}
    rows = [["requests", f"{len(requests)} ({args.threads} threads × {per_thread})", ""],
            ["sequential: plans / refusals / crashes", f"{counts['plan']} / {counts['refused']} / {counts['crash']}",
             ""],
            ["crashes (either run)", len(crashes), "0: " + ("met" if not crashes else "NOT met")],
            ["answers differing from the sequential run", len(differ), "0: " + ("met" if not differ else "NOT met")],
            ["wall time, sequential [s]", sequential_wall, ""],
            [f"wall time, {args.threads} threads [s]", threaded_wall, ""],
            ["sequential / threaded wall time", sequential_wall / threaded_wall, ""]]

    def kind(a: tuple[str, Any]) -> str:
        return a[0] if a[0] != "refused" else f"refused ({a[1]})"

    differ_rows = [[requests[i].describe(), kind(reference[i]), kind(answers[i])] for i in differ]
    command = " ".join(["python benchmarks/planner_threads.py", *sys.argv[1:]])
    md = header("Many threads through one shared planner", command, env)
    md += (f"\nOne `get_planner({args.robot!r}, {args.limits!r}, {args.stroke!r})`; {len(requests)} requests "
           f"(seed {args.seed}) from the domain of `planner_domain.py`, planned one after the other, then "
           f"by {args.threads} threads at once (thread k makes every {args.threads}th request from k). Same "
           f"answer: the same `solution` array bit for bit, or a refusal for a refusal.\n\n")
    md += markdown_table(["quantity", "value", "target"], rows) + "\n\n"
    md += f"## Answers that differ ({len(differ)})\n\n"
    md += (markdown_table(["request", "sequential", "threaded"], differ_rows) if differ_rows else "None.") + "\n\n"
    md += f"## Crashes ({len(crashes)})\n\n"
    md += "".join(f"- {requests[i].describe()}\n\n```\n{text.rstrip()}\n```\n" for i, text in crashes) or "None.\n"
    print()
    print(md)
    data = {"benchmark": "planner_threads", "quick": args.quick, "seed": args.seed, "threads": args.threads,
            "per_thread": per_thread, "planner": [args.robot, args.limits, args.stroke], "environment": env,
            "sequential_wall": sequential_wall, "threaded_wall": threaded_wall, "counts": counts,
            "crashes": [{"request": requests[i].describe(), "traceback": t} for i, t in crashes],
            "differ": [{"request": requests[i].describe(), "sequential": kind(reference[i]),
                        "threaded": kind(answers[i])} for i in differ]}
    paths = write_results("planner_threads", args.quick, data, md)
    print("wrote", *(p.name for p in paths))
    if crashes or differ:
        sys.exit(1)


if __name__ == "__main__":
    main()
