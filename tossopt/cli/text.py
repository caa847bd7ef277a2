"""What the command prints: plans and simulations in a few lines, library messages in options' words."""

from __future__ import annotations

import math
from typing import Any

from ..robot import ROBOT_NAMES

# The library's words for its Python arguments, and this command's for the same thing.
_PYTHON_TO_CLI = (
    ("plan(..., budget=None) searches without a bound", "--budget none searches without a bound"),
    ("budget=None", "--budget none"),
    ("limits='seed'", "--limits seed"),
    ("limits='datasheet'", "--limits datasheet"),
    ("stroke='seed'", "--stroke seed"),
    ("stroke='free'", "--stroke free"),
    ("executor='ray'", "--executor ray"),
    ("executor='local'", "--executor local"),
    ("a Ray address", "--ray-address"),
    ("at approach between", "at an approach between"),
    (" at between ", " between "),
    *((f"method={m!r}", f"--method {m}") for m in ("tossopt", "seed", "both")),
    *((f"robot={r!r}", f"--robot {r}") for r in ROBOT_NAMES),
)


def cli_message(message: str) -> str:
    """A library message as the command line says it: options instead of Python arguments.

    >>> cli_message("Try a closer target, or limits='seed' (not physical).")
    'Try a closer target, or --limits seed (not physical).'
    """
    for python, cli in _PYTHON_TO_CLI:
        message = message.replace(python, cli)
    return message


def number(value: float, digits: int) -> str:
    """``value`` with ``digits`` decimals, never ``-0.000`` (a rounded negative zero reads as a sign)."""
    return f"{round(value, digits) + 0.0:.{digits}f}"  # round() gives -0.0 for those; + 0.0 makes it 0.0


def vector(values: Any, digits: int) -> str:
    """``(x, y, z)`` with ``digits`` decimals each (see :func:`number`)."""
    return "(" + ", ".join(number(float(v), digits) for v in values) + ")"


def describe_plan(p: Any) -> str:
    """A plan in seven lines: target, robot, release, flight, landing (and its sensitivity to the
    release instant), peaks, trajectory and solver."""
    r = p.release
    lines = [
        f"target        {vector(p.target, 3)} m, {math.hypot(p.target[0], p.target[1]):.2f} m from the base",
        f"robot         {p.robot.name}, {p.robot.limits.name} limits, {p.stroke} stroke",
        f"release       at t = {r.time:.3f} s, {vector(r.position, 3)} m, {r.speed:.2f} m/s; "
        f"{r.fraction:.0%} of the way along the stroke",
        f"flight        {p.flight_time:.3f} s, approach {number(math.degrees(p.approach_angle), 2)} deg",
        f"landing       {vector(p.landing, 4)} m, error {p.checks.landing_error * 1e3:.3f} mm; moves "
        f"{p.checks.release_sensitivity:.2f} mm per ms the ball leaves early or late"
        + (f" (at most {p.checks.jitter_shift * 1e3:.1f} mm over ±{p.checks.release_jitter * 1e3:.0f} ms)"
           if p.checks.release_jitter > 0 else ""),
        f"peak speed    {p.checks.max_speed_ratio * 100:.0f}% of the joint limit, peak torque "
        f"{p.checks.max_torque_ratio * 100:.0f}% of the effort limit",
        f"trajectory    {p.trajectory.duration:.3f} s; planned in {p.solver.total_time * 1e3:.1f} ms "
        f"({p.solver.iterations} iterations, {p.solver.status}, {p.solver.starts_tried} start(s))",
    ]
    return "\n".join(lines)


def describe_simulation(result: Any) -> str:
    """A simulated throw in one line: where it landed and its errors, or that it did not land."""
    if not result.landed:
        return f"simulated     no landing: the ball {'left the gripper but ' if result.released else ''}never " \
               f"came down through the target's height"
    return (f"simulated     landing {vector(result.landing, 4)} m, XY error {result.xy_error * 100:.2f} cm, "
            f"angle error {number(math.degrees(result.angle_error), 2)} deg")


JSON_UNITS = {
    "target": "m", "landing": "m", "approach_angle": "rad", "approach_angle_request": "rad (low, high)",
    "approach_angle_deg": "deg", "approach_angle_request_deg": "deg (low, high)", "flight_time": "s",
    "duration": "s", "q_pre": "rad", "q_post": "rad", "release.q": "rad", "release.dq": "rad/s",
    "release.position": "m", "release.velocity": "m/s", "release.time": "s", "release.fraction": "-",
    "release.throw_time": "s", "checks.landing": "m", "checks.approach_angle": "rad", "checks.landing_error": "m",
    "checks.angle_error": "rad", "checks.*_ratio": "share of the limit", "checks.*_clearance": "m",
    "solver.solve_time": "s", "solver.total_time": "s",
}
"""The units of ``tossopt plan --json``'s entries (its ``units`` entry)."""


def plan_json(p: Any) -> dict[str, Any]:
    """The plan's own dictionary (SI units: radians), with the angles in degrees beside and the units named."""
    data = p.to_dict()
    data["approach_angle_deg"] = math.degrees(float(data["approach_angle"]))
    data["approach_angle_request_deg"] = [math.degrees(float(a)) for a in data["approach_angle_request"]]
    data["units"] = dict(JSON_UNITS)
    return data
