"""The ``tossopt`` command: plan, reach, throw, play and eval.

Degrees at this edge only; everything inside is SI. Every argument is checked before any
planning, simulation or evaluation starts, output paths included; a bad one, or a throw the
planner refuses, prints one line on stderr and exits with status 2, without a traceback. The
library's messages speak Python (``budget=None``, ``limits='seed'``): here they are told in the
command's own options.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from .errors import InfeasibleThrow, InvalidRequest, TossoptError
from .robot import LIMIT_PROFILES, ROBOT_NAMES
from .validation import MAX_TARGET_HEIGHT, MIN_TARGET_DISTANCE
from .viz.output import writable_file

STEEPEST_DEG = -89.0
"""The steepest approach [deg] an open range starts from (the library's own bound)."""
REACH_RESOLUTION = 0.01
"""How finely [m] ``tossopt reach`` searches for the farthest throw ``tossopt plan`` finds."""

# The library's words for its Python arguments, and this command's for the same thing.
_PYTHON_TO_CLI = (
    ("plan(..., budget=None) searches without a bound", "--budget none searches without a bound"),
    ("budget=None", "--budget none"),
    ("limits='seed'", "--limits seed"),
    ("limits='datasheet'", "--limits datasheet"),
    ("stroke='seed'", "--stroke seed"),
    ("stroke='free'", "--stroke free"),
    ("at approach between", "at an approach between"),
    (" at between ", " between "),
)


def cli_message(message: str) -> str:
    """A library message as the command line says it: options instead of Python arguments.

    >>> cli_message("Try a closer target, or limits='seed' (not physical).")
    'Try a closer target, or --limits seed (not physical).'
    """
    for python, cli in _PYTHON_TO_CLI:
        message = message.replace(python, cli)
    return message


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line (with where to look) instead of the usage block."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


# --- argument types (argparse turns their ArgumentTypeError into one line) ---------------------


def _finite(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def _height(text: str) -> float:
    value = _finite(text)
    if abs(value) > MAX_TARGET_HEIGHT:
        raise argparse.ArgumentTypeError(f"a target height must lie within ±{MAX_TARGET_HEIGHT:g} m of the robot "
                                         f"base, got {text}")
    return value


def _heading_step(text: str) -> float:
    value = _finite(text)
    if not 0.0 < value <= 360.0:
        raise argparse.ArgumentTypeError(f"the heading step must be above 0 and at most 360 degrees, got {text} "
                                         f"(e.g. 45 for 8 headings)")
    return value


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {text}")
    return value


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"a seed must be 0 or more, got {text}")
    return value


def _budget(text: str) -> int | None | str:
    if text in ("none", "default"):
        return None if text == "none" else text
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"the budget must be a whole number of solver iterations (at least 1), "
                                         f"'none' (no bound) or 'default', got {text!r}")
    return value


def _approach(text: str) -> float:
    """An exact approach angle [deg]: descending, so below 0 and above -90."""
    value = _finite(text)
    if value == 0.0:
        raise argparse.ArgumentTypeError(
            "0 degrees is horizontal: the ball must arrive descending, so give a negative angle, e.g. -45")
    if value > 0.0:
        raise argparse.ArgumentTypeError(
            f"{text} degrees would arrive rising: the ball must arrive descending, so give a negative angle "
            f"(e.g. -{text.lstrip('+')})")
    if value <= -90.0:
        raise argparse.ArgumentTypeError(
            f"{text} degrees is not a throw: the angle must lie above -90 (straight down), e.g. -45")
    return value


def _approach_bound(text: str) -> float:
    """An end of an approach range [deg]: in [-89, 0] (the library starts its ranges at -89)."""
    value = _finite(text)
    if value > 0.0:
        raise argparse.ArgumentTypeError(
            f"{text} degrees is rising: the ball must arrive descending, so a range lies at or below 0")
    if value < STEEPEST_DEG:
        raise argparse.ArgumentTypeError(f"a range lies between {STEEPEST_DEG:g} and 0 degrees, got {text} (for "
                                         f"a steeper angle, ask for it exactly with --approach-deg)")
    return value


# --- checks made before the work ---------------------------------------------------------------


def _angle_arg(args: argparse.Namespace) -> float | tuple[float, float] | None:
    """The approach request in radians, from the degree options."""
    low_deg, high_deg = args.approach_min_deg, args.approach_max_deg
    if args.approach_deg is not None and (low_deg is not None or high_deg is not None):
        raise InvalidRequest("give either --approach-deg or --approach-min-deg/--approach-max-deg, not both")
    if args.approach_deg is not None:
        return math.radians(args.approach_deg)
    if low_deg is None and high_deg is None:
        return None
    high = 0.0 if high_deg is None else high_deg
    low = STEEPEST_DEG if low_deg is None else low_deg
    if low > high:
        raise InvalidRequest(f"--approach-min-deg {low:g} is above --approach-max-deg {high:g}: the minimum is the "
                             f"steepest angle, so it must be at or below the maximum (e.g. --approach-min-deg -60 "
                             f"--approach-max-deg -30)")
    return (math.radians(low), math.radians(high))


def _output(args: argparse.Namespace, name: str, suffix: str | None = None) -> Path | None:
    value = getattr(args, name)
    if value is None:
        return None
    return writable_file(value, f"--{name.replace('_', '-')}", suffix=suffix)


# --- printing ----------------------------------------------------------------------------------


def _num(value: float, digits: int) -> str:
    """``value`` with ``digits`` decimals, never ``-0.000`` (a rounded negative zero reads as a sign)."""
    return f"{round(value, digits) + 0.0:.{digits}f}"  # round() gives -0.0 for those; + 0.0 makes it 0.0


def _vec(values: Any, digits: int) -> str:
    return "(" + ", ".join(_num(float(v), digits) for v in values) + ")"


def _describe(p: Any) -> str:
    r = p.release
    lines = [
        f"target        {_vec(p.target, 3)} m, {math.hypot(p.target[0], p.target[1]):.2f} m from the base",
        f"robot         {p.robot.name}, {p.robot.limits.name} limits, {p.stroke} stroke",
        f"release       at t = {r.time:.3f} s, {_vec(r.position, 3)} m, {r.speed:.2f} m/s; "
        f"lambda = {r.fraction:.3f}, tau = {r.throw_time:.3f} s",
        f"flight        {p.flight_time:.3f} s, approach {_num(math.degrees(p.approach_angle), 2)} deg",
        f"landing       {_vec(p.landing, 4)} m, error {p.checks.landing_error * 1e3:.3f} mm",
        f"peak speed    {p.checks.max_speed_ratio * 100:.0f}% of the joint limit, peak torque "
        f"{p.checks.max_torque_ratio * 100:.0f}% of the effort limit",
        f"trajectory    {p.trajectory.duration:.3f} s; planned in {p.solver.total_time * 1e3:.1f} ms "
        f"({p.solver.iterations} iterations, {p.solver.status}, {p.solver.starts_tried} start(s))",
    ]
    return "\n".join(lines)


def _describe_simulation(result: Any) -> str:
    if not result.landed:
        return f"simulated     no landing: the ball {'left the gripper but ' if result.released else ''}never " \
               f"came down through the target's height"
    return (f"simulated     landing {_vec(result.landing, 4)} m, XY error {result.xy_error * 100:.2f} cm, "
            f"angle error {_num(math.degrees(result.angle_error), 2)} deg")


_JSON_UNITS = {
    "target": "m", "landing": "m", "approach_angle": "rad", "approach_angle_request": "rad (low, high)",
    "approach_angle_deg": "deg", "approach_angle_request_deg": "deg (low, high)", "flight_time": "s",
    "duration": "s", "q_pre": "rad", "q_post": "rad", "release.q": "rad", "release.dq": "rad/s",
    "release.position": "m", "release.velocity": "m/s", "release.time": "s", "release.fraction": "-",
    "release.throw_time": "s", "checks.landing": "m", "checks.approach_angle": "rad", "checks.landing_error": "m",
    "checks.angle_error": "rad", "checks.*_ratio": "share of the limit", "checks.*_clearance": "m",
    "solver.solve_time": "s", "solver.total_time": "s",
}


def _plan_json(p: Any) -> dict[str, Any]:
    """The plan's own dictionary (SI units: radians), with the angles in degrees beside and the units named."""
    data = p.to_dict()
    data["approach_angle_deg"] = math.degrees(float(data["approach_angle"]))
    data["approach_angle_request_deg"] = [math.degrees(float(a)) for a in data["approach_angle_request"]]
    data["units"] = dict(_JSON_UNITS)
    return data


def _progress(label: str, done: int, total: int) -> None:
    if sys.stderr.isatty():
        print(f"\r  {label} {done}/{total}", end="" if done < total else "\n", file=sys.stderr, flush=True)


# --- the commands ------------------------------------------------------------------------------


def _plan(args: argparse.Namespace, request: float | tuple[float, float] | None) -> Any:
    from . import plan

    options: dict[str, Any] = {} if args.budget == "default" else {"budget": args.budget}
    return plan((args.x, args.y, args.z), request, robot=args.robot, limits=args.limits, stroke=args.stroke,
                **options)


def cmd_plan(args: argparse.Namespace) -> int:
    p = _plan(args, _angle_arg(args))
    print(json.dumps(_plan_json(p), indent=2) if args.json else _describe(p))
    return 0


def verified_reach(optimum: float, plans: Callable[[float], bool], *,
                   resolution: float = REACH_RESOLUTION) -> float:
    """The farthest distance [m], on a ``resolution`` grid at or below ``optimum``, at which a throw is planned.

    The reach problem's optimum leaves out checks a plan must pass (the whole trajectory's
    limits, collisions, a clean release), so a throw that far may be refused. This asks the
    planner itself: at the optimum, then stepping down 1, 2, 4, … grid steps to a distance it
    plans, then halving the gap to the nearest refusal above it. (Refusals need not be monotone
    in the distance: the answer is a distance that was planned, with a refusal at most one grid
    step above it.)

    Args:
        optimum: the reach problem's distance [m], where the search starts.
        plans: ``plans(distance)``: whether a throw that far [m] is planned.
        resolution: the grid [m].

    Returns:
        The distance [m], or NaN if nothing was planned down to the closest target allowed.
    """
    def on_grid(distance: float) -> float:
        return round(math.floor(distance / resolution + 1e-9) * resolution, 9)

    if not optimum >= MIN_TARGET_DISTANCE:
        return math.nan
    refused = on_grid(optimum)
    if plans(refused):
        return refused
    good, step = math.nan, resolution
    while not math.isfinite(good):
        candidate = round(refused - step, 9)
        if candidate < MIN_TARGET_DISTANCE:
            return math.nan
        if plans(candidate):
            good = candidate
        else:
            refused, step = candidate, 2 * step
    while refused - good > 1.5 * resolution:
        middle = round(good + round((refused - good) / (2 * resolution)) * resolution, 9)
        if plans(middle):
            good = middle
        else:
            refused = middle
    return good


def _reach(planner: Any, heading: float, height: float, angle: float) -> float:
    """The reach problem's distance [m] at a heading [rad] and height [m] (0 if nothing was found)."""
    distance, _ = planner.max_reach(heading, height, angle)
    return float(distance)


def _planned(planner: Any, heading: float, height: float, angle: float) -> Callable[[float], bool]:
    """Whether the planner plans a throw at a distance [m] there (what ``tossopt plan`` would answer)."""
    direction = np.array([math.cos(heading), math.sin(heading), 0.0])

    def plans(distance: float) -> bool:
        try:  # the refusal's diagnosis is not needed here, only whether a throw is found
            planner.plan(distance * direction + np.array([0.0, 0.0, height]), angle, diagnose=False)
        except InfeasibleThrow:
            return False
        return True

    return plans


def cmd_reach(args: argparse.Namespace) -> int:
    from .planning.planner import get_planner

    png = _output(args, "png", ".png")
    planner = get_planner(args.robot, args.limits, args.stroke)
    angle = math.radians(args.approach_deg)
    headings = np.radians(np.arange(0.0, 360.0 - 1e-9, args.heading_step))
    heights = [float(h) + 0.0 for h in args.heights]  # + 0.0: a -0 height is 0
    optimum = np.zeros((len(heights), len(headings)))
    verified = np.full_like(optimum, math.nan)
    total = optimum.size
    for i, height in enumerate(heights):
        for j, heading in enumerate(headings):
            optimum[i, j] = _reach(planner, float(heading), height, angle)
            if not args.quick:
                verified[i, j] = verified_reach(optimum[i, j], _planned(planner, float(heading), height, angle))
            _progress("reach map", i * len(headings) + j + 1, total)
    setting = f"{args.robot}, {args.limits} limits, {args.stroke} stroke, approach {args.approach_deg:g} deg"
    header = "height [m] \\ heading [deg] " + " ".join(f"{math.degrees(h):6.0f}" for h in headings)

    def table(values: np.ndarray) -> list[str]:
        return [f"{_num(height, 2):>26} " + " ".join("     —" if not d > 0 else f"{d:6.2f}" for d in row)
                for height, row in zip(heights, values)]

    lines: list[str] = []
    if not args.quick:
        lines += [f"farthest throw [m] that 'tossopt plan' plans, verified by planning it to "
                  f"{REACH_RESOLUTION * 100:g} cm ({setting}; — : none planned):", header, *table(verified), ""]
    lines += [f"reach problem's optimum [m] ({setting}): an upper estimate, not checked along the whole "
              f"trajectory, so 'tossopt plan' may refuse a throw that far:", header, *table(optimum)]
    print("\n".join(lines))
    if png is not None:
        from .viz.figures import reach_map

        if args.quick:
            reach_map(headings, np.array(heights), optimum, path=png, label="reach problem's optimum [m], not verified",
                      title=f"farthest throw, the reach problem's optimum: {setting}")
        else:
            reach_map(headings, np.array(heights), verified, path=png, optimum=optimum,
                      label="farthest throw planned [m]", title=f"farthest throw, verified by planning it: {setting}")
        print(f"wrote {png}")
    return 0


def cmd_throw(args: argparse.Namespace) -> int:
    request = _angle_arg(args)
    html = _output(args, "html")
    p = _plan(args, request)
    print(_describe(p))
    from . import simulate

    result = simulate(p)
    print(_describe_simulation(result))
    if html is not None:
        from .viz import save_html

        save_html(result, html, plan=p)
        print(f"wrote {html}")
    return 0


def cmd_play(args: argparse.Namespace) -> int:
    p = _plan(args, _angle_arg(args))
    print(_describe(p))
    shown: Any = p
    if not args.planned:
        from . import simulate

        shown = simulate(p)
        print(_describe_simulation(shown))
    from .viz import play

    with play(shown, plan=p) as playback:  # it prints the viewer's address and how to stop it
        playback.wait()
    return 0


def cmd_eval(args: argparse.Namespace) -> int:
    from .evaluate import main as eval_main
    from .evaluate import max_workers
    from .robustness import SCENARIOS

    if args.workers > max_workers():
        raise InvalidRequest(f"--workers {args.workers} is too many: at most {max_workers()} (four per CPU here; each "
                             f"worker loads its own planner and scene)")

    for name in ("json", "markdown"):
        _output(args, name)
    _output(args, "png", ".png")
    if args.perturb is not None and args.perturb not in (*SCENARIOS, "all"):
        raise InvalidRequest(f"--perturb must be one of {', '.join(repr(s) for s in SCENARIOS)} or 'all', "
                             f"got {args.perturb!r}")
    if args.closed_loop and args.perturb is None:
        raise InvalidRequest("--closed-loop corrects perturbed throws: give --perturb too")
    if args.perturb is not None and args.method != "tossopt":
        raise InvalidRequest(f"--perturb runs tossopt's plans (with its and the seed's release), not --method "
                             f"{args.method}: leave --method out")
    return int(eval_main(args))


# --- the parser --------------------------------------------------------------------------------


def _add_robot(p: argparse.ArgumentParser) -> None:
    p.add_argument("--robot", default="iiwa7", choices=ROBOT_NAMES, help="the arm (default iiwa7)")
    p.add_argument("--limits", default="datasheet", choices=LIMIT_PROFILES,
                   help="'datasheet': the real joint limits (default); 'seed': the seed paper's relaxed ones "
                        "(not physical)")


def _add_stroke(p: argparse.ArgumentParser) -> None:
    p.add_argument("--stroke", default="free", choices=("free", "seed"),
                   help="'free': every joint moves (default); 'seed': only A4 and A6, the seed's stroke")


def _add_request(p: argparse.ArgumentParser) -> None:
    p.add_argument("x", type=_finite, help="target x [m], in the robot's base frame")
    p.add_argument("y", type=_finite, help="target y [m]")
    p.add_argument("z", type=_finite, help="target z [m], up from the base")
    p.add_argument("--approach-deg", type=_approach, default=None, metavar="DEG",
                   help="exact approach angle at the target [deg], between -90 and 0 (negative = descending); "
                        "default: any descending angle, the planner chooses")
    p.add_argument("--approach-min-deg", type=_approach_bound, default=None, metavar="DEG",
                   help=f"a range instead: the steepest approach allowed [deg], {STEEPEST_DEG:g} to 0 "
                        f"(default {STEEPEST_DEG:g})")
    p.add_argument("--approach-max-deg", type=_approach_bound, default=None, metavar="DEG",
                   help=f"a range instead: the shallowest approach allowed [deg], {STEEPEST_DEG:g} to 0 "
                        f"(default 0)")
    _add_robot(p)
    _add_stroke(p)
    p.add_argument("--budget", type=_budget, default="default", metavar="N",
                   help="solver iterations the search may spend: a number, 'none' (no bound: slower at the edge "
                        "of the reach), or 'default' (the planner's own bound)")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="tossopt", description="Plan, simulate and play back throws of a ball by a KUKA iiwa "
                     "arm. Lengths in metres, angles in degrees.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    p = sub.add_parser("plan", help="plan a throw to a target and print it",
                       description="Plan a throw of the grasped ball to the target (x, y, z) and print it.")
    _add_request(p)
    p.add_argument("--json", action="store_true",
                   help="print the plan as JSON (SI units: angles in radians, with degree copies of the approach "
                        "angle; its 'units' entry names them)")
    p.set_defaults(func=cmd_plan)

    p = sub.add_parser("reach", help="how far the robot can throw, per heading and height",
                       description="How far the robot can throw, per heading and target height: the farthest "
                                   "throw 'tossopt plan' plans (each figure verified by planning it), beside the "
                                   "reach problem's optimum, an upper estimate.")
    _add_robot(p)
    _add_stroke(p)
    p.add_argument("--approach-deg", type=_approach, default=-45.0, metavar="DEG",
                   help="approach angle at the target [deg], between -90 and 0 (default -45)")
    p.add_argument("--heights", type=_height, nargs="+", default=[-0.5, 0.0, 0.5], metavar="Z",
                   help="target heights [m] relative to the robot base (default -0.5 0 0.5)")
    p.add_argument("--heading-step", type=_heading_step, default=45.0, metavar="DEG",
                   help="spacing of the headings from 0 [deg], above 0 and at most 360 (default 45: 8 headings)")
    p.add_argument("--quick", action="store_true",
                   help="only the reach problem's optimum, without planning throws to verify it (verifying takes "
                        "a few plans per cell, a refused one up to a second or two)")
    p.add_argument("--png", default=None, metavar="FILE", help="also save the reach map as this PNG file")
    p.set_defaults(func=cmd_reach)

    p = sub.add_parser("throw", help="plan a throw, simulate it in MuJoCo, optionally write an HTML playback",
                       description="Plan a throw, simulate it in MuJoCo and print where the ball lands.")
    _add_request(p)
    p.add_argument("--html", default=None, metavar="FILE",
                   help="also write a self-contained HTML playback to this file")
    p.set_defaults(func=cmd_throw)

    p = sub.add_parser("play", help="plan, simulate and play a throw in a local meshcat viewer",
                       description="Plan and simulate a throw, and play it in a meshcat viewer on 127.0.0.1 "
                                   "until Ctrl-C.")
    _add_request(p)
    p.add_argument("--planned", action="store_true", help="play the plan itself instead of its simulation")
    p.set_defaults(func=cmd_play)

    p = sub.add_parser("eval", help="plan and simulate a grid of targets; print the error table",
                       description="Plan and simulate every target of a grid and print the seed paper's error "
                                   "table (XY in cm, angles in degrees). A full grid takes minutes; --small runs "
                                   "6 targets.")
    p.add_argument("--grid", default="seed", choices=("seed", "reach"),
                   help="'seed': the seed paper's 175 targets (default); 'reach': 168 targets the real iiwa 7 "
                        "reaches")
    _add_robot(p)
    p.add_argument("--method", default="tossopt", choices=("tossopt", "seed", "both"),
                   help="'tossopt' (default), 'seed' (the rebuilt seed method) or 'both'")
    p.add_argument("--json", default=None, metavar="FILE", help="write the results as JSON to this file (SI units)")
    p.add_argument("--markdown", default=None, metavar="FILE", help="write the table as Markdown to this file")
    p.add_argument("--png", default=None, metavar="FILE",
                   help="write the XY error map (or, with --perturb, the error bars) to this PNG file")
    p.add_argument("--small", action="store_true", help="a 6-target grid (for CI and notebooks)")
    p.add_argument("--workers", type=_positive_int, default=2, metavar="N",
                   help="processes to run targets in (default 2)")
    p.add_argument("--perturb", default=None, metavar="KIND",
                   help="throw under perturbations: 'random' (one per target), 'none', one kind at an end of "
                        "the studied range ('delay -20 ms', 'delay +20 ms', 'mass x0.5', 'mass x2', "
                        "'offset 1 cm', 'friction 0.3', 'friction 1.0', 'sensor noise') or 'all'")
    p.add_argument("--closed-loop", action="store_true",
                   help="with --perturb: also re-plan once for the target minus the observed miss and throw again")
    p.add_argument("--perturb-seed", type=_seed, default=0, metavar="N",
                   help="seed of the random perturbations (default 0)")
    p.set_defaults(func=cmd_eval)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (2 for a refused or malformed request)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except TossoptError as exc:
        print(f"tossopt {args.command}: {cli_message(str(exc))}", file=sys.stderr)
        return 2
    except OSError as exc:  # a file that could be written when checked, and no longer could
        print(f"tossopt {args.command}: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("tossopt: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
