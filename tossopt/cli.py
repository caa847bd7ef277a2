"""The ``tossopt`` command: plan, reach, throw, play and eval.

Degrees at this edge only; everything inside is SI. Errors of tossopt print their message and
exit with status 2, without a traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np

from .errors import TossoptError


def _angle_arg(args: argparse.Namespace) -> float | tuple[float, float] | None:
    if args.approach_deg is not None and (args.approach_min_deg is not None or args.approach_max_deg is not None):
        raise TossoptError("give either --approach-deg or --approach-min-deg/--approach-max-deg, not both")
    if args.approach_deg is not None:
        return math.radians(args.approach_deg)
    if args.approach_min_deg is not None or args.approach_max_deg is not None:
        low = math.radians(args.approach_min_deg if args.approach_min_deg is not None else -89.0)
        high = math.radians(args.approach_max_deg if args.approach_max_deg is not None else 0.0)
        return (low, high)
    return None


def _add_request(p: argparse.ArgumentParser) -> None:
    p.add_argument("x", type=float, help="target x [m]")
    p.add_argument("y", type=float, help="target y [m]")
    p.add_argument("z", type=float, help="target z [m]")
    p.add_argument("--approach-deg", type=float, default=None,
                   help="exact approach angle at the target [deg], negative = descending")
    p.add_argument("--approach-min-deg", type=float, default=None, help="steepest allowed approach [deg]")
    p.add_argument("--approach-max-deg", type=float, default=None, help="shallowest allowed approach [deg]")
    _add_robot(p)
    p.add_argument("--stroke", default="free", help="'free' (every joint, default) or 'seed' (A4/A6)")
    p.add_argument("--budget", type=_budget_arg, default="default",
                   help="solver iterations the search may spend: a number, 'none' (no bound), or "
                        "'default' (well under a second)")


def _budget_arg(text: str) -> int | None | str:
    if text in ("none", "default"):
        return None if text == "none" else text
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"budget must be a whole number, 'none' or 'default', got {text!r}") from None


def _add_robot(p: argparse.ArgumentParser) -> None:
    p.add_argument("--robot", default="iiwa7", help="'iiwa7' (default) or 'iiwa14'")
    p.add_argument("--limits", default="datasheet",
                   help="'datasheet' (real limits, default) or 'seed' (relaxed, not physical)")


def _plan(args: argparse.Namespace) -> Any:
    from .planner import SEARCH_BUDGET, plan

    budget = SEARCH_BUDGET if args.budget == "default" else args.budget
    return plan((args.x, args.y, args.z), _angle_arg(args), robot=args.robot, limits=args.limits,
                stroke=args.stroke, budget=budget)


def _describe(p: Any) -> str:
    r = p.release
    lines = [
        f"target        ({p.target[0]:.3f}, {p.target[1]:.3f}, {p.target[2]:.3f}) m, "
        f"{math.hypot(p.target[0], p.target[1]):.2f} m from the base",
        f"robot         {p.robot.name}, {p.robot.limits.name} limits, {p.stroke} stroke",
        f"release       at t = {r.time:.3f} s, ({r.position[0]:.3f}, {r.position[1]:.3f}, {r.position[2]:.3f}) m, "
        f"{r.speed:.2f} m/s; lambda = {r.fraction:.3f}, tau = {r.throw_time:.3f} s",
        f"flight        {p.flight_time:.3f} s, approach {math.degrees(p.approach_angle):.2f} deg",
        f"landing       ({p.landing[0]:.4f}, {p.landing[1]:.4f}, {p.landing[2]:.4f}) m, "
        f"error {p.checks.landing_error * 1e3:.3f} mm",
        f"peak speed    {p.checks.max_speed_ratio * 100:.0f}% of the joint limit, peak torque "
        f"{p.checks.max_torque_ratio * 100:.0f}% of the effort limit",
        f"trajectory    {p.trajectory.duration:.3f} s; planned in {p.solver.total_time * 1e3:.1f} ms "
        f"({p.solver.iterations} iterations, {p.solver.status}, {p.solver.starts_tried} start(s))",
    ]
    return "\n".join(lines)


def cmd_plan(args: argparse.Namespace) -> int:
    p = _plan(args)
    print(json.dumps(p.to_dict(), indent=2) if args.json else _describe(p))
    return 0


def cmd_reach(args: argparse.Namespace) -> int:
    from .planner import get_planner

    planner = get_planner(args.robot, args.limits, args.stroke)
    angle = math.radians(args.approach_deg)
    headings = np.radians(np.arange(0.0, 360.0, args.heading_step))
    heights = [float(h) for h in args.heights]
    table = np.zeros((len(heights), len(headings)))
    total = table.size
    for i, height in enumerate(heights):
        for j, heading in enumerate(headings):
            table[i, j], _ = planner.max_reach(float(heading), height, angle)
            done = i * len(headings) + j + 1
            print(f"\r  reach map {done}/{total}", end="", file=sys.stderr, flush=True)
    print(file=sys.stderr)
    print(f"max throw distance [m], {args.robot}, {args.limits} limits, approach {args.approach_deg:g} deg")
    print("height \\ heading " + " ".join(f"{math.degrees(h):6.0f}" for h in headings))
    for height, row in zip(heights, table):
        print(f"{height:+15.2f} " + " ".join(f"{d:6.2f}" for d in row))
    if args.png:
        from .viz.figures import reach_map

        reach_map(headings, np.array(heights), table, path=args.png)
        print(f"wrote {args.png}")
    return 0


def cmd_throw(args: argparse.Namespace) -> int:
    from .sim import simulate

    p = _plan(args)
    print(_describe(p))
    result = simulate(p)
    print(f"simulated     landing ({result.landing[0]:.4f}, {result.landing[1]:.4f}, {result.landing[2]:.4f}) m, "
          f"XY error {result.xy_error * 100:.2f} cm, angle error {math.degrees(result.angle_error):.2f} deg")
    if args.html:
        from .viz import save_html

        save_html(result, args.html, plan=p)
        print(f"wrote {args.html}")
    return 0


def cmd_play(args: argparse.Namespace) -> int:
    from .sim import simulate
    from .viz import play

    p = _plan(args)
    print(_describe(p))
    with play(p if args.planned else simulate(p), plan=p) as playback:
        print("playing; press Ctrl-C to stop the viewer", file=sys.stderr)
        playback.wait()
    return 0


def cmd_eval(args: argparse.Namespace) -> int:
    from .evaluate import main as eval_main

    return int(eval_main(args))


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="tossopt", description="Plan, simulate and play back iiwa throws.")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("plan", help="plan a throw and print it")
    _add_request(p)
    p.add_argument("--json", action="store_true", help="print the plan as JSON")
    p.set_defaults(func=cmd_plan)
    p = sub.add_parser("reach", help="how far the robot can throw, per heading and height")
    _add_robot(p)
    p.add_argument("--stroke", default="free")
    p.add_argument("--approach-deg", type=float, default=-45.0)
    p.add_argument("--heights", type=float, nargs="+", default=[-0.5, 0.0, 0.5])
    p.add_argument("--heading-step", type=float, default=45.0, help="[deg]")
    p.add_argument("--png", default=None, help="also save the reach map as a PNG")
    p.set_defaults(func=cmd_reach)
    p = sub.add_parser("throw", help="plan, simulate in MuJoCo, and write an HTML playback")
    _add_request(p)
    p.add_argument("--html", default=None, help="write a self-contained HTML playback here")
    p.set_defaults(func=cmd_throw)
    p = sub.add_parser("play", help="plan, simulate and play in a local meshcat viewer")
    _add_request(p)
    p.add_argument("--planned", action="store_true", help="play the plan instead of the simulation")
    p.set_defaults(func=cmd_play)
    p = sub.add_parser("eval", help="evaluate over a target grid in simulation")
    p.add_argument("--grid", default="seed", help="'seed' (the seed's 175 targets) or 'reach'")
    _add_robot(p)
    p.add_argument("--method", default="tossopt", help="'tossopt', 'seed' (the rebuilt seed method) or 'both'")
    p.add_argument("--json", default=None, help="write results as JSON here")
    p.add_argument("--markdown", default=None, help="write the table as Markdown here")
    p.add_argument("--png", default=None, help="write the XY error map here")
    p.add_argument("--small", action="store_true", help="a small grid (for CI and notebooks)")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--perturb", default=None,
                   help="throw under perturbations: 'random' (one per target), 'none', one kind at an end of "
                        "the issue's range ('delay -20 ms', 'delay +20 ms', 'mass x0.5', 'mass x2', "
                        "'offset 1 cm', 'friction 0.3', 'friction 1.0', 'sensor noise') or 'all'")
    p.add_argument("--closed-loop", action="store_true",
                   help="with --perturb: also re-plan once for the target minus the observed miss and throw again")
    p.add_argument("--perturb-seed", type=int, default=0, help="seed of the random perturbations")
    p.set_defaults(func=cmd_eval)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except TossoptError as exc:
        print(f"tossopt: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("tossopt: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
