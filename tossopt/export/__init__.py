"""A plan for a real robot: sampled at the controller's rate, checked, and written for it.

``plan.export(path, rate_hz=1000)`` (or :func:`export`) writes by the path's suffix:

- ``.csv``: a header naming each joint and unit, one row per point, a gripper column
  (:mod:`tossopt.export.tables`);
- ``.json``: the same by name;
- ``.yaml`` / ``.yml``: a ROS 2 ``trajectory_msgs/msg/JointTrajectory`` as ``ros2 topic pub``
  reads it, the gripper's command in its comments (:mod:`tossopt.export.ros`);
- ``.mcap``: a rosbag2 MCAP file with that message and the gripper's command on a topic beside it.

Every file holds the same numbers: the plan's trajectory sampled every ``1/rate_hz`` seconds
(:func:`controller_trajectory`), from rest at ``q_pre`` to rest at ``q_post``, with the instant
to command the gripper open. Before anything is written the samples are checked for a real cell
(:func:`check_safe`): at rest at both ends, every joint limit kept at the export rate.
**Bring the robot to q_pre, at rest, before playing a file**: the first point is there.

The YAML needs PyYAML and the MCAP needs ``rosbags``: ``pip install 'tossopt[ros]'``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..errors import InvalidRequest
from .gripper import OpenCommand, open_command
from .safety import check_safe, physical_limits, safety_violations
from .samples import DEFAULT_RATE_HZ, ControllerTrajectory, controller_trajectory

FORMATS = {".csv": "CSV table", ".json": "JSON document", ".yaml": "ROS 2 message YAML",
           ".yml": "ROS 2 message YAML", ".mcap": "rosbag2 MCAP file"}
"""The suffixes :func:`export` writes, and what each is."""

__all__ = [
    "DEFAULT_RATE_HZ",
    "FORMATS",
    "ControllerTrajectory",
    "OpenCommand",
    "check_safe",
    "controller_trajectory",
    "export",
    "export_format",
    "open_command",
    "physical_limits",
    "safety_violations",
    "write_samples",
]


def export_format(path: str | Path) -> str:
    """The suffix of ``path`` that says its format (lower case), checked before any work.

    Raises:
        InvalidRequest: a path with none of the :data:`FORMATS`' suffixes.
    """
    suffix = Path(path).suffix.lower()
    if suffix not in FORMATS:
        raise InvalidRequest(f"cannot export to {str(path)!r}: the file name must end in one of "
                             f"{', '.join(FORMATS)} (e.g. throw.csv)")
    return suffix


def write_samples(samples: ControllerTrajectory, path: str | Path) -> None:
    """Write checked ``samples`` to ``path`` in the format its suffix names (:data:`FORMATS`).

    Raises:
        InvalidRequest: an unknown suffix, a package missing for the format, or a path that
            cannot be written.
    """
    from . import ros, tables

    suffix = export_format(path)
    writers = {".csv": tables.write_csv, ".json": tables.write_json, ".yaml": ros.write_yaml,
               ".yml": ros.write_yaml, ".mcap": ros.write_mcap}
    try:
        writers[suffix](samples, Path(path))
    except OSError as exc:
        raise InvalidRequest(f"cannot write the trajectory to {str(path)!r}: {exc.strerror or exc}") from None


def export(plan: Any, path: str | Path, *, rate_hz: float = DEFAULT_RATE_HZ,
           opening_delay: float | None = None) -> ControllerTrajectory:
    """Sample ``plan`` at ``rate_hz``, check it is safe for a real arm, and write it to ``path``.

    Args:
        plan: a :class:`tossopt.Plan`.
        path: the file to write; its suffix chooses the format (:data:`FORMATS`). An existing
            file is replaced.
        rate_hz: the controller's rate [Hz]: 1000 for the iiwa's FRI and libfranka, 500 for UR's RTDE.
        opening_delay: how long before the planned release to command the gripper open [s],
            e.g. measured on the real gripper; default: the simulated gripper's, the command
            :func:`tossopt.simulate` gives (:func:`open_command`).

    Returns:
        The :class:`ControllerTrajectory` written.

    Raises:
        InvalidRequest: an unknown suffix, a rate outside ``(0, 100000]`` Hz, a delay that puts
            the command outside the motion, a missing package (``pip install 'tossopt[ros]'``)
            or a path that cannot be written.
        UnsafeTrajectory: the samples break a safety condition (:func:`check_safe`); nothing is written.
    """
    export_format(path)
    samples = controller_trajectory(plan, rate_hz, opening_delay=opening_delay)
    check_safe(samples, plan.robot)
    write_samples(samples, path)
    return samples
