"""Issue 2, coverage: a target that some stroke within the limits can hit is not declared infeasible.

Random targets (seeded) in a generous region — 0.5–3.6 m from the base axis, any heading,
heights −0.5..0.5 m; even-numbered targets ask for exactly −45°, odd ones for an exact angle
uniform in −70°..−20° — go through ``tossopt.plan`` (iiwa 7, datasheet limits, free stroke).
Independently, a slower exhaustive multi-start search tries up to K random starts per target:
q_pre and q_post uniform in the joint ranges (inside the problem's margin), λ uniform in
0.1..0.9, τ uniform in 1..3 times the shortest τ the velocity limits allow for that stroke,
flight time uniform in 0.2..1.5 s, and the ramp variables consistent with the stroke. Each start is
solved with ``Planner.problem.solve``; a converged solution counts only if it also passes the full
checks (``Planner._finish``, which raises ``PlanCheckFailed`` otherwise). The search stops at
the first such solution.

A target is *hittable* if the exhaustive search or ``plan()`` produced a checked throw (a
returned plan passed the same checks, so it is proof too). Reported: the share of hittable targets
that ``plan()`` found (issue 2: ≥ 95 %), the misses with reproducers, and the targets the
exhaustive search missed but ``plan()`` found.

    python benchmarks/planner_coverage.py --quick    # 8 targets, 10 starts, < 60 s
    python benchmarks/planner_coverage.py            # 100 targets, 30 starts, 2 processes (~10 min)
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from planner_common import Progress, environment, header, markdown_table, run_jobs, write_results  # noqa: E402

REQUIRED = 0.95


def random_start(P, rng: np.random.Generator) -> np.ndarray:
    from tossopt import problem as pr
    lim, margin = P.robot.limits, P.problem.settings.position_margin
    lo, hi = lim.position_lower + margin, lim.position_upper - margin
    q_pre, q_post = rng.uniform(lo, hi), rng.uniform(lo, hi)
    u = q_post - q_pre
    tau_min = float(np.max(np.abs(u) / lim.velocity))
    tau = tau_min * rng.uniform(1.0, 3.0)
    x = np.zeros(pr.N_X)
    x[pr.IDX_PRE], x[pr.IDX_POST] = q_pre, q_post
    x[pr.IDX_LAM] = rng.uniform(0.1, 0.9)
    x[pr.IDX_TAU] = tau
    x[pr.IDX_FLIGHT] = rng.uniform(0.2, 1.5)
    x[pr.IDX_ACC] = float(np.min(lim.acceleration / np.maximum(np.abs(u), 1e-6)))
    x[pr.IDX_JERK] = float(np.min(lim.jerk / np.maximum(np.abs(u), 1e-6)))
    x[pr.IDX_PEAK] = min(float(np.max((u / (tau * lim.velocity)) ** 2)), 1.0)
    return x


def evaluate(job: tuple[int, list[float], float, int, int]) -> dict:
    import tossopt
    from tossopt import problem as pr
    from tossopt.errors import PlanCheckFailed
    from tossopt.planner import get_planner
    from tossopt.validation import parse_approach_angle

    index, target, angle_deg, starts, seed = job
    target_arr = np.array(target)
    angle = math.radians(angle_deg)
    P = get_planner("iiwa7", "datasheet", "free")
    out: dict = {"index": index, "target": target, "distance": math.hypot(target[0], target[1]),
                 "angle_deg": angle_deg}
    t0 = time.perf_counter()
    try:
        plan = tossopt.plan(target_arr, angle)
        out.update(plan_found=True, plan_reason="", plan_starts=plan.solver.starts_tried)
    except tossopt.InfeasibleThrow as exc:
        out.update(plan_found=False, plan_reason=exc.reason, plan_max_distance=exc.max_distance)
    out["plan_time"] = time.perf_counter() - t0

    rng = np.random.default_rng([seed, index])
    request = parse_approach_angle(angle)
    params = pr.parameters(target_arr, request.tan_low, request.tan_high)
    t1 = time.perf_counter()
    converged, check_failures, found_x = 0, [], None
    tried = 0
    for _ in range(starts):
        x0 = random_start(P, rng)
        tried += 1
        x, mult, ok, _status, _ = P.problem.solve(x0, params, exact_angle=request.exact)
        if not ok:
            continue
        converged += 1
        try:
            P._finish(target_arr, request, x, mult)
        except PlanCheckFailed as exc:
            check_failures.append(str(exc))
            continue
        found_x = x
        break
    out.update(exhaustive_found=found_x is not None, exhaustive_tried=tried,
               exhaustive_converged=converged, exhaustive_check_failures=check_failures,
               exhaustive_time=time.perf_counter() - t1,
               exhaustive_solution=None if found_x is None else found_x.tolist())
    out["hittable"] = out["plan_found"] or out["exhaustive_found"]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="8 targets, 10 starts, one process (CI)")
    parser.add_argument("-n", type=int, default=None, help="targets (default 100, quick 8)")
    parser.add_argument("--starts", type=int, default=None, help="random starts per target (30, quick 10)")
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--workers", type=int, default=None, help="processes (default 2, quick 1)")
    args = parser.parse_args()
    n = args.n or (8 if args.quick else 100)
    starts = args.starts or (10 if args.quick else 30)
    workers = args.workers or (1 if args.quick else 2)
    env = environment()
    rng = np.random.default_rng(args.seed)
    d = rng.uniform(0.5, 3.6, n)
    h = rng.uniform(-math.pi, math.pi, n)
    z = rng.uniform(-0.5, 0.5, n)
    free_angles = rng.uniform(-70.0, -20.0, n)
    jobs = []
    for i in range(n):
        angle = -45.0 if i % 2 == 0 else float(free_angles[i])
        jobs.append((i, [float(d[i] * math.cos(h[i])), float(d[i] * math.sin(h[i])), float(z[i])],
                     angle, starts, args.seed))
    print(f"planner coverage: {n} targets, up to {starts} random starts each, {workers} process(es)",
          flush=True)
    start = time.perf_counter()
    progress = Progress(n, "coverage", every=15.0)
    results = run_jobs(evaluate, jobs, workers, progress)
    wall = time.perf_counter() - start
    results.sort(key=lambda r: r["index"])
    hittable = [r for r in results if r["hittable"]]
    found = [r for r in hittable if r["plan_found"]]
    misses = [r for r in hittable if not r["plan_found"]]
    exh_only_missed = [r for r in results if r["plan_found"] and not r["exhaustive_found"]]
    by_exh = [r for r in results if r["exhaustive_found"]]
    found_of_exh = [r for r in by_exh if r["plan_found"]]
    share = len(found) / len(hittable) if hittable else math.nan
    share_exh = len(found_of_exh) / len(by_exh) if by_exh else math.nan
    met = share >= REQUIRED

    rows = [
        ["targets", n],
        ["plan() found", sum(r["plan_found"] for r in results)],
        ["exhaustive search found (checked)", len(by_exh)],
        ["hittable (either)", len(hittable)],
        ["neither (taken as not hittable)", n - len(hittable)],
        ["**share of hittable targets plan() found**", f"**{share:.1%}** (≥ {REQUIRED:.0%}: "
                                                        f"{'met' if met else 'NOT met'})"],
        ["share of exhaustive-search hits plan() found", f"{share_exh:.1%}"],
        ["plan() misses (hittable, declared infeasible)", len(misses)],
        ["exhaustive search missed, plan() found", len(exh_only_missed)],
        ["median plan() time [s]", float(np.median([r["plan_time"] for r in results]))],
        ["median exhaustive time [s]", float(np.median([r["exhaustive_time"] for r in results]))],
    ]
    table = markdown_table(["quantity", "value"], rows)
    bins = [0.5, 1.5, 2.5, 3.0, 3.3, 3.6]
    bin_rows = []
    for lo, hi in zip(bins[:-1], bins[1:]):
        g = [r for r in results if lo <= r["distance"] < hi]
        hg = [r for r in g if r["hittable"]]
        bin_rows.append([f"{lo:.1f}–{hi:.1f}", len(g), len(hg), sum(r["plan_found"] for r in hg),
                         sum(r["exhaustive_found"] for r in g)])
    bin_table = markdown_table(["distance [m]", "targets", "hittable", "plan() found",
                                "exhaustive found"], bin_rows)
    import tossopt
    miss_rows = []
    for r in misses:
        # The reproducer (full precision) and whether rounding the request to 1e-6 flips the outcome.
        r["reproducer"] = f"tossopt.plan({tuple(r['target'])!r}, math.radians({r['angle_deg']!r}))"
        try:
            tossopt.plan(tuple(round(v, 6) for v in r["target"]), math.radians(round(r["angle_deg"], 6)))
            reproduces = "found"
        except tossopt.InfeasibleThrow:
            reproduces = "infeasible too"
        r["rounded_1e-6"] = reproduces
        miss_rows.append([r["index"], "(" + ", ".join(f"{v:.3f}" for v in r["target"]) + ")",
                          f"{r['distance']:.2f}", f"{r['angle_deg']:.1f}", r["plan_reason"],
                          "; ".join(sorted(set(r["exhaustive_check_failures"]))) or "–",
                          f"`{r['reproducer']}`", reproduces])
    command = "python benchmarks/planner_coverage.py" + (" --quick" if args.quick else "")
    md = header("Planner coverage against an exhaustive multi-start search (issue 2)", command, env)
    md += (f"\n{n} random targets (seed {args.seed}) 0.5–3.6 m from the base axis, any heading, height "
           f"−0.5..0.5 m; even targets exactly −45°, odd ones an exact angle uniform in −70°..−20°. "
           f"iiwa 7, datasheet limits, free stroke. Exhaustive search: up to {starts} random starts "
           f"per target (random q_pre, q_post in the joint ranges, λ, τ, flight time), solved with "
           f"`Planner.problem.solve`, counted only if `Planner._finish` (the full checks) passes. "
           f"Wall time {wall:.0f} s with {workers} process(es).\n\n")
    md += table + "\n\n" + bin_table + "\n"
    if miss_rows:
        md += "\nplan() misses (a checked throw exists, plan() raised InfeasibleThrow):\n\n"
        md += markdown_table(["#", "target [m]", "dist [m]", "angle [°]", "plan() reason",
                              "checks failed by other converged random starts", "reproducer",
                              "plan() with the request rounded to 1e-6"], miss_rows) + "\n"
    if exh_only_missed:
        md += ("\nTargets plan() found that the exhaustive search did not (its random starts are "
               "not a proof of infeasibility): " + ", ".join(f"#{r['index']}" for r in exh_only_missed)
               + ".\n")
    print()
    print(md)
    data = {"benchmark": "planner_coverage", "quick": args.quick, "seed": args.seed, "n": n,
            "starts": starts, "workers": workers, "wall_time": wall, "environment": env,
            "summary": {"hittable": len(hittable), "found": len(found), "share": share,
                        "share_of_exhaustive_hits": share_exh, "requirement_met": met,
                        "misses": [r["index"] for r in misses]},
            "results": results}
    paths = write_results("planner_coverage", args.quick, data, md)
    print("wrote", *paths)


if __name__ == "__main__":
    main()
