"""A controller trajectory for ROS 2: a ``trajectory_msgs/msg/JointTrajectory`` as message YAML
and in a rosbag2 MCAP file, with the gripper's open command beside it.

**YAML** (PyYAML): the message's fields as ``ros2 topic pub`` reads them, after ``#`` comment
lines that give the gripper's open command time (the message type has no field for it)::

    ros2 topic pub --once /arm_controller/joint_trajectory trajectory_msgs/msg/JointTrajectory "$(cat throw.yaml)"

A shell argument holds at most 128 KiB on Linux, about 250 points of a 7-joint arm: a throw at
1 kHz is longer, so publish it with ``--yaml-file throw.yaml`` (ROS 2 Kilted and later), export
at a lower rate (a joint trajectory controller interpolates between points), or play the MCAP.

**MCAP** (``rosbags``, a pure-Python rosbag2 library; ``pip install 'tossopt[ros]'``): one
self-contained rosbag2 storage file with two topics, :data:`TRAJECTORY_TOPIC` (the message) and
:data:`GRIPPER_TOPIC`, a ``builtin_interfaces/msg/Duration``: when to command the gripper open,
from the trajectory's start. ``ros2 bag play throw.mcap --remap
/joint_trajectory:=/arm_controller/joint_trajectory`` replays it (``-s mcap`` on ROS 2 Humble).

Times from the start are ``time_from_start`` (``sec``, ``nanosec``), rounded to the nanosecond;
the header's stamp is zero (start on receipt); the joint names are the URDF's.
"""

from __future__ import annotations

import functools
import importlib
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InvalidRequest
from .samples import ControllerTrajectory
from .tables import describe

TRAJECTORY_TYPE = "trajectory_msgs/msg/JointTrajectory"
TRAJECTORY_TOPIC = "/joint_trajectory"
GRIPPER_TOPIC = "/joint_trajectory/gripper_open_time"
GRIPPER_TYPE = "builtin_interfaces/msg/Duration"
TYPESTORE = "ROS2_JAZZY"
"""The ``rosbags`` typestore the MCAP's message definitions come from (both message types read
the same in every ROS 2 release's typestore that ``rosbags`` ships)."""
NANOSECONDS = 1_000_000_000


def needs(module: str, what: str) -> Any:
    """Import an optional package ``module``, or say how to install it.

    Raises:
        InvalidRequest: it is not installed.
    """
    try:
        return importlib.import_module(module)
    except ImportError:
        package = {"yaml": "pyyaml"}.get(module, module.split(".")[0])
        raise InvalidRequest(f"writing {what} needs the {package} package: pip install 'tossopt[ros]' "
                             f"(or pip install {package})") from None


@functools.lru_cache(maxsize=1)
def typestore() -> Any:
    """The ``rosbags`` typestore of :data:`TYPESTORE`, made once (it compiles each type's serialiser
    on first use and keeps it)."""
    typesys = needs("rosbags.typesys", "a rosbag2 MCAP file")
    return typesys.get_typestore(getattr(typesys.Stores, TYPESTORE))


def durations(times: np.ndarray) -> list[tuple[int, int]]:
    """``(sec, nanosec)`` of each time [s], rounded to the nanosecond (``builtin_interfaces/Duration``)."""
    return [divmod(int(ns), NANOSECONDS) for ns in np.rint(np.asarray(times) * NANOSECONDS).astype(np.int64)]


def joint_trajectory(samples: ControllerTrajectory) -> dict[str, Any]:
    """The ``trajectory_msgs/msg/JointTrajectory`` message as plain data, field by field."""
    points = [{"positions": q, "velocities": dq, "accelerations": ddq, "effort": [],
               "time_from_start": {"sec": sec, "nanosec": nanosec}}
              for q, dq, ddq, (sec, nanosec) in zip(samples.positions.tolist(), samples.velocities.tolist(),
                                                    samples.accelerations.tolist(), durations(samples.times))]
    return {"header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""},
            "joint_names": list(samples.joint_names), "points": points}


def yaml_float(value: float) -> str:
    """``repr(value)`` as a YAML 1.1 float, the YAML ``ros2 topic pub`` reads with PyYAML: it needs a
    dot, so ``1e-05`` is written ``1.0e-05`` (PyYAML's own representer does the same)."""
    text = repr(value)
    return text.replace("e", ".0e", 1) if "e" in text and "." not in text else text


def yaml_points(samples: ControllerTrajectory) -> list[str]:
    """The message's ``points``, one flow-style line each: PyYAML's emitter takes ~20 µs per
    number, ten times this; the tests read the lines back with PyYAML."""
    lines = []
    for q, dq, ddq, (sec, nanosec) in zip(samples.positions.tolist(), samples.velocities.tolist(),
                                          samples.accelerations.tolist(), durations(samples.times)):
        fields = ", ".join(f"{name}: [{', '.join(map(yaml_float, values))}]"
                           for name, values in (("positions", q), ("velocities", dq), ("accelerations", ddq)))
        lines.append(f"- {{{fields}, effort: [], time_from_start: {{sec: {sec}, nanosec: {nanosec}}}}}\n")
    return lines


def write_yaml(samples: ControllerTrajectory, path: Path) -> None:
    """Write the message as YAML after the comment lines (see the module's docstring).

    Raises:
        InvalidRequest: PyYAML is not installed. OSError: as ``open`` does.
    """
    yaml = needs("yaml", "ROS 2 message YAML")
    sec, nanosec = durations(np.array([samples.gripper.time]))[0]
    comments = [*describe(samples), f"gripper open command time_from_start: {{sec: {sec}, nanosec: {nanosec}}}",
                f"message type {TRAJECTORY_TYPE}"]
    message = joint_trajectory(samples)
    head = yaml.safe_dump({key: message[key] for key in ("header", "joint_names")}, sort_keys=False,
                          default_flow_style=None, width=1 << 16)
    with path.open("w") as file:
        file.writelines([*(f"# {line}\n" for line in comments), head, "points:\n", *yaml_points(samples)])


def write_mcap(samples: ControllerTrajectory, path: Path) -> None:
    """Write the message and the gripper's command as a rosbag2 MCAP file (see the module's docstring).

    ``rosbags`` writes a bag folder; its one storage file is moved to ``path`` (replacing a file there).

    Raises:
        InvalidRequest: rosbags is not installed. OSError: the folder cannot be written.
    """
    rosbag2 = needs("rosbags.rosbag2", "a rosbag2 MCAP file")
    store = typestore()
    types = store.types
    duration, point_type = types["builtin_interfaces/msg/Duration"], types["trajectory_msgs/msg/JointTrajectoryPoint"]
    empty = np.zeros(0)
    points = [point_type(positions=q, velocities=dq, accelerations=ddq, effort=empty,
                         time_from_start=duration(sec=sec, nanosec=nanosec))
              for q, dq, ddq, (sec, nanosec) in zip(samples.positions, samples.velocities, samples.accelerations,
                                                    durations(samples.times))]
    header = types["std_msgs/msg/Header"](stamp=types["builtin_interfaces/msg/Time"](sec=0, nanosec=0), frame_id="")
    message = types[TRAJECTORY_TYPE](header=header, joint_names=list(samples.joint_names), points=points)
    sec, nanosec = durations(np.array([samples.gripper.time]))[0]
    with tempfile.TemporaryDirectory(dir=path.parent, prefix=f".{path.stem}-") as folder:
        bag = Path(folder) / path.stem
        with rosbag2.Writer(bag, version=rosbag2.Writer.VERSION_LATEST,
                            storage_plugin=rosbag2.StoragePlugin.MCAP) as writer:
            trajectory = writer.add_connection(TRAJECTORY_TOPIC, TRAJECTORY_TYPE, typestore=store)
            gripper = writer.add_connection(GRIPPER_TOPIC, GRIPPER_TYPE, typestore=store)
            writer.write(trajectory, 0, store.serialize_cdr(message, TRAJECTORY_TYPE))
            writer.write(gripper, 0, store.serialize_cdr(duration(sec=sec, nanosec=nanosec), GRIPPER_TYPE))
        os.replace(bag / f"{bag.name}.mcap", path)
