"""The commands that plan one throw: ``plan``, ``throw`` and ``play``; and ``eval``, which runs a grid.

Each takes the parsed arguments (already checked by :mod:`tossopt.cli.arguments`), prints what it
found and returns the exit status. A refused throw raises the library's typed error, which
:func:`tossopt.cli.main` prints as one line.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from ..errors import InvalidRequest
from .arguments import approach_request, output_path
from .text import describe_plan, describe_simulation, plan_json


def plan_request(args: argparse.Namespace, request: float | tuple[float, float] | None) -> Any:
    """The plan of the target ``(args.x, args.y, args.z)`` for the approach ``request`` [rad]."""
    from .. import plan

    options: dict[str, Any] = {} if args.budget == "default" else {"budget": args.budget}
    return plan((args.x, args.y, args.z), request, robot=args.robot, limits=args.limits, stroke=args.stroke,
                release_jitter=args.release_jitter_ms * 1e-3, **options)


def export_path(args: argparse.Namespace) -> Any:
    """The checked ``--export`` path (None if not given), its format known, before any planning."""
    path = output_path(args, "export")
    if path is not None:
        from ..export import export_format

        export_format(path)
    return path


def export_plan(p: Any, args: argparse.Namespace, path: Any) -> None:
    """Write ``--export`` and say so (on stderr beside ``--json``, whose stdout is the JSON)."""
    samples = p.export(path, rate_hz=args.export_rate)
    print(f"wrote {path}: {samples.times.size} points at {samples.rate_hz:g} Hz from rest at q_pre (bring the robot "
          f"there first); gripper open command at t = {samples.gripper.time:.4f} s",
          file=sys.stderr if getattr(args, "json", False) else sys.stdout)


def cmd_plan(args: argparse.Namespace) -> int:
    """``tossopt plan``: plan a throw and print it (as JSON with ``--json``); ``--export`` writes it for a robot."""
    path = export_path(args)
    p = plan_request(args, approach_request(args))
    print(json.dumps(plan_json(p), indent=2) if args.json else describe_plan(p))
    if path is not None:
        export_plan(p, args, path)
    return 0


def cmd_throw(args: argparse.Namespace) -> int:
    """``tossopt throw``: plan a throw, simulate it, and write its playback with ``--html`` (and the
    trajectory for a robot with ``--export``, with the simulation's gripper command)."""
    request = approach_request(args)
    html = output_path(args, "html")
    path = export_path(args)
    p = plan_request(args, request)
    print(describe_plan(p))
    from .. import simulate

    result = simulate(p)
    print(describe_simulation(result))
    if html is not None:
        from ..viz import save_html

        save_html(result, html, plan=p)
        print(f"wrote {html}")
    if path is not None:  # with the gripper command the simulation gave (its delay measurement is cached)
        export_plan(p, args, path)
    return 0


def cmd_play(args: argparse.Namespace) -> int:
    """``tossopt play``: plan and simulate a throw and play it in a local meshcat viewer until Ctrl-C."""
    p = plan_request(args, approach_request(args))
    print(describe_plan(p))
    shown: Any = p
    if not args.planned:
        from .. import simulate

        shown = simulate(p)
        print(describe_simulation(shown))
    from ..viz import play

    with play(shown, plan=p) as playback:  # it prints the viewer's address and how to stop it
        playback.wait()
    return 0


def cmd_eval(args: argparse.Namespace) -> int:
    """``tossopt eval``: :func:`tossopt.eval.main`, its options checked here first in the command's words."""
    from ..eval import main as eval_main
    from ..eval import max_workers
    from ..eval.robustness import SCENARIOS

    if args.workers > max_workers():
        raise InvalidRequest(f"--workers {args.workers} is too many: at most {max_workers()} (four per CPU here; each "
                             f"worker loads its own planner and scene)")

    for name in ("json", "markdown"):
        output_path(args, name)
    output_path(args, "png", ".png")
    if args.perturb is not None and args.perturb not in (*SCENARIOS, "all"):
        raise InvalidRequest(f"--perturb must be one of {', '.join(repr(s) for s in SCENARIOS)} or 'all', "
                             f"got {args.perturb!r}")
    if args.closed_loop and args.perturb is None:
        raise InvalidRequest("--closed-loop corrects perturbed throws: give --perturb too")
    if args.perturb is not None and args.method != "tossopt":
        raise InvalidRequest(f"--perturb runs tossopt's plans (with its and the seed's release), not --method "
                             f"{args.method}: leave --method out")
    return int(eval_main(args))
