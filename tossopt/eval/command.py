"""``tossopt eval``: evaluate a grid in simulation, print the table and write the outputs.

Every setting and output path is checked before the first target is planned. Targets run in a
process pool or on a Ray cluster (:mod:`tossopt.eval.executors`); each worker builds its own
planner and scene.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InvalidRequest
from .executors import check_executor, check_workers
from .grids import approach_text, grid_targets
from .metrics import ThrowRecord, summarize
from .report import JSON_UNITS, jsonable, markdown_report, report, write_figures
from .robustness import (
    DRAKE_SCENARIOS,
    ENGINE_NAMES,
    SCENARIOS,
    robustness_table,
    run_robustness,
    summarize_robustness,
)
from .run import ENGINES, METHODS, check_engine, check_method, check_setup, run_grid


def output_paths(args: argparse.Namespace) -> dict[str, Path | None]:
    """The ``json``, ``markdown`` and ``png`` paths of ``args``, checked before any work."""
    from ..viz.output import writable_file

    paths: dict[str, Path | None] = {}
    for name, suffix in (("json", None), ("markdown", None), ("png", ".png")):
        value = getattr(args, name, None)
        paths[name] = None if value is None else writable_file(value, f"--{name}", suffix=suffix)
    return paths


def executor_choice(args: argparse.Namespace) -> tuple[str, str | None, int]:
    """``(executor, address, workers)`` of ``args`` (``executor`` and ``ray_address`` optional: local), checked."""
    executor = check_executor(getattr(args, "executor", "local"), getattr(args, "ray_address", None))
    address = getattr(args, "ray_address", None)
    return executor, address, check_workers(args.workers, executor, address)


def engine_choice(args: argparse.Namespace) -> tuple[str, ...]:
    """The engines of ``args.engine`` (optional: MuJoCo): ``"mujoco"``, ``"drake"`` or ``"both"``, checked."""
    engine = getattr(args, "engine", "mujoco")
    engines = ENGINES if engine == "both" else (engine,)
    for name in engines:
        check_engine(name)
    return engines


def main(args: argparse.Namespace) -> int:
    """``tossopt eval``: evaluate a grid in simulation, print the table and write the outputs.

    Args:
        args: ``grid`` (``"seed"``/``"reach"``), ``robot``, ``limits``, ``method``
            (``"tossopt"``, ``"seed"`` or ``"both"``), ``json``, ``markdown``, ``png`` (paths or
            None), ``small`` (bool), ``workers`` (int); optionally ``engine`` (``"mujoco"``, the
            default, ``"drake"`` or ``"both"``: on the seed's grid the table puts the paper's figures
            beside each engine's rows); ``executor`` (``"local"``, the
            default, or ``"ray"``) and ``ray_address`` (see :func:`~tossopt.eval.executors.run_pool`),
            ``perturb``, ``closed_loop``, ``perturb_seed`` (see :func:`perturbed_main`).

    Returns:
        0.

    Raises:
        InvalidRequest: an unknown grid, method, robot, scenario or executor, fewer than one worker,
            or an output path that cannot be written (all checked before the first target is planned).
        ExecutorUnavailable: ``--executor ray`` without Ray installed, or no cluster at the address.
    """
    check_method(args.method, METHODS)
    executor, address, workers = executor_choice(args)
    targets, approach = grid_targets(args.grid, bool(args.small))
    check_setup(args.robot, args.limits, approach, args.method)
    outputs = output_paths(args)
    progress = True  # a bar on stderr when it is a terminal
    if getattr(args, "perturb", None) is not None:
        return perturbed_main(args, targets, approach)
    if getattr(args, "closed_loop", False):
        raise InvalidRequest("--closed-loop corrects perturbed throws: give --perturb too")
    methods = ("tossopt", "seed") if args.method == "both" else (args.method,)
    engines = engine_choice(args)
    by_engine: dict[str, list[ThrowRecord]] = {engine: [] for engine in engines}
    timings: dict[str, float] = {}
    for engine in engines:
        for method in methods:
            started = time.perf_counter()
            by_engine[engine] += run_grid(targets, method, approach, robot=args.robot, limits=args.limits,
                                          workers=workers, progress=progress, executor=executor, address=address,
                                          engine=engine)
            timings[method if engines == ("mujoco",) else f"{method} ({engine})"] = time.perf_counter() - started
    records = by_engine["mujoco" if "mujoco" in by_engine else engines[0]]
    compare = by_engine if args.grid == "seed" or engines != ("mujoco",) else None
    data = report(records, grid=args.grid, robot=args.robot, limits=args.limits, small=bool(args.small),
                  approach=approach, timings=timings, workers=workers, by_engine=compare)
    rows = summarize(records)
    text = markdown_report(data, rows, compare)
    print(text)
    if outputs["json"] is not None:
        outputs["json"].write_text(json.dumps(data, indent=1))
        print(f"wrote {outputs['json']}", file=sys.stderr)
    if outputs["markdown"] is not None:
        outputs["markdown"].write_text(text)
        print(f"wrote {outputs['markdown']}", file=sys.stderr)
    if outputs["png"] is not None:
        for written in write_figures(str(outputs["png"]), records, targets, approach, args.robot, args.limits):
            print(f"wrote {written}", file=sys.stderr)
    return 0


def perturbed_main(args: argparse.Namespace, targets: np.ndarray, approach: Any) -> int:
    """``tossopt eval --perturb``: the grid under perturbations (:mod:`tossopt.eval.robustness`).

    ``args.perturb``: a scenario of :data:`tossopt.eval.robustness.SCENARIOS` or ``"all"``;
    ``args.closed_loop``: also the once-corrected throw; ``args.perturb_seed``: the seed;
    ``args.engine`` (optional: MuJoCo): the same plans thrown in each engine of
    :func:`engine_choice`, under the scenarios it models
    (:func:`~tossopt.eval.robustness.engine_scenarios`). tossopt's plans only; the seed's
    launch-angle release runs on them beside the compensated one. ``args.png``: the RMS error
    per scenario and controller as bars (per engine too when there are several).

    Raises:
        InvalidRequest: an unknown scenario or engine, an engine that models none of the
            scenarios, ``--method`` other than tossopt, a negative seed, or an output path that
            cannot be written.
    """
    if args.perturb not in (*SCENARIOS, "all"):
        raise InvalidRequest(f"--perturb must be one of {', '.join(repr(s) for s in SCENARIOS)} or 'all', "
                             f"got {args.perturb!r}")
    if args.method != "tossopt":
        raise InvalidRequest(f"--perturb runs tossopt's plans (with its and the seed's release), "
                             f"not --method {args.method}")
    outputs = output_paths(args)
    executor, address, workers = executor_choice(args)
    engines = engine_choice(args)
    scenarios = SCENARIOS if args.perturb == "all" else (args.perturb,)
    started = time.perf_counter()
    records = run_robustness(targets, approach, tuple(scenarios), robot=args.robot, limits=args.limits,
                             closed_loop=bool(args.closed_loop), seed=getattr(args, "perturb_seed", 0),
                             engines=engines, workers=workers, progress=True, executor=executor, address=address)
    rows = summarize_robustness(records)
    closed = ("; \"closed loop\": compensated, re-planned once for the target minus the first throw's miss on "
              "the first throw's arm motion (less of the miss where that motion does not reach it)"
              if args.closed_loop else "")
    where = " and ".join(ENGINE_NAMES[e] for e in engines)
    drake = (f"; in Drake the scenarios its cell models ({', '.join(DRAKE_SCENARIOS)})" if "drake" in engines
             else "")
    text = (f"# tossopt eval: {args.grid} grid{' (small)' if args.small else ''} under perturbations, "
            f"{args.robot}, {args.limits} limits, in {where}\n\nApproach request {approach_text(approach)}; XY "
            f"error to the target over the landed throws; \"seed\": the seed's launch-angle release (0°, 20 Hz "
            f"gripper) on the same plans{closed}{drake}. Wall time {time.perf_counter() - started:.0f} s on "
            f"{workers} worker(s).\n\n"
            f"{robustness_table(rows)}\n")
    print(text)
    if outputs["json"] is not None:
        data = {"grid": args.grid, "robot": args.robot, "limits": args.limits, "small": bool(args.small),
                "scenarios": list(scenarios), "engines": list(engines), "closed_loop": bool(args.closed_loop),
                "units": JSON_UNITS, "rows": [asdict(r) for r in rows], "throws": [asdict(r) for r in records]}
        outputs["json"].write_text(json.dumps(jsonable(data), indent=1))
        print(f"wrote {outputs['json']}", file=sys.stderr)
    if outputs["markdown"] is not None:
        outputs["markdown"].write_text(text)
        print(f"wrote {outputs['markdown']}", file=sys.stderr)
    if outputs["png"] is not None:
        from ..viz.figures import robustness_bars

        bars = rows if len(engines) == 1 else [replace(r, controller=f"{r.controller}, {ENGINE_NAMES[r.engine]}")
                                               for r in rows]
        robustness_bars(bars, path=outputs["png"], title=f"Landing error under perturbations, {args.grid} grid, "
                                                          f"{args.limits} limits")
        print(f"wrote {outputs['png']}", file=sys.stderr)
    return 0
