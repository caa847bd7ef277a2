"""The fixed stroke line's closed-form verdicts and starts (``tossopt.planning.line``), measured.

Requests of the planner domain on the seed's A4/A6 line (``planner_domain.sample_requests``:
iiwa 7 and 14, datasheet and seed limits, a third exact angles, a third ranges, a third
``None``; distance 0.4 m to the reach, heights ±1 m, ±4 m under seed limits). Each is planned
twice in the same process, in alternating order: by ``plan()`` as shipped, and by the search
without the line's verdict and starts (``line.excludes`` → False, ``line.starts`` → none: the
planner before them). Then:

- every request the verdict refuses is given to the exhaustive multi-start reference
  (``reference.exhaustive(starts=64)``): a plan there would be a wrong verdict (target: none);
- every refusal (as shipped) that reports approach angles is planned again at the middle of
  them, an exact angle (target: each plans);
- every plan is checked independently (``planner_domain.independent_defect``).

    python benchmarks/line_verdicts.py [--requests 192] [--workers 2]

Writes benchmarks/results/line_verdicts.{json,md}.
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from planner_common import environment, header, markdown_table, percentile, write_results  # noqa: E402
from planner_domain import (  # noqa: E402
    CONFIGS,
    KINDS,
    Request,
    attempt,
    planner_for,
    run_pool,
    sample_requests,
    summary,
)

LINE_CONFIGS = tuple(c for c in CONFIGS if c[2] == "seed")


def without_line() -> Any:
    """A context in which the search runs without the line's verdict and starts."""
    import contextlib

    from tossopt.planning import line

    @contextlib.contextmanager
    def patched() -> Any:
        excludes, starts = line.excludes, line.starts
        line.excludes, line.starts = (lambda *args: False), (lambda *args: [])
        try:
            yield
        finally:
            line.excludes, line.starts = excludes, starts

    return patched()


def job(item: tuple[int, Request]) -> dict[str, Any]:
    from tossopt.planning import line
    from tossopt.validation import parse_approach_angle

    index, request = item
    planner, target = planner_for(request.robot, request.limits, request.stroke), np.array(request.target)
    began = time.perf_counter()
    excluded = line.excludes(line.throws_to(planner, target, parse_approach_angle(request.angle)))
    verdict_time = time.perf_counter() - began
    results: dict[str, dict[str, Any]] = {}
    for variant in (("shipped", "search alone") if index % 2 == 0 else ("search alone", "shipped")):
        if variant == "shipped":
            results[variant] = summary(attempt(request))
        else:
            with without_line():
                results[variant] = summary(attempt(request))
    row: dict[str, Any] = {"index": index, "request": asdict(request), "excluded": excluded,
                           "verdict_time": verdict_time, **results}
    if excluded:
        row["reference"] = summary(attempt(request, reference=True))
    angles = results["shipped"].get("feasible_angles")
    if results["shipped"]["refused"] and angles is not None:
        middle = Request(request.robot, request.limits, request.stroke, request.target, 0.5 * (angles[0] + angles[1]),
                         "exact")
        row["suggestion"] = summary(attempt(middle))
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--requests", type=int, default=192, help="requests on the seed's line")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=17)
    args = parser.parse_args()
    env = environment()
    began = time.time()
    from tossopt.planning import line

    for key in LINE_CONFIGS:  # the reach maps, atlases and line families made before timing (maps from the cache)
        planner_for(*key).prepare()
        line.family(planner_for(*key))
    requests = sample_requests(np.random.default_rng([args.seed, 5]), args.requests, LINE_CONFIGS)
    rows = run_pool(job, list(enumerate(requests)), args.workers, "line requests")

    def stats(kind: str | None) -> list[Any]:
        chosen = [r for r in rows if kind is None or r["request"]["kind"] == kind]
        excluded = [r for r in chosen if r["excluded"]]
        out: list[Any] = [kind or "all", len(chosen), len(excluded),
                          sum(r["reference"]["planned"] for r in excluded)]
        for variant in ("shipped", "search alone"):
            out += [sum(r[variant]["planned"] for r in chosen),
                    percentile([r[variant]["time"] for r in chosen if r[variant]["planned"]], 50) * 1e3,
                    percentile([r[variant]["time"] for r in chosen if r[variant]["refused"]], 50) * 1e3,
                    percentile([r[variant]["time"] for r in chosen], 50) * 1e3]
        return out

    table = [stats(kind) for kind in (*KINDS, None)]
    defects = [(r["request"], variant, r[variant]["wrong"] or r[variant]["crash"]) for r in rows
               for variant in ("shipped", "search alone") if r[variant]["wrong"] or r[variant]["crash"]]
    suggestions = [r for r in rows if "suggestion" in r]
    lost = [r["request"] for r in rows if r["search alone"]["planned"] and not r["shipped"]["planned"]]
    gained = [r["request"] for r in rows if r["shipped"]["planned"] and not r["search alone"]["planned"]]
    command = "python benchmarks/line_verdicts.py" + "".join(
        f" --{name} {value}" for name, value, default in (("requests", args.requests, 192),
                                                        ("workers", args.workers, 2), ("seed", args.seed, 17))
        if value != default)
    md = [header("The seed's line decided in closed form", command, env),
          f"{args.requests} planner-domain requests on the seed's A4/A6 line (iiwa 7 and 14, datasheet and seed "
          f"limits; seed {args.seed}), each planned by `plan()` as shipped and by the search without the line's "
          f"verdict and starts, in one process ({args.workers} processes side by side), in alternating order. "
          f"Times are medians [ms] (the verdict alone: {percentile([r['verdict_time'] for r in rows], 50) * 1e3:.2f}"
          f" ms). Total {(time.time() - began) / 60:.1f} min.\n",
          markdown_table(["angle", "requests", "refused by the verdict", "of those planned by the reference",
                          "planned", "planned [ms]", "refused [ms]", "all [ms]",
                          "planned (search alone)", "planned [ms]", "refused [ms]", "all [ms]"], table),
          "",
          f"- Refusals by the verdict that the exhaustive reference (64 starts) plans: "
          f"**{sum(r['reference']['planned'] for r in rows if r['excluded'])}** of "
          f"{sum(r['excluded'] for r in rows)} (target: none).",
          f"- Refusals (as shipped) that report approach angles, planned again at their middle: "
          f"{sum(r['suggestion']['planned'] for r in suggestions)} of {len(suggestions)} planned.",
          f"- Planned by the search alone but not as shipped: {len(lost)}; as shipped but not by the search "
          f"alone: {len(gained)}.",
          f"- Defects (a plan failing the independent check, an untyped error): {len(defects)}."]
    md += [f"  - {d}" for d in defects[:10]]
    md += [f"- lost: {r}" for r in lost[:10]]
    paths = write_results("line_verdicts", False, {"benchmark": "line_verdicts", "env": env, "args": vars(args),
                                                   "table": table, "rows": rows, "lost": lost, "gained": gained,
                                                   "defects": defects}, "\n".join(md))
    print("\n".join(md))
    print("wrote", *paths)


if __name__ == "__main__":
    main()
