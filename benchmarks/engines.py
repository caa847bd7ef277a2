"""The same plans in both engines, MuJoCo and Drake, with the same controller settings.

    python benchmarks/engines.py                  # the simulated-throws grid, plain and robust plans
    python benchmarks/engines.py --quick          # 4 of its targets, written as engines_quick.*
    python benchmarks/engines.py --crossed        # also Drake opening at the MuJoCo rig's delay
    python benchmarks/engines.py --grid reach --plans robust --name engines_robust_reach
                                                  # robust plans of the reach grid (those within their reach)

Targets: those of ``benchmarks/sim_throws.py`` (radii 1.2, 1.8 and 2.4 m at 8 headings, z = 0,
approach −45°, datasheet limits), or with ``--grid reach`` the reach grid's 168 (radii 0.8–3 m,
heights −0.5, 0, 0.5 m). Each target is planned plainly and robust to ``--jitter`` of release
error (``release_jitter=``, 20 ms; ``--plans`` picks one kind), and each plan is simulated with
``tossopt.simulate(plan)`` and ``tossopt.simulate(plan, engine="drake")``: the same URDF, arm
control, gripper settings and compensated release controller, each engine's gripper delay
measured in its own release rig, nothing fitted per engine. Reported for each kind of plan: RMS
and worst XY error per engine, and per throw the horizontal distance between the two engines'
landings. ``--crossed`` adds Drake throws that open at the delay the MuJoCo rig measured, to show
what the release instant is worth. Writes ``benchmarks/results/engines.txt``
(``engines_quick.txt``) and ``.json`` with the command and the commit measured.

Wanted, of each kind of plan: RMS XY ≤ 1 cm in each engine, and the two landings within 1 cm of
each other for every throw.
"""

from __future__ import annotations

import argparse
import json
import math
import shlex
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from planner_common import RESULTS, Progress, environment, header, jsonable, markdown_table, run_jobs  # noqa: E402
from sim_throws import HEADINGS_DEG, RADII  # noqa: E402

import tossopt  # noqa: E402
from tossopt.drake import DrakeSettings  # noqa: E402
from tossopt.eval.grids import REACH_APPROACH, reach_grid  # noqa: E402
from tossopt.eval.robustness import plans_label  # noqa: E402

WANTED_CM = 1.0
"""RMS XY per engine, and the largest distance between the two engines' landings, at most this [cm]."""
QUICK = ((1.2, 0), (1.8, 45), (2.4, 90), (1.8, 225))
"""The quick run's (radius [m], heading [deg]) targets."""


def grid_targets(grid: str, quick: bool) -> list[tuple[float, float, float]]:
    """The (x, y, z) targets [m] of ``grid``: ``sim`` (the simulated-throws grid) or ``reach``."""
    if grid == "reach":
        return [tuple(map(float, t)) for t in reach_grid(small=quick)]
    picks = QUICK if quick else tuple((r, h) for r in RADII for h in HEADINGS_DEG)
    return [(r * math.cos(math.radians(h)), r * math.sin(math.radians(h)), 0.0) for r, h in picks]


def throw(job: tuple[tuple[float, float, float], float, dict[str, Any], bool]) -> dict[str, Any]:
    """Plan one target, robust to ``release_jitter`` [s] if not 0, and simulate it in both engines
    (and, if asked, Drake at MuJoCo's delay)."""
    target_t, jitter, drake_options, crossed = job
    target = np.array(target_t)
    row: dict[str, Any] = {"radius": round(math.hypot(*target_t[:2]), 9),
                           "heading_deg": round(math.degrees(math.atan2(target_t[1], target_t[0])) % 360, 6),
                           "z": target_t[2], "target": target, "release_jitter": jitter, "plans": plans_label(jitter)}
    try:
        plan = tossopt.plan(target, approach_angle=REACH_APPROACH, release_jitter=jitter)
    except tossopt.TossoptError as error:
        row["refused"] = str(error).splitlines()[0]
        return row
    options = DrakeSettings(**drake_options)
    runs = {"mujoco": {}, "drake": {"engine": "drake", "engine_options": options}}
    if crossed:
        runs["crossed"] = {"engine": "drake", "engine_options": options}
    results = {}
    for name, kwargs in runs.items():
        if name == "crossed":
            kwargs = {**kwargs, "opening_delay_s": results["mujoco"].opening_delay}
        started = time.perf_counter()
        result = tossopt.simulate(plan, **kwargs)
        results[name] = result
        row[name] = {"landed": bool(result.landed), "landing": np.asarray(result.landing),
                     "xy_error": float(result.xy_error), "angle_error": float(result.angle_error),
                     "opening_delay": float(result.opening_delay),
                     "separation_after_command": float(result.separation_time - result.open_command_time),
                     "release_time_error": float(result.release_time_error),
                     "release_velocity_error": float(np.linalg.norm(result.release_velocity_error)),
                     "rig_push": float(np.linalg.norm(result.rig_push)),
                     "wall_time": time.perf_counter() - started}
    for name in runs:
        if name != "mujoco":
            row[name]["from_mujoco"] = float(np.linalg.norm(results[name].landing[:2] - results["mujoco"].landing[:2]))
    return row


def rms(values: list[float]) -> float:
    return float(np.sqrt(np.mean(np.square(values)))) if values else math.nan


def summarize(done: list[dict[str, Any]], engines: list[str]) -> dict[str, Any]:
    """Per engine, over the simulated throws ``done`` of one kind of plan: landed, RMS and worst XY,
    the largest distance from MuJoCo's landing, and the means of the delay, separation and wall time."""
    summary: dict[str, Any] = {"simulated": len(done)}
    for name in engines:
        landed = [row[name] for row in done if row[name]["landed"]]
        summary[name] = {
            "landed": len(landed), "rms_xy_cm": 100 * rms([r["xy_error"] for r in landed]),
            "worst_xy_cm": 100 * max((r["xy_error"] for r in landed), default=math.nan),
            "mean_delay_ms": 1e3 * float(np.mean([r["opening_delay"] for r in landed])) if landed else math.nan,
            "mean_separation_ms": 1e3 * float(np.mean([r["separation_after_command"] for r in landed]))
            if landed else math.nan,
            "mean_wall_s": float(np.mean([r["wall_time"] for r in landed])) if landed else math.nan}
        if name != "mujoco":
            summary[name]["max_from_mujoco_cm"] = 100 * max((r["from_mujoco"] for r in landed), default=math.nan)
    summary["met"] = bool(done) and (
        all(summary[name]["rms_xy_cm"] <= WANTED_CM for name in ("mujoco", "drake"))
        and summary["drake"]["max_from_mujoco_cm"] <= WANTED_CM
        and all(summary[name]["landed"] == len(done) for name in ("mujoco", "drake")))
    return summary


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help=f"{len(QUICK)} targets only (reach grid: its 6)")
    parser.add_argument("--grid", default="sim", choices=("sim", "reach"),
                        help="the simulated-throws grid (default) or the reach grid")
    parser.add_argument("--plans", default="both", choices=("plain", "robust", "both"),
                        help="plain plans, plans robust to --jitter, or both (default)")
    parser.add_argument("--jitter", type=float, default=0.02, help="the robust plans' release jitter [s]")
    parser.add_argument("--crossed", action="store_true", help="also Drake opening at the MuJoCo rig's delay")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--point-stiffness", type=float, default=None, help="Drake's contact stiffness [N/m]")
    parser.add_argument("--relaxation-time", type=float, default=None, help="Drake's SAP dissipation [s]")
    parser.add_argument("--name", default="engines", help="result file stem in benchmarks/results/")
    args = parser.parse_args()
    command = "python benchmarks/engines.py" + "".join(" " + shlex.quote(a) for a in sys.argv[1:])
    drake_options = {key: value for key, value in (("point_stiffness", args.point_stiffness),
                                                   ("relaxation_time", args.relaxation_time)) if value is not None}
    options = DrakeSettings(**drake_options)
    env = environment()
    import importlib.metadata

    import mujoco
    env.update(mujoco=mujoco.__version__, drake=importlib.metadata.version("drake"))
    targets = grid_targets(args.grid, args.quick)
    jitters = {"plain": (0.0,), "robust": (args.jitter,), "both": (0.0, args.jitter)}[args.plans]
    jobs = [(t, j, drake_options, args.crossed) for j in jitters for t in targets]
    started = time.perf_counter()
    rows = run_jobs(throw, jobs, args.workers, Progress(len(jobs), "engines"))
    wall = time.perf_counter() - started
    rows.sort(key=lambda row: (row["release_jitter"], row["z"], row["radius"], row["heading_deg"]))
    engines = ["mujoco", "drake"] + (["crossed"] if args.crossed else [])
    kinds = {plans_label(j): [row for row in rows if row["release_jitter"] == j] for j in jitters}
    summary: dict[str, Any] = {"targets": len(targets), "wall_time_s": wall}
    for kind, mine in kinds.items():
        summary[kind] = summarize([row for row in mine if "refused" not in row], engines)
    met = all(summary[kind]["met"] for kind in kinds)
    labels = {"mujoco": "MuJoCo", "drake": "Drake", "crossed": "Drake, opening at MuJoCo's delay"}
    grid = (f"the reach grid{' (small)' if args.quick else ''} ({len(targets)} targets, radii 0.8–3 m, heights "
            f"−0.5, 0, 0.5 m" if args.grid == "reach" else
            f"the simulated-throws grid ({len(targets)} targets, radii {', '.join(map(str, RADII))} m, z = 0")
    planned = "; ".join(f"{kind} plans: {summary[kind]['simulated']} ({len(mine) - summary[kind]['simulated']} "
                        f"refused)" for kind, mine in kinds.items())
    lines = [
        header("The same plans in MuJoCo and in Drake", command, env),
        f"MuJoCo {env['mujoco']}, Drake {env['drake']}; {options.describe()}. Targets: {grid}, −45°, iiwa7 "
        f"datasheet limits); {planned}. Compensated release, each engine's delay measured in its own release "
        f"rig, no setting fitted per engine; {args.workers} workers, {wall:.0f} s in all. Wanted, of each kind "
        f"of plan: RMS XY ≤ {WANTED_CM:g} cm in each engine and every throw's two landings within "
        f"{WANTED_CM:g} cm: " + "; ".join(f"{kind} **{'met' if summary[kind]['met'] else 'NOT met'}**"
                                          for kind in kinds) + ".", "",
        markdown_table(["plans", "engine", "landed", "RMS XY [cm]", "worst XY [cm]", "max from MuJoCo [cm]",
                        "mean delay [ms]", "mean separation after command [ms]", "wall per throw [s]"],
                       [[kind, labels[name], f"{summary[kind][name]['landed']}/{summary[kind]['simulated']}",
                         summary[kind][name]["rms_xy_cm"], summary[kind][name]["worst_xy_cm"],
                         summary[kind][name].get("max_from_mujoco_cm", math.nan),
                         summary[kind][name]["mean_delay_ms"], summary[kind][name]["mean_separation_ms"],
                         summary[kind][name]["mean_wall_s"]] for kind in kinds for name in engines]),
        "", "## Per throw", "",
        "XY: landing's distance from the target. Δ: horizontal distance between the Drake and MuJoCo landings. "
        "Delay: the effective release delay the engine's rig measured (what the controller opens early by); "
        "push: the sideways exit velocity the Drake rig measured, which no timing compensates. Refused targets "
        "are left out.", "",
        markdown_table(["plans", "r [m]", "heading [°]", "z [m]", "MuJoCo XY [cm]", "Drake XY [cm]", "Δ [cm]",
                        "MuJoCo delay [ms]", "Drake delay [ms]", "Drake push [mm/s]"]
                       + (["crossed XY [cm]"] if args.crossed else []),
                       [[row["plans"], row["radius"], row["heading_deg"], row["z"], 100 * row["mujoco"]["xy_error"],
                         100 * row["drake"]["xy_error"], 100 * row["drake"]["from_mujoco"],
                         1e3 * row["mujoco"]["opening_delay"], 1e3 * row["drake"]["opening_delay"],
                         1e3 * row["drake"]["rig_push"]]
                        + ([100 * row["crossed"]["xy_error"]] if args.crossed else [])
                        for row in rows if "refused" not in row]),
    ]
    text = "\n".join(lines).rstrip() + "\n"
    print(text)
    RESULTS.mkdir(parents=True, exist_ok=True)
    stem = args.name + ("_quick" if args.quick else "")
    (RESULTS / f"{stem}.txt").write_text(text)
    (RESULTS / f"{stem}.json").write_text(json.dumps(jsonable(
        {"command": command, "environment": env, "drake_settings": options.describe(), "grid": args.grid,
         "jitter": args.jitter, "summary": summary, "met": met, "per_target": rows}), indent=1) + "\n")
    print(f"wrote {RESULTS / (stem + '.txt')} and .json")


if __name__ == "__main__":
    main()
