"""The command line's syntax: its options, their types (degrees at this edge), and checks made before the work.

Every argument is checked here, before any planning, simulation or evaluation starts, output
paths included; a bad one is one line on stderr (argparse's, shortened by :class:`_Parser`, or an
:class:`~tossopt.errors.InvalidRequest`) and exit status 2.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import NoReturn

from ..errors import InvalidRequest
from ..robot import LIMIT_PROFILES, ROBOT_NAMES
from ..validation import MAX_JITTER, MAX_TARGET_HEIGHT
from ..viz.output import writable_file

STEEPEST_DEG = -89.0
"""The steepest approach [deg] an open range starts from (the library's own bound)."""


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


def _whole(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None


def _positive_int(text: str) -> int:
    value = _whole(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {text}")
    return value


def _seed(text: str) -> int:
    value = _whole(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"a seed must be 0 or more, got {text}")
    return value


def _jitter_ms(text: str) -> float:
    value = _finite(text)
    if not 0.0 <= value <= MAX_JITTER * 1e3:
        raise argparse.ArgumentTypeError(f"the release jitter must lie in [0, {MAX_JITTER * 1e3:g}] ms, got {text}")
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


def approach_request(args: argparse.Namespace) -> float | tuple[float, float] | None:
    """The approach request [rad] of ``plan``, ``throw`` and ``play``, from their degree options.

    Raises:
        InvalidRequest: both an exact angle and a range, or a range whose ends are swapped.
    """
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


def output_path(args: argparse.Namespace, name: str, suffix: str | None = None) -> Path | None:
    """The checked path of the output option ``name`` (None if not given), before any work.

    Raises:
        InvalidRequest: a path that cannot be written, or (with ``suffix``) of another kind of file.
    """
    value = getattr(args, name)
    if value is None:
        return None
    return writable_file(value, f"--{name.replace('_', '-')}", suffix=suffix)


# --- the parser --------------------------------------------------------------------------------


def _add_executor(p: argparse.ArgumentParser, *, workers: int) -> None:
    p.add_argument("--workers", type=_positive_int, default=workers, metavar="N",
                   help=f"how many to run at once: processes here, or Ray tasks (default {workers})")
    p.add_argument("--executor", default="local", choices=("local", "ray"),
                   help="'local': processes on this machine (default); 'ray': tasks on a Ray cluster, a local one "
                        "of N CPUs started for the run unless --ray-address names one (pip install 'tossopt[ray]'); "
                        "the results are the same")
    p.add_argument("--ray-address", default=None, metavar="ADDR",
                   help="with --executor ray: an existing cluster's address ('auto' for one started here with "
                        "'ray start --head', HOST:6379, or ray://HOST:10001); every node needs tossopt installed")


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
    p.add_argument("--release-jitter-ms", type=_jitter_ms, default=0.0, metavar="MS",
                   help="plan a throw whose landing stays within 2.5 cm when the ball leaves up to this many "
                        "milliseconds early or late (an unknown gripper delay; shorter reach); default 0")


def _rate(text: str) -> float:
    value = _finite(text)
    if not 0 < value <= 100_000:
        raise argparse.ArgumentTypeError(f"must be above 0 and at most 100000 Hz, got {text}")
    return value


def _add_export(p: argparse.ArgumentParser) -> None:
    p.add_argument("--export", default=None, metavar="FILE",
                   help="also write the trajectory for a robot controller, checked safe first: .csv, .json, "
                        ".yaml (ROS 2 JointTrajectory) or .mcap (rosbag2); the robot must rest at its first point")
    p.add_argument("--export-rate", type=_rate, default=1000.0, metavar="HZ",
                   help="the controller's rate for --export [Hz] (default 1000)")


def build_parser() -> argparse.ArgumentParser:
    """The parser of every command; ``args.command`` names the one given."""
    parser = _Parser(prog="tossopt", description="Plan, simulate and play back throws of a ball by a KUKA iiwa "
                     "arm. Lengths in metres, angles in degrees.")
    from .. import __version__

    parser.add_argument("--version", action="version", version=f"tossopt {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    p = sub.add_parser("plan", help="plan a throw to a target and print it",
                       description="Plan a throw of the grasped ball to the target (x, y, z) and print it.")
    _add_request(p)
    p.add_argument("--json", action="store_true",
                   help="print the plan as JSON (SI units: angles in radians, with degree copies of the approach "
                        "angle; its 'units' entry names them)")
    _add_export(p)

    p = sub.add_parser("reach", help="how far the robot can throw, per heading and height",
                       description="How far the robot can throw, per heading and target height: the farthest "
                                   "throw 'tossopt plan' plans (each figure verified by planning it), beside the "
                                   "reach problem's optimum, a local estimate.")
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
    _add_executor(p, workers=1)

    p = sub.add_parser("prepare", help="complete a planner's reach map and atlas now (once per machine)",
                       description="Complete the reach map and the atlas of a robot's planner now and keep them in "
                                   "the cache (minutes; otherwise a planner's first request starts this in a "
                                   "background thread).")
    _add_robot(p)
    p.add_argument("--stroke", default="free", choices=("free", "seed", "both"),
                   help="'free' (default), 'seed' or 'both'")

    p = sub.add_parser("throw", help="plan a throw, simulate it in MuJoCo, optionally write an HTML playback",
                       description="Plan a throw, simulate it in MuJoCo and print where the ball lands.")
    _add_request(p)
    p.add_argument("--html", default=None, metavar="FILE",
                   help="also write a self-contained HTML playback to this file")
    _add_export(p)

    p = sub.add_parser("play", help="plan, simulate and play a throw in a local meshcat viewer",
                       description="Plan and simulate a throw, and play it in a meshcat viewer on 127.0.0.1 "
                                   "until Ctrl-C.")
    _add_request(p)
    p.add_argument("--planned", action="store_true", help="play the plan itself instead of its simulation")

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
    p.add_argument("--engine", default="mujoco", choices=("mujoco", "drake", "both"),
                   help="the simulator: 'mujoco' (default), 'drake' (the seed's throws in the seed's own Drake "
                        "cell, needs pydrake) or 'both'; on the seed grid the paper's figures are shown beside; "
                        "with --perturb, the scenarios each engine models")
    p.add_argument("--json", default=None, metavar="FILE", help="write the results as JSON to this file (SI units)")
    p.add_argument("--markdown", default=None, metavar="FILE", help="write the table as Markdown to this file")
    p.add_argument("--png", default=None, metavar="FILE",
                   help="write the XY error map (or, with --perturb, the error bars) to this PNG file")
    p.add_argument("--small", action="store_true", help="a 6-target grid (for CI and notebooks)")
    _add_executor(p, workers=2)
    p.add_argument("--perturb", default=None, metavar="KIND",
                   help="throw under perturbations: 'random' (one per target), 'none', one kind at an end of "
                        "the studied range ('delay -20 ms', 'delay +20 ms', 'mass x0.5', 'mass x2', "
                        "'offset 1 cm', 'friction 0.3', 'friction 1.0', 'sensor noise'), the gripper 10 ms off "
                        "('delay -10 ms', 'delay +10 ms') or 'all'")
    p.add_argument("--closed-loop", action="store_true",
                   help="with --perturb: also re-plan once for the target minus the observed miss, on the first "
                        "throw's arm motion, and throw again")
    p.add_argument("--perturb-seed", type=_seed, default=0, metavar="N",
                   help="seed of the random perturbations (default 0)")
    return parser
