"""A controller trajectory as a CSV table or a JSON document, every float as Python's ``repr``
(the shortest text that reads back as the same double), so a file round-trips to the last digit.

CSV: a few ``#`` comment lines (the arm, the rate, where to start, the gripper's open command
time), a header row naming each column with its joint and unit, then one row per point: time,
the joints' positions, velocities and accelerations, and ``gripper open`` (0, then 1 from the
tick nearest the open command on). ``numpy.loadtxt(path, delimiter=",", skiprows=4)`` reads it.

JSON: one object with the same facts by name (:func:`trajectory_document`).
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

import numpy as np

from .samples import ControllerTrajectory

FORMAT_NAME = "tossopt controller trajectory"
FORMAT_VERSION = 1
UNITS = {"times": "s", "positions": "rad", "velocities": "rad/s", "accelerations": "rad/s^2"}


def describe(samples: ControllerTrajectory) -> list[str]:
    """The facts a cell needs before it plays the file, one sentence a line (the files' comments)."""
    g = samples.gripper
    return [
        f"{FORMAT_NAME} of {samples.robot} ({samples.limits} limits): {samples.times.size} points at "
        f"{samples.rate_hz:g} Hz, t = 0 to {samples.duration!r} s, SI units",
        "bring the arm to the first point (q_pre) and let it rest there before playing; it ends at rest",
        f"gripper: command open at t = {g.time!r} s (release at {g.release_time!r} s, {g.delay!r} s "
        f"before it: {g.source})",
    ]


def column_names(samples: ControllerTrajectory) -> list[str]:
    """The CSV's header row: ``time [s]``, then ``<joint> position [rad]`` and so on, then the gripper."""
    names = samples.joint_names
    return ["time [s]", *(f"{j} position [rad]" for j in names), *(f"{j} velocity [rad/s]" for j in names),
            *(f"{j} acceleration [rad/s^2]" for j in names), "gripper open [0/1]"]


def write_csv(samples: ControllerTrajectory, path: Path) -> None:
    """Write ``samples`` as CSV (see the module's docstring). Raises ``OSError`` as ``open`` does."""
    rows = np.column_stack([samples.times, samples.positions, samples.velocities, samples.accelerations]).tolist()
    for row, is_open in zip(rows, samples.gripper_open.tolist()):
        row.append(int(is_open))
    with path.open("w", newline="") as file:
        file.writelines(f"# {line}\n" for line in describe(samples))
        writer = csv.writer(file, lineterminator="\n")
        writer.writerow(column_names(samples))
        writer.writerows(rows)  # csv writes a float as its repr


def trajectory_document(samples: ControllerTrajectory) -> dict[str, Any]:
    """``samples`` as JSON-ready data: the arm, joint names, units, start and end, the gripper's
    command and the (N,) times with the (N, n) positions, velocities and accelerations."""
    g = samples.gripper
    return {
        "format": FORMAT_NAME, "version": FORMAT_VERSION, "notes": describe(samples)[1:2],
        "robot": samples.robot, "limits": samples.limits, "rate_hz": samples.rate_hz,
        "joint_names": list(samples.joint_names), "units": UNITS,
        "q_pre": samples.q_pre.tolist(), "q_post": samples.q_post.tolist(),
        "gripper": {"open_command_time": g.time, "release_time": g.release_time, "delay": g.delay,
                    "delay_source": g.source},
        "times": samples.times.tolist(), "positions": samples.positions.tolist(),
        "velocities": samples.velocities.tolist(), "accelerations": samples.accelerations.tolist(),
    }


def write_json(samples: ControllerTrajectory, path: Path) -> None:
    """Write :func:`trajectory_document` as JSON (floats as their repr). Raises ``OSError`` as ``open`` does."""
    path.write_text(json.dumps(trajectory_document(samples)))
