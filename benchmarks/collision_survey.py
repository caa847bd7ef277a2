"""Collision survey: the motion safety check on the planner's throws: clearances, cost, refusals.

Plans random targets (horizontal distance 0.8–3.0 m, any heading, height −0.5..0.5 m, approach
angle −30..−75°) with ``tossopt.plan`` (refusals are counted and skipped). ``plan()`` runs the
check itself, so every returned plan is safe; reported are how many solutions the check refused
on the way (the "unsafe motion" entries of ``plan.solver.rejected``, the starts that failed
before the one returned: the planner then went on to its next start), by which
pair, the returned plans' clearances, and the check's time, re-run on every returned plan
(``tossopt.checks.check_motion``, best of 5 runs per plan, one process).

    python benchmarks/collision_survey.py --quick    # 20 targets, < 1 min
    python benchmarks/collision_survey.py            # 200 targets (about 2 min)
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from planner_common import (  # noqa: E402
    Progress,
    environment,
    header,
    markdown_table,
    percentile,
    random_targets,
    write_results,
)


def kind(problem: str) -> str:
    """The failed check in a few words: the pair, the link and the plane, or the ball and the link."""
    if problem.startswith("the released ball"):
        return "ball after release – " + problem.split(" of ", 1)[1].split(" (")[0]
    if "base plane" in problem:
        return problem.split(" comes within")[0] + " – base plane"
    return problem.split(" come within")[0].replace(" and ", " – ")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="20 targets")
    parser.add_argument("-n", type=int, default=None)
    parser.add_argument("--seed", type=int, default=11)
    args = parser.parse_args()
    n = args.n or (20 if args.quick else 200)
    env = environment()
    import tossopt
    from tossopt.checks import check_motion, safety_checker

    rng = np.random.default_rng(args.seed)
    targets = random_targets(rng, n, (0.8, 3.0), (-0.5, 0.5))
    angles = -np.radians(rng.uniform(30.0, 75.0, n))
    tossopt.plan((1.8, 0.6, 0.0), -0.785)  # builds the planner and the checker
    safety_checker(tossopt.load_robot("iiwa7"))
    rows, refused, progress = [], Counter(), Progress(n, "survey")
    for target, angle in zip(targets, angles):
        progress.step()
        try:
            plan = tossopt.plan(target, float(angle))
        except tossopt.TossoptError as exc:
            refused[type(exc).__name__] += 1
            continue
        args_ = (plan.robot, plan.trajectory, plan.release.position, plan.release.velocity)
        runs = []
        for _ in range(5):
            start = time.perf_counter()
            report = check_motion(*args_)
            runs.append(time.perf_counter() - start)
        rows.append({"target": target, "angle": float(angle), "duration": plan.trajectory.duration,
                     "time": min(runs), "samples": report.samples, "self": report.self_distance,
                     "pair": " – ".join(report.self_pair), "floor": report.floor_height,
                     "floor_link": report.floor_link, "ball": report.ball_distance, "ball_link": report.ball_link,
                     "problems": list(report.problems),
                     "rejected_unsafe": [r for r in plan.solver.rejected if "unsafe motion" in r]})
    unsafe = [r for r in rows if r["problems"]]  # none, unless plan() let an unsafe throw through
    caught = [r for r in rows if r["rejected_unsafe"]]
    by_kind = Counter(kind(p.split("unsafe motion: ", 1)[1].split("; ")[0]) for r in caught
                      for p in r["rejected_unsafe"])
    times = [r["time"] * 1e3 for r in rows]
    closest = Counter(r["pair"] for r in rows)
    md = [header("Motion safety check on planned throws",
                 "python benchmarks/collision_survey.py" + (" --quick" if args.quick else ""), env)]
    md.append(f"{n} random targets (0.8–3.0 m, any heading, height −0.5..0.5 m, angle −30..−75°), seed "
              f"{args.seed}: **{len(rows)} planned**, {sum(refused.values())} refused by the planner "
              f"({', '.join(f'{v} {k}' for k, v in refused.items()) or 'none'}).\n")
    md.append(f"**Returned plans that fail the check when re-run: {len(unsafe)} of {len(rows)}.** "
              f"Plans for which the check refused an earlier solution (the planner then found this one): "
              f"{len(caught)} ({100 * len(caught) / max(len(rows), 1):.1f}%). Margins 5 mm; the certificate "
              "covers the motion between samples.\n")
    md.append(markdown_table(["check that refused a solution on the way", "times"],
                             sorted(by_kind.items(), key=lambda kv: -kv[1]) or [("none", 0)]))
    md.append("\nClosest self pair per plan: " + ", ".join(f"{k} {v}" for k, v in closest.most_common()) + ".\n")
    md.append(markdown_table(
        ["quantity", "min", "median", "max"],
        [["self distance [mm] (a lower bound from capsules where they certify)",
          *(1e3 * f(np.array([r["self"] for r in rows])) for f in (np.min, np.median, np.max))],
         ["lowest link height [mm]", *(1e3 * f(np.array([r["floor"] for r in rows]))
                                       for f in (np.min, np.median, np.max))],
         ["ball gap after release [mm]", *(1e3 * f(np.array([r["ball"] for r in rows]))
                                           for f in (np.min, np.median, np.max))],
         ["configurations evaluated", *(f(np.array([r["samples"] for r in rows]))
                                        for f in (np.min, np.median, np.max))],
         ["check time [ms] (best of 5)", min(times), percentile(times, 50), max(times)]]))
    md.append(f"\nCheck time p90 {percentile(times, 90):.3f} ms. Trajectory durations "
              f"{min(r['duration'] for r in rows):.2f}–{max(r['duration'] for r in rows):.2f} s.\n")
    if unsafe:
        md.append("\nRefused plans:\n")
        md.append(markdown_table(["target [m]", "angle [°]", "problem"],
                                 [[np.array2string(r["target"], precision=2), f"{math.degrees(r['angle']):.1f}",
                                   "; ".join(r["problems"])] for r in unsafe]))
    data = {"environment": env, "n": n, "planned": len(rows), "refused": dict(refused), "rows": rows,
            "unsafe": len(unsafe), "caught": len(caught), "by_kind": dict(by_kind)}
    json_path, md_path = write_results("collision_survey", args.quick, data, "\n".join(md))
    print("\n".join(md))
    print("wrote", json_path.name, md_path.name)


if __name__ == "__main__":
    main()
