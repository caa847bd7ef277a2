"""The planner over the whole domain users ask for: coverage, monotone limits, the seed's grid, speed.

The domain (seeded): robots iiwa7 and iiwa14, limits "datasheet" and "seed", strokes "free" and
"seed"; horizontal distance uniform from 0.4 m (the nearest accepted) to the reach (3.3 m under
datasheet limits, 6 m under seed limits), heading uniform in (−π, π], height uniform in −1..1 m
(−4..4 m under seed limits); approach angle a third exact (uniform in −80°..−15°), a third ranges
(low, high) of width 10°–40° inside −85°..−5°, a third ``None``. Requests cycle through the
(robot, limits, stroke, angle kind) groups, so each group gets the same number.

1. **Coverage.** Each request goes through ``Planner.plan(target, angle)`` (default budget) and
   through the slow multi-start reference ``tossopt.planning.reference.exhaustive(planner, target, request,
   starts=64)``. Of the targets the reference hits, the share ``plan()`` hits too (target ≥ 99 %),
   and the targets ``plan()`` hits that the reference missed.
2. **Monotone.** Requests ``plan()`` plans under datasheet limits, planned again under the
   relaxed seed limits (same robot, stroke, request): the share planned (target 100 %).
3. **The seed's grid.** The 175 integer targets in [−5, −1] × [1, 5] × [−3, 3] m, iiwa7, seed
   limits, free stroke, approach at most −45° (``(−89°, −45°)``): planned (target 175/175) and
   the time per target.
4. **Speed.** Cold ``plan()`` (no warm start) beside the rebuilt seed DE (``seed_plan``) on the
   same targets, in one process, the two calls interleaved (which goes first alternates): the
   median and p99 of ``plan()``, the DE median and their ratios (targets: median ≤ DE median / 30,
   p99 ≤ DE median / 3); the warm-started median (a neighbour exactly 5 cm away planned with
   ``warm_start=`` the first plan; target ≤ 1 ms); the median time to a refusal (target ≤ 20 ms);
   and, apart, the median time to refuse half as many requests moved 4.5–6 m out under datasheet
   limits (beyond the reach), the case the reach map answers without a search.
   Every planner and its table is built, and one plan made, before anything is timed; every
   planner's reach map and atlas are completed before section 1 (``Planner.prepare``: once per
   machine, kept in the cache).
5. **Budget spent.** Refusals whose ``InfeasibleThrow.budget_spent`` is set, as a share of all
   requests (target ≤ 1 %).

Every plan returned (by ``plan()`` or by the reference) is checked independently: the ball's
release state from Pinocchio at the plan's release configuration, its closed-form ballistic
crossing of the target's height (landing within 1 mm, approach angle within 0.1° of the request),
and the release joint speeds within the velocity limits. A plan failing this, or a call raising
anything but ``InfeasibleThrow``, is listed as a defect with its request.

A refusal is checked against its own evidence too: approach angles it reports found at the
target inside the requested ones (then ``plan()`` is asked again at the middle of their overlap,
an exact angle, to see whether a throw was there), or, under datasheet limits, a farthest throw
at the reach problem's bound (50 m), is listed as a wrong refusal. Under the relaxed seed limits
(20 rad/s) a 50 m throw may exist, so such refusals are only listed.

Sections 1–3 run on ``--workers`` processes (so the grid's times per target are with that many
processes at once); section 4 runs afterwards in this process alone, so its times are not shared
with other work of this script (the machine may still be shared).

    python benchmarks/planner_domain.py --quick     # a few minutes
    python benchmarks/planner_domain.py             # the acceptance run (hours on 2 cores)
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import math
import sys
import time
import traceback
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from planner_common import Progress, environment, header, markdown_table, percentile, write_results  # noqa: E402

ROBOTS = ("iiwa7", "iiwa14")
PROFILES = ("datasheet", "seed")
STROKES = ("free", "seed")
KINDS = ("exact", "range", "any")
CONFIGS = tuple((r, p, s) for r in ROBOTS for p in PROFILES for s in STROKES)
REACH = {"datasheet": 3.3, "seed": 6.0}
"""Largest horizontal distance [m] sampled under each limits profile."""
HEIGHT = {"datasheet": 1.0, "seed": 4.0}
"""Largest |height| [m] sampled under each limits profile."""
NEAREST = 0.4
"""The nearest horizontal distance [m] a request may ask for."""
EXACT_DEG = (-80.0, -15.0)
RANGE_DEG, RANGE_WIDTH_DEG = (-85.0, -5.0), (10.0, 40.0)
LANDING_TOL = 1e-3  # m
ANGLE_TOL = math.radians(0.1)
GRAVITY = 9.81  # m/s², the planner's value
NEIGHBOUR = 0.05  # m

COVERAGE_REQUIRED = 0.99
MONOTONE_REQUIRED = 1.0
MEDIAN_RATIO_REQUIRED = 30.0
P99_RATIO_REQUIRED = 3.0
WARM_REQUIRED = 1e-3  # s
REFUSAL_REQUIRED = 20e-3  # s
BUDGET_REQUIRED = 0.01


@dataclass(frozen=True)
class Request:
    """One sampled request: the planner's key, the target [m] and the approach-angle argument [rad]."""

    robot: str
    limits: str
    stroke: str
    target: tuple[float, float, float]
    angle: float | tuple[float, float] | None
    kind: str

    def group(self) -> tuple[str, str, str, str]:
        return (self.robot, self.limits, self.stroke, self.kind)

    def with_limits(self, limits: str) -> Request:
        return Request(self.robot, limits, self.stroke, self.target, self.angle, self.kind)

    def describe(self) -> str:
        x, y, z = self.target
        if self.angle is None:
            angle = "None"
        elif isinstance(self.angle, tuple):
            angle = f"({math.degrees(self.angle[0]):.2f}°, {math.degrees(self.angle[1]):.2f}°)"
        else:
            angle = f"{math.degrees(self.angle):.2f}°"
        return (f"{self.robot}/{self.limits}/{self.stroke} target ({x:.4f}, {y:.4f}, {z:.4f}) "
                f"[{math.hypot(x, y):.2f} m] angle {angle}")


def sample_angle(rng: np.random.Generator, kind: str) -> float | tuple[float, float] | None:
    """An approach-angle argument [rad] of the given kind (see the module's docstring)."""
    if kind == "exact":
        return math.radians(rng.uniform(*EXACT_DEG))
    if kind == "range":
        width = rng.uniform(*RANGE_WIDTH_DEG)
        low = rng.uniform(RANGE_DEG[0], RANGE_DEG[1] - width)
        return (math.radians(low), math.radians(low + width))
    return None


def sample_requests(rng: np.random.Generator, n: int,
                    configs: tuple[tuple[str, str, str], ...] = CONFIGS) -> list[Request]:
    """``n`` requests, cycling through ``configs`` and then the angle kinds (equal group sizes
    when ``n`` is a multiple of ``3 * len(configs)``)."""
    requests = []
    for i in range(n):
        robot, limits, stroke = configs[i % len(configs)]
        kind = KINDS[(i // len(configs)) % len(KINDS)]
        distance = rng.uniform(NEAREST, REACH[limits])
        heading = math.pi - rng.uniform(0.0, 2 * math.pi)  # (−π, π]
        height = rng.uniform(-HEIGHT[limits], HEIGHT[limits])
        target = (distance * math.cos(heading), distance * math.sin(heading), height)
        if math.hypot(target[0], target[1]) < NEAREST:  # rounding at exactly 0.4 m
            target = (target[0] * (1 + 1e-12), target[1] * (1 + 1e-12), target[2])
        requests.append(Request(robot, limits, stroke, tuple(float(v) for v in target),
                                sample_angle(rng, kind), kind))
    return requests


@functools.cache
def planner_for(robot: str, limits: str, stroke: str) -> Any:
    """This process's planner of a key, its table built."""
    from tossopt.planning.planner import Planner
    from tossopt.robot import load_robot

    planner = Planner(load_robot(robot, limits), stroke=stroke)
    planner.table  # noqa: B018 - built here, not inside a timed call
    return planner


def independent_defect(plan: Any, target: np.ndarray, angle: Any) -> str:
    """What is wrong with a returned plan by an independent check ('' if nothing): the ball's
    release state from Pinocchio, its closed-form crossing of the target's height, the request's
    approach angle and the joints' speed limits."""
    from tossopt.validation import parse_approach_angle

    robot = plan.robot
    p, v = robot.object_state(np.asarray(plan.release.q), np.asarray(plan.release.dq))
    dz = float(p[2] - target[2])
    disc = v[2] ** 2 + 2 * GRAVITY * dz
    if disc < 0:
        return f"the ball never descends to the target's height (release {p.round(4).tolist()})"
    t = (v[2] + math.sqrt(disc)) / GRAVITY
    landing = p[:2] + v[:2] * t
    error = float(np.hypot(*(landing - target[:2])))
    angle_at = math.atan2(v[2] - GRAVITY * t, float(np.hypot(v[0], v[1])))
    request = parse_approach_angle(angle)
    faults = []
    if not error <= LANDING_TOL:
        faults.append(f"lands {error * 1e3:.3g} mm from the target")
    if not request.low - ANGLE_TOL <= angle_at <= request.high + ANGLE_TOL:
        faults.append(f"arrives at {math.degrees(angle_at):.3f}°, asked {request.describe()}")
    speed = float(np.max(np.abs(plan.release.dq) / robot.limits.velocity))
    if speed > 1 + 1e-6:
        faults.append(f"release joint speed {speed:.4f} of the limit")
    return "; ".join(faults)


def clean_traceback(text: str) -> str:
    """A traceback without this machine's folders: each file named from its package on (or by its name)."""
    import re

    def short(match: re.Match[str]) -> str:
        path = match.group(1)
        for root in ("/tossopt/", "/benchmarks/", "/tests/"):
            if root in path:
                return f'File "{root[1:]}{path.rsplit(root, 1)[1]}"'
        return f'File "{path.rsplit("/", 1)[-1]}"'

    return re.sub(r'File "([^"]+)"', short, text)


def refusal_defect(exc: Any, request: Request) -> tuple[str, str]:
    """What a refusal contradicts in its own evidence ('' if nothing): approach angles it reports
    found at this target inside the requested ones, or, under datasheet limits, a farthest throw
    at the reach problem's bound of 50 m; and a note ('' if none) when such a throw is reported
    under the relaxed seed limits (joint speeds of 20 rad/s can throw that far: a lower bound)."""
    import re

    from tossopt.validation import parse_approach_angle

    faults = []
    wanted = parse_approach_angle(request.angle)
    if exc.feasible_angles is not None:
        low, high = exc.feasible_angles
        if low <= wanted.high and wanted.low <= high:
            faults.append(f"refused, yet reports approach angles {math.degrees(low):.2f}° to {math.degrees(high):.2f}° "
                          f"found at this target, inside the request ({wanted.describe()})")
    distances = [exc.max_distance or 0.0] + [float(m) for m in re.findall(r"farthest throw found here is ([\d.]+) m",
                                                                           str(exc))]
    note = ""
    if max(distances) >= 49.99:
        note = f"reports a farthest throw of {max(distances):.2f} m (the reach problem's bound)"
        if request.limits == "datasheet":
            faults.append(note)
    return "; ".join(faults), note


def follow_up(request: Request, result: dict[str, Any]) -> dict[str, Any]:
    """A refusal that reports workable angles inside a requested range: ``plan()`` at the middle of
    their overlap with the range, to see whether the refused request had a throw."""
    if not result["refused"] or result.get("feasible_angles") is None or not isinstance(request.angle, tuple):
        return result
    low = max(result["feasible_angles"][0], request.angle[0])
    high = min(result["feasible_angles"][1], request.angle[1])
    if low > high:
        return result
    exact = Request(request.robot, request.limits, request.stroke, request.target, 0.5 * (low + high), "exact")
    again = summary(attempt(exact))
    result = dict(result)
    result["follow_up"] = {"angle": exact.angle, "planned": again["planned"], "message": again["message"],
                           "crash": again["crash"], "wrong": again["wrong"] if again["planned"] else ""}
    if again["planned"]:
        result["wrong"] += f"; plan() at {math.degrees(exact.angle):.2f}° (inside the request) does plan"
    elif result["wrong"]:
        result["wrong"] += (f"; plan() at {math.degrees(exact.angle):.2f}° (inside both) is refused too: the "
                            "reported angles do not plan there")
    return result


def attempt(request: Request, *, reference: bool = False, warm_start: Any = None) -> dict[str, Any]:
    """One call of ``plan()`` (or of the reference search) and what came of it."""
    from tossopt.errors import InfeasibleThrow
    from tossopt.planning.reference import exhaustive
    from tossopt.validation import parse_approach_angle

    planner = planner_for(request.robot, request.limits, request.stroke)
    target = np.array(request.target)
    out: dict[str, Any] = {"planned": False, "refused": False, "reason": "", "message": "",
                           "budget_spent": False, "crash": "", "wrong": "", "note": "", "plan": None}
    t0 = time.perf_counter()
    try:
        if reference:
            plan = exhaustive(planner, target, parse_approach_angle(request.angle), starts=64)
        elif warm_start is not None:
            plan = planner.plan(target, request.angle, warm_start=warm_start)
        else:
            plan = planner.plan(target, request.angle)
    except InfeasibleThrow as exc:
        plan = None
        out.update(refused=True, reason=exc.reason, message=str(exc), budget_spent=bool(exc.budget_spent),
                   max_distance=exc.max_distance, feasible_angles=exc.feasible_angles)
        out["wrong"], out["note"] = refusal_defect(exc, request)
    except Exception:  # noqa: BLE001 - an untyped error is a finding, reported with its traceback
        plan = None
        out["crash"] = clean_traceback(traceback.format_exc())
    out["time"] = time.perf_counter() - t0
    if plan is not None:
        out["planned"] = True
        out["plan"] = plan
        out["wrong"] = independent_defect(plan, target, request.angle)
        out["start"] = plan.solver.start
        out["starts_tried"] = plan.solver.starts_tried
    elif reference and not out["crash"]:
        out["refused"] = True
    return out


def summary(result: dict[str, Any]) -> dict[str, Any]:
    """A result without its plan (plans stay in the process that made them)."""
    return {k: v for k, v in result.items() if k != "plan"}


def coverage_job(job: tuple[int, Request]) -> dict[str, Any]:
    index, request = job
    return {"index": index, "request": asdict(request), "plan": follow_up(request, summary(attempt(request))),
            "reference": summary(attempt(request, reference=True))}


def monotone_job(job: tuple[int, Request]) -> dict[str, Any]:
    index, request = job
    first = follow_up(request, summary(attempt(request)))
    seed = request.with_limits("seed")
    second = follow_up(seed, summary(attempt(seed))) if first["planned"] else None
    return {"index": index, "request": asdict(request), "datasheet": first, "seed": second}


def grid_job(job: tuple[int, Request]) -> dict[str, Any]:
    index, request = job
    return {"index": index, "request": asdict(request), "plan": follow_up(request, summary(attempt(request)))}


def run_pool(function: Any, jobs: list[Any], workers: int, label: str) -> list[dict[str, Any]]:
    """``function`` over ``jobs`` on ``workers`` processes, results sorted by their index."""
    from multiprocessing import Pool

    ticker, results = Progress(len(jobs), label), []
    if workers > 1:
        with Pool(workers) as pool:
            for result in pool.imap_unordered(function, jobs, chunksize=1):
                results.append(result)
                ticker.step()
    else:
        for job in jobs:
            results.append(function(job))
            ticker.step()
    return sorted(results, key=lambda r: r["index"])


def request_of(row: dict[str, Any]) -> Request:
    data = dict(row["request"])
    data["target"] = tuple(data["target"])
    if isinstance(data["angle"], list):
        data["angle"] = tuple(data["angle"])
    return Request(**data)


# -- the sections ---------------------------------------------------------------------------------
def coverage(n: int, seed: int, workers: int) -> dict[str, Any]:
    requests = sample_requests(np.random.default_rng([seed, 1]), n)
    print(f"coverage: {n} requests through plan() and the reference search, {workers} process(es)", flush=True)
    t0 = time.perf_counter()
    rows = run_pool(coverage_job, list(enumerate(requests)), workers, "coverage")
    groups: dict[tuple[str, ...], list[dict[str, Any]]] = {}
    for row in rows:
        groups.setdefault(request_of(row).group(), []).append(row)

    def tally(subset: list[dict[str, Any]]) -> dict[str, Any]:
        ref = [r for r in subset if r["reference"]["planned"]]
        both = [r for r in ref if r["plan"]["planned"]]
        return {"requests": len(subset), "plan_planned": sum(r["plan"]["planned"] for r in subset),
                "reference_hits": len(ref), "both": len(both),
                "share": len(both) / len(ref) if ref else math.nan,
                "plan_only": sum(r["plan"]["planned"] and not r["reference"]["planned"] for r in subset),
                "budget_spent": sum(r["plan"]["budget_spent"] for r in subset)}

    return {"n": n, "wall_time": time.perf_counter() - t0, "rows": rows,
            "groups": {"/".join(k): tally(v) for k, v in sorted(groups.items())}, "overall": tally(rows)}


def monotone(needed: int, seed: int, workers: int) -> dict[str, Any]:
    configs = tuple(c for c in CONFIGS if c[1] == "datasheet")
    rng = np.random.default_rng([seed, 2])
    print(f"monotone: requests until {needed} are planned under datasheet limits, each planned again "
          f"under seed limits, {workers} process(es)", flush=True)
    t0 = time.perf_counter()
    rows: list[dict[str, Any]] = []
    planned = 0
    while planned < needed and len(rows) < 50 * needed:  # bounded, should plan() refuse (nearly) everything
        rate = planned / len(rows) if rows else 0.5
        batch = max(int(math.ceil((needed - planned) / max(rate, 0.1) * 1.15)), 2 * workers)
        requests = sample_requests(rng, batch, configs)
        jobs = list(enumerate(requests, start=len(rows)))
        rows += run_pool(monotone_job, jobs, workers, "monotone")
        planned = sum(r["datasheet"]["planned"] for r in rows)
    kept = [r for r in rows if r["datasheet"]["planned"]]
    again = sum(r["seed"]["planned"] for r in kept)
    return {"needed": needed, "wall_time": time.perf_counter() - t0, "rows": rows, "planned_datasheet": len(kept),
            "planned_seed": again, "share": again / len(kept) if kept else math.nan,
            "budget_spent": sum(r["datasheet"]["budget_spent"] for r in rows) +
            sum(r["seed"]["budget_spent"] for r in kept)}


def seed_grid(workers: int) -> dict[str, Any]:
    angle = (float(np.radians(-89)), float(np.radians(-45)))
    requests = [Request("iiwa7", "seed", "free", (float(x), float(y), float(z)), angle, "range")
                for x in range(-5, 0) for y in range(1, 6) for z in range(-3, 4)]
    print(f"seed grid: {len(requests)} targets, iiwa7, seed limits, free stroke, at most -45°, "
          f"{workers} process(es)", flush=True)
    rows = run_pool(grid_job, list(enumerate(requests)), workers, "seed grid")
    times = [r["plan"]["time"] for r in rows]
    return {"rows": rows, "planned": sum(r["plan"]["planned"] for r in rows), "total": len(rows),
            "median_time": percentile(times, 50), "mean_time": float(np.mean(times)),
            "max_time": float(np.max(times)),
            "budget_spent": sum(r["plan"]["budget_spent"] for r in rows)}


def map_reach(configs: tuple[tuple[str, str, str], ...] = CONFIGS) -> dict[str, float]:
    """Complete the reach map and the atlas of every planner (``Planner.prepare``; once per
    machine: kept in the cache, so the worker processes load them and every section sees the
    same), timed [s]; 0 when cached."""
    out = {}
    for robot, limits, stroke in configs:
        planner = planner_for(robot, limits, stroke)
        t0 = time.perf_counter()
        planner.prepare()
        out[f"{robot}/{limits}/{stroke}"] = time.perf_counter() - t0
        print(f"reach map and atlas {robot}/{limits}/{stroke}: {out[f'{robot}/{limits}/{stroke}']:.1f} s", flush=True)
    return out


def warm_up() -> dict[str, dict[str, float]]:
    """Build every planner and its table and make one plan with each (timed, outside the statistics)."""
    out = {}
    for robot, limits, stroke in CONFIGS:
        t0 = time.perf_counter()
        planner = planner_for(robot, limits, stroke)
        built = time.perf_counter() - t0
        t0 = time.perf_counter()
        with contextlib.suppress(Exception):  # the warm-up only loads code; its answer does not matter
            planner.plan(np.array([1.5, -0.5, 0.1]), math.radians(-40))
        out[f"{robot}/{limits}/{stroke}"] = {"build_and_table": built, "first_plan": time.perf_counter() - t0}
    return out


def neighbour(rng: np.random.Generator, target: tuple[float, float, float]) -> tuple[float, float, float]:
    """A point exactly :data:`NEIGHBOUR` from ``target``, in a random direction, still at least 0.4 m out."""
    while True:
        direction = rng.normal(size=3)
        point = np.array(target) + NEIGHBOUR * direction / np.linalg.norm(direction)
        if math.hypot(point[0], point[1]) >= NEAREST:
            return (float(point[0]), float(point[1]), float(point[2]))


def beyond_reach(rng: np.random.Generator, n: int) -> list[dict[str, Any]]:
    """``n`` requests 4.5–6 m out under datasheet limits (beyond the reach: 3.1–3.4 m at best),
    every angle kind, each planned once cold: the time to refuse a target clearly out of reach."""
    configs = tuple(c for c in CONFIGS if c[1] == "datasheet")
    out = []
    for request in sample_requests(rng, n, configs):
        x, y, z = request.target
        scale = rng.uniform(4.5, 6.0) / math.hypot(x, y)
        far = Request(request.robot, request.limits, request.stroke, (x * scale, y * scale, z), request.angle,
                      request.kind)
        out.append({"request": asdict(far), **summary(attempt(far))})
    return out


def speed(n: int, seed: int) -> dict[str, Any]:
    from tossopt.baselines.seed import seed_plan
    from tossopt.robot import load_robot

    rng = np.random.default_rng([seed, 3])
    requests = sample_requests(rng, n)
    print(f"speed: {n} requests, plan() cold and the seed DE interleaved, then a warm-started neighbour, "
          "this process", flush=True)
    setup = warm_up()
    robots = {(r, p): load_robot(r, p) for r in ROBOTS for p in PROFILES}
    seed_plan(np.array([1.5, -0.5, 0.1]), robot=robots[("iiwa7", "seed")])
    ticker, rows = Progress(n, "speed"), []
    for index, request in enumerate(requests):
        robot = robots[(request.robot, request.limits)]
        target = np.array(request.target)
        de_time = math.nan
        if index % 2 == 0:
            t0 = time.perf_counter()
            de = seed_plan(target, robot=robot)
            de_time = time.perf_counter() - t0
        cold = attempt(request)
        if index % 2 == 1:
            t0 = time.perf_counter()
            de = seed_plan(target, robot=robot)
            de_time = time.perf_counter() - t0
        row: dict[str, Any] = {"index": index, "request": asdict(request), "de_time": de_time,
                               "de_reached": bool(de.reached_target), "cold": follow_up(request, summary(cold)),
                               "warm": None}
        if cold["planned"]:
            near = Request(request.robot, request.limits, request.stroke, neighbour(rng, request.target),
                           request.angle, request.kind)
            warm = attempt(near, warm_start=cold["plan"])
            row["warm"] = {"request": asdict(near), **summary(warm)}
        rows.append(row)
        ticker.step()
    beyond = beyond_reach(rng, n // 2)
    cold_all = [r["cold"]["time"] for r in rows]
    cold_planned = [r["cold"]["time"] for r in rows if r["cold"]["planned"]]
    refusals = [r["cold"]["time"] for r in rows if r["cold"]["refused"]]
    warm = [r["warm"]["time"] for r in rows if r["warm"] is not None]
    de = [r["de_time"] for r in rows]
    de_median = percentile(de, 50)
    return {"n": n, "setup": setup, "rows": rows,
            "plan_median": percentile(cold_all, 50), "plan_p99": percentile(cold_all, 99),
            "planned_median": percentile(cold_planned, 50), "planned_p99": percentile(cold_planned, 99),
            "de_median": de_median, "de_p99": percentile(de, 99),
            "median_ratio": de_median / percentile(cold_all, 50), "p99_ratio": de_median / percentile(cold_all, 99),
            "warm_median": percentile(warm, 50), "warm_p99": percentile(warm, 99), "warm_count": len(warm),
            "warm_planned": sum(r["warm"]["planned"] for r in rows if r["warm"] is not None),
            "warm_used": sum(bool(r["warm"]["planned"] and r["warm"].get("start") == "warm start")
                             for r in rows if r["warm"] is not None),
            "refusal_median": percentile(refusals, 50), "refusal_count": len(refusals),
            "beyond_rows": beyond, "beyond_refused": sum(r["refused"] for r in beyond),
            "beyond_median": {stroke: percentile([r["time"] for r in beyond if r["refused"]
                                                  and r["request"]["stroke"] == stroke], 50) for stroke in STROKES},
            "planned": len(cold_planned), "budget_spent": sum(r["cold"]["budget_spent"] for r in rows),
            "warm_budget_spent": sum(r["warm"]["budget_spent"] for r in rows if r["warm"] is not None)}


# -- the report -----------------------------------------------------------------------------------
def defects(cov: dict, mono: dict, grid: dict, spd: dict) -> tuple[list[dict[str, str]], list[dict[str, str]]]:
    """Every crash, wrong plan and wrong refusal found, with its request; and the refusals noted
    for a farthest throw at the reach problem's bound under seed limits."""
    found: list[dict[str, str]] = []
    noted: list[dict[str, str]] = []

    def look(source: str, request: dict, result: dict | None) -> None:
        if result is None:
            return
        req = Request(**{**request, "target": tuple(request["target"]),
                         "angle": tuple(request["angle"]) if isinstance(request["angle"], list) else request["angle"]})
        if result["crash"]:
            found.append({"source": source, "request": req.describe(), "what": "untyped exception",
                          "detail": result["crash"]})
        if result.get("note") and not result["wrong"]:
            noted.append({"source": source, "request": req.describe(), "what": result["note"]})
        if result["wrong"]:
            detail = result["wrong"] + (f"\nplan() said: {result['message']}" if result["refused"] else "")
            found.append({"source": source, "request": req.describe(),
                          "what": "wrong refusal" if result["refused"] else "wrong plan", "detail": detail})

    for r in cov["rows"]:
        look("coverage, plan()", r["request"], r["plan"])
        look("coverage, reference", r["request"], r["reference"])
    for r in mono["rows"]:
        look("monotone, datasheet", r["request"], r["datasheet"])
        look("monotone, seed", {**r["request"], "limits": "seed"}, r["seed"])
    for r in grid["rows"]:
        look("seed grid", r["request"], r["plan"])
    for r in spd["rows"]:
        look("speed, cold", r["request"], r["cold"])
        if r["warm"] is not None:
            look("speed, warm", r["warm"]["request"], r["warm"])
    return found, noted


def verdict(ok: bool) -> str:
    return "met" if ok else "NOT met"


def report(args: argparse.Namespace, env: dict, cov: dict, mono: dict, grid: dict, spd: dict,
           wall: float) -> tuple[str, dict[str, Any]]:
    overall = cov["overall"]
    budget_sources = [
        ["coverage (plan())", overall["budget_spent"], overall["requests"]],
        ["monotone (both profiles)", mono["budget_spent"], len(mono["rows"]) + mono["planned_datasheet"]],
        ["the seed's grid", grid["budget_spent"], grid["total"]],
        ["speed, cold", spd["budget_spent"], spd["n"]],
        ["speed, warm-started", spd["warm_budget_spent"], spd["warm_count"]],
    ]
    budget_refusals = sum(row[1] for row in budget_sources)
    budget_requests = sum(row[2] for row in budget_sources)
    budget_share = budget_refusals / budget_requests
    budget_sources.append(["all", budget_refusals, budget_requests])
    budget_rows = [[name, spent, total, 100 * spent / total if total else math.nan]
                   for name, spent, total in budget_sources]
    found, noted = defects(cov, mono, grid, spd)
    targets = [
        ["coverage: reference hits that plan() hits too", f"{overall['both']}/{overall['reference_hits']} = "
         f"{100 * overall['share']:.1f} %", "≥ 99 %", verdict(overall["share"] >= COVERAGE_REQUIRED)],
        ["coverage: plan() hits the reference missed", overall["plan_only"], "", ""],
        ["monotone: datasheet plans planned again under seed limits",
         f"{mono['planned_seed']}/{mono['planned_datasheet']} = {100 * mono['share']:.1f} %", "100 %",
         verdict(mono["share"] >= MONOTONE_REQUIRED)],
        ["seed grid planned (iiwa7, seed limits, free stroke, at most −45°)",
         f"{grid['planned']}/{grid['total']}", "175/175", verdict(grid["planned"] == grid["total"])],
        [f"seed grid: median / mean / max time per target [ms] ({args.workers} processes at once)",
         f"{grid['median_time'] * 1e3:.1f} / {grid['mean_time'] * 1e3:.1f} / {grid['max_time'] * 1e3:.1f}", "", ""],
        ["speed: plan() cold median / p99 [ms] (every call, plans and refusals)",
         f"{spd['plan_median'] * 1e3:.1f} / {spd['plan_p99'] * 1e3:.1f}", "", ""],
        ["speed: plan() cold median / p99 [ms], planned calls only",
         f"{spd['planned_median'] * 1e3:.1f} / {spd['planned_p99'] * 1e3:.1f}", "", ""],
        ["speed: seed DE median [ms]", f"{spd['de_median'] * 1e3:.1f}", "", ""],
        ["speed: DE median / plan() median", f"{spd['median_ratio']:.2f}×", f"≥ {MEDIAN_RATIO_REQUIRED:g}×",
         verdict(spd["median_ratio"] >= MEDIAN_RATIO_REQUIRED)],
        ["speed: DE median / plan() p99", f"{spd['p99_ratio']:.2f}×", f"≥ {P99_RATIO_REQUIRED:g}×",
         verdict(spd["p99_ratio"] >= P99_RATIO_REQUIRED)],
        ["speed: warm-started median [ms] (neighbour 5 cm away)",
         f"{spd['warm_median'] * 1e3:.2f} (of {spd['warm_count']}; {spd['warm_planned']} planned, "
         f"{spd['warm_used']} from the warm start)", f"≤ {WARM_REQUIRED * 1e3:g} ms",
         verdict(spd["warm_median"] <= WARM_REQUIRED)],
        ["speed: median time to a refusal [ms]",
         f"{spd['refusal_median'] * 1e3:.1f} (of {spd['refusal_count']})", f"≤ {REFUSAL_REQUIRED * 1e3:g} ms",
         verdict(spd["refusal_median"] <= REFUSAL_REQUIRED)],
        ["speed: median time to refuse a target beyond the reach [ms] (4.5–6 m, datasheet limits), free / seed "
         "stroke", " / ".join(f"{spd['beyond_median'][s] * 1e3:.1f}" for s in STROKES)
         + f" ({spd['beyond_refused']} of {len(spd['beyond_rows'])} refused)", "", ""],
        ["budget spent: refusals with `budget_spent`, share of requests",
         f"{budget_refusals}/{budget_requests} = {100 * budget_share:.2f} %", "≤ 1 %",
         verdict(budget_share <= BUDGET_REQUIRED)],
        ["crashes (untyped exceptions), wrong plans, refusals contradicting their own evidence", len(found), "0",
         verdict(not found)],
    ]
    group_rows = []
    for key, g in cov["groups"].items():
        group_rows.append([*key.split("/"), g["requests"], g["plan_planned"], g["reference_hits"],
                           f"{g['both']}/{g['reference_hits']}", 100 * g["share"], g["plan_only"], g["budget_spent"]])
    group_rows.append(["all", "", "", "", overall["requests"], overall["plan_planned"], overall["reference_hits"],
                       f"{overall['both']}/{overall['reference_hits']}", 100 * overall["share"],
                       overall["plan_only"], overall["budget_spent"]])
    misses = []
    for r in cov["rows"]:
        if r["reference"]["planned"] and not r["plan"]["planned"]:
            said = r["plan"]["message"] or r["plan"]["crash"].strip().splitlines()[-1]
            misses.append([request_of(r).describe(), f"{r['plan']['time']:.2f}",
                           "yes" if r["plan"]["budget_spent"] else "no", said.replace("|", "\\|").replace("\n", " ")])
    plan_only = [[request_of(r).describe(), r["plan"].get("start", "")] for r in cov["rows"]
                 if r["plan"]["planned"] and not r["reference"]["planned"]]
    mono_misses = [[request_of(r).describe(), (r["seed"]["message"] or r["seed"]["crash"].strip().splitlines()[-1])
                    .replace("|", "\\|").replace("\n", " ")]
                   for r in mono["rows"] if r["datasheet"]["planned"] and not r["seed"]["planned"]]
    grid_misses = [[request_of(r).describe(), (r["plan"]["message"] or r["plan"]["crash"].strip().splitlines()[-1])
                    .replace("|", "\\|").replace("\n", " ")] for r in grid["rows"] if not r["plan"]["planned"]]
    setup_rows = [[k, v["build_and_table"] * 1e3, v["first_plan"] * 1e3, spd.get("reach_maps", {}).get(k, math.nan)]
                  for k, v in spd["setup"].items()]

    command = " ".join(["python benchmarks/planner_domain.py", *sys.argv[1:]])
    md = header("The planner over the whole domain", command, env)
    md += (f"\nSeed {args.seed}; coverage {cov['n']} requests, monotone until {mono['needed']} datasheet plans, "
           f"speed {spd['n']} requests; coverage, monotone and the grid on {args.workers} processes, the "
           f"speed in one process after them. Domain: iiwa7 and iiwa14, datasheet and seed limits, free and "
           f"seed strokes; distance 0.4 m to 3.3 m (datasheet) or 6 m (seed), any heading, height ±1 m "
           f"(datasheet) or ±4 m (seed); approach a third exact (−80°..−15°), a third ranges (10°–40° wide "
           f"inside −85°..−5°), a third None. `plan()` is `Planner.plan(target, angle)` with the default "
           f"budget; the reference is `planning.reference.exhaustive(planner, target, request, starts=64)`. Times are "
           f"wall clock of the call; the machine is shared (see the load average), so only the ratios "
           f"measured side by side compare. Total {wall / 60:.1f} min.\n\n")
    md += "## Targets\n\n" + markdown_table(["quantity", "value", "target", ""], targets) + "\n\n"
    md += "## Coverage by group\n\n" + markdown_table(
        ["robot", "limits", "stroke", "angle", "requests", "plan() planned", "reference hits",
         "plan() of reference hits", "share [%]", "plan() only", "budget spent"], group_rows) + "\n\n"
    md += f"### Reference hits plan() missed ({len(misses)})\n\n"
    md += (markdown_table(["request", "plan() time [s]", "budget spent", "what plan() said"], misses)
           if misses else "None.") + "\n\n"
    md += f"### plan() hits the reference missed ({len(plan_only)})\n\n"
    md += (markdown_table(["request", "plan()'s start"], plan_only) if plan_only else "None.") + "\n\n"
    md += f"## Monotone: datasheet plans refused under seed limits ({len(mono_misses)})\n\n"
    md += (f"{len(mono['rows'])} requests under datasheet limits, {mono['planned_datasheet']} planned, "
           f"{mono['planned_seed']} of them planned again under seed limits.\n\n")
    md += (markdown_table(["request (datasheet)", "what plan() said under seed limits"], mono_misses)
           if mono_misses else "None refused.") + "\n\n"
    md += f"## The seed's grid: targets refused ({len(grid_misses)})\n\n"
    md += (markdown_table(["request", "what plan() said"], grid_misses) if grid_misses else "None.") + "\n\n"
    md += "## Budget spent, by source\n\n" + markdown_table(
        ["source", "refusals with budget_spent", "requests", "share [%]"], budget_rows) + "\n\n"
    md += f"## Crashes, wrong plans and wrong refusals ({len(found)})\n\n"
    if found:
        for f in found:
            md += f"- {f['source']}: {f['request']}: {f['what']}\n\n```\n{f['detail'].rstrip()}\n```\n"
    else:
        md += ("None: every call returned a plan or raised `InfeasibleThrow`, every plan passed the "
               "independent check, and no refusal contradicted its own evidence.\n")
    md += (f"\n## Refusals under seed limits reporting a farthest throw of 50 m ({len(noted)})\n\n"
           "The reach problem's distance is bounded at 50 m; under the relaxed seed limits (20 rad/s) a "
           "throw that far may exist, so the figure is a lower bound, not a defect. Listed for the record.\n\n")
    md += (markdown_table(["source", "request"], [[f["source"], f["request"]] for f in noted])
           if noted else "None.") + "\n"
    md += ("\n## One-off costs (not in the statistics)\n\nThe reach map and the atlas are completed once per "
           "machine (`Planner.prepare`, before the sections; 0 s where the cache had them).\n\n") + markdown_table(
        ["planner", "build + table [ms]", "first plan [ms]", "reach map and atlas [s]"], setup_rows) + "\n"
    data = {"benchmark": "planner_domain", "quick": args.quick, "seed": args.seed, "workers": args.workers,
            "environment": env, "wall_time": wall, "targets": targets, "defects": found, "noted": noted,
            "budget": {"refusals": budget_refusals, "requests": budget_requests, "share": budget_share},
            "coverage": cov, "monotone": mono, "seed_grid": grid, "speed": spd}
    return md, data


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="a few minutes: small samples")
    parser.add_argument("--coverage", type=int, default=None, help="coverage requests (default 480, quick 48)")
    parser.add_argument("--monotone", type=int, default=None, help="datasheet plans re-planned (500, quick 24)")
    parser.add_argument("--speed", type=int, default=None, help="speed requests (default 480, quick 48)")
    parser.add_argument("--workers", type=int, default=2, help="processes for coverage and monotone (default 2)")
    parser.add_argument("--seed", type=int, default=11)
    args = parser.parse_args()
    n_cov = args.coverage or (48 if args.quick else 480)
    n_mono = args.monotone or (24 if args.quick else 500)
    n_speed = args.speed or (48 if args.quick else 480)
    env = environment()
    t0 = time.perf_counter()
    mapped = map_reach()
    cov = coverage(n_cov, args.seed, args.workers)
    mono = monotone(n_mono, args.seed, args.workers)
    grid = seed_grid(args.workers)
    spd = speed(n_speed, args.seed)
    spd["reach_maps"] = mapped
    wall = time.perf_counter() - t0
    md, data = report(args, env, cov, mono, grid, spd, wall)
    print()
    print(md)
    paths = write_results("planner_domain", args.quick, data, md)
    print("wrote", *(p.relative_to(Path.cwd()) if p.is_relative_to(Path.cwd()) else p.name for p in paths))


if __name__ == "__main__":
    main()
