"""Robot description files: finding them, resolving their packages, adding a grasp frame or a gripper.

A URDF from elsewhere names its meshes ``package://<package>/…`` and has no frame at the centre
of a grasped ball; some arms have no fingers at all. :func:`compose_urdf` turns such a file into
one every part of tossopt reads the same way (Pinocchio, coal, MuJoCo, meshcat): mesh paths made
absolute, the ball frame added as a fixed link, and where asked the project's WSG 50-like
gripper (from ``robots/iiwa7.urdf``) mounted on a link. The result is written once, keyed by a
hash of its text, in tossopt's cache folder.

example-robot-data (6.0) ships data only: its files are found through the installed
distribution's file list (:func:`example_robot_data_dir`), never at a fixed path.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import math
import os
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from .errors import RobotFilesMissing

EXAMPLE_ROBOT_DATA = "example-robot-data"
"""The distribution (and ``package://`` name) of the example-robot-data robots."""
MOUNTED_GRIPPER_ROOT = "wsg_body"
"""The root link of the project's WSG 50-like gripper in ``robots/iiwa7.urdf``."""


@dataclass(frozen=True)
class Placement:
    """A fixed placement of a child frame on a ``parent`` link: ``xyz`` [m] and ``rpy`` [rad]."""

    parent: str
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def origin(self) -> ET.Element:
        return ET.Element("origin", xyz=" ".join(repr(float(v)) for v in self.xyz),
                          rpy=" ".join(repr(float(v)) for v in self.rpy))


def example_robot_data_dir() -> Path:
    """The ``share`` folder holding ``example-robot-data/robots/…`` (the ``package://`` root).

    Raises:
        RobotFilesMissing: the distribution is not installed, or its robot files are not there.
    """
    try:
        dist = importlib.metadata.distribution(EXAMPLE_ROBOT_DATA)
    except importlib.metadata.PackageNotFoundError:
        raise RobotFilesMissing(f"the robot files come from the Python package {EXAMPLE_ROBOT_DATA!r}, which is not "
                                f"installed: pip install {EXAMPLE_ROBOT_DATA}") from None
    marker = f"share/{EXAMPLE_ROBOT_DATA}/robots/"
    for file in dist.files or ():
        text = file.as_posix()
        if marker in text:
            share = Path(str(dist.locate_file(text[: text.index(marker) + len("share")])))
            if (share / EXAMPLE_ROBOT_DATA / "robots").is_dir():
                return share
    raise RobotFilesMissing(f"{EXAMPLE_ROBOT_DATA} {dist.version} is installed but lists no files under "
                            f"{marker}: reinstall it (pip install --force-reinstall {EXAMPLE_ROBOT_DATA})")


def example_robot_file(relative: str) -> Path:
    """A file of example-robot-data by its path inside the package (``robots/panda_description/…``).

    Raises:
        RobotFilesMissing: the package or that file is missing.
    """
    path = example_robot_data_dir() / EXAMPLE_ROBOT_DATA / relative
    if not path.is_file():
        raise RobotFilesMissing(f"{EXAMPLE_ROBOT_DATA} has no file {relative} (looked in {path.parent}); "
                                f"a newer or older release may have moved it")
    return path


def resolve_mesh(filename: str, base: Path, package_dirs: Sequence[Path]) -> Path:
    """The absolute path of a URDF mesh reference (``package://pkg/…``, relative or absolute).

    Raises:
        RobotFilesMissing: no package directory holds it, or the file is not there.
    """
    if filename.startswith("package://"):
        rest = filename[len("package://"):]
        for folder in package_dirs:
            candidate = Path(folder) / rest
            if candidate.is_file():
                return candidate.resolve()
        raise RobotFilesMissing(f"mesh {filename} not found in the package directories "
                                f"{', '.join(str(d) for d in package_dirs) or '(none given)'}: pass "
                                f"package_dirs=[the folder that holds {rest.split('/')[0]}/]")
    path = Path(filename.removeprefix("file://"))
    path = path if path.is_absolute() else base / path
    if not path.is_file():
        raise RobotFilesMissing(f"mesh {filename} not found (looked for {path})")
    return path.resolve()


def _gripper_elements(source: Path, root: str) -> list[ET.Element]:
    """The links and joints of the subtree of ``root`` in the URDF ``source`` (its mount joint excluded)."""
    tree = ET.parse(source).getroot()
    joints = tree.findall("joint")
    keep, frontier = {root}, [root]
    while frontier:
        parent = frontier.pop()
        for joint in joints:
            parent_el, child_el = joint.find("parent"), joint.find("child")
            if parent_el is not None and child_el is not None and parent_el.get("link") == parent:
                keep.add(str(child_el.get("link")))
                frontier.append(str(child_el.get("link")))
    out = [link for link in tree.findall("link") if link.get("name") in keep]
    out += [j for j in joints if (p := j.find("parent")) is not None and p.get("link") in keep]
    materials = tree.findall("material")
    return materials + out


def compose_urdf(source: Path, *, name: str, package_dirs: Sequence[Path] = (), object_frame: str = "ball_center",
                 object_placement: Placement | None = None, gripper_mount: Placement | None = None,
                 gripper_source: Path | None = None) -> Path:
    """Write the URDF every part of tossopt reads, from ``source``, and return its path.

    Args:
        source: the arm's URDF.
        name: a readable stem for the written file.
        package_dirs: folders in which ``package://<pkg>/…`` references are looked up.
        object_frame: the name of the ball frame to add (with ``object_placement``).
        object_placement: where the ball frame sits; ``None`` when ``source`` (or the mounted
            gripper) already has the frame.
        gripper_mount: mount the project's WSG 50-like gripper here (from ``gripper_source``).
        gripper_source: the URDF holding that gripper (its subtree rooted at
            :data:`MOUNTED_GRIPPER_ROOT`, with its own ``ball_center``).

    Raises:
        RobotFilesMissing: a file or mesh is missing.
    """
    source = Path(source)
    if not source.is_file():
        raise RobotFilesMissing(f"no URDF at {source}")
    robot = ET.parse(source).getroot()
    for mesh in robot.iter("mesh"):
        mesh.set("filename", str(resolve_mesh(str(mesh.get("filename")), source.parent, package_dirs)))
    if gripper_mount is not None:
        if gripper_source is None:
            raise ValueError("gripper_mount needs gripper_source")
        robot.extend(_gripper_elements(gripper_source, MOUNTED_GRIPPER_ROOT))
        joint = ET.SubElement(robot, "joint", name=f"{MOUNTED_GRIPPER_ROOT}_mount", type="fixed")
        ET.SubElement(joint, "parent", link=gripper_mount.parent)
        ET.SubElement(joint, "child", link=MOUNTED_GRIPPER_ROOT)
        joint.append(gripper_mount.origin())
    if object_placement is not None:
        ET.SubElement(robot, "link", name=object_frame)
        joint = ET.SubElement(robot, "joint", name=f"{object_frame}_joint", type="fixed")
        ET.SubElement(joint, "parent", link=object_placement.parent)
        ET.SubElement(joint, "child", link=object_frame)
        joint.append(object_placement.origin())
    ET.indent(robot)
    text = ET.tostring(robot, encoding="unicode")
    return _cached(text, name)


def _cached(text: str, name: str) -> Path:
    """``text`` written once under tossopt's cache (or the temp folder if that is not writable)."""
    from .codegen import cache_dir  # (CasADi loads with it: not at import)

    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    for folder in (cache_dir() / "robots", Path(tempfile.gettempdir()) / "tossopt-robots"):
        path = folder / f"{name}-{digest}.urdf"
        try:
            if path.is_file() and path.read_text() == text:
                return path
            folder.mkdir(parents=True, exist_ok=True)
            fd, scratch = tempfile.mkstemp(dir=folder, suffix=".urdf.part")
            with os.fdopen(fd, "w") as handle:
                handle.write(text)
            os.replace(scratch, path)  # atomic: a reader never sees half a file
            return path
        except OSError:
            continue
    raise RobotFilesMissing(f"cannot write the composed URDF of {name}: neither {cache_dir()} nor the temporary "
                            f"folder is writable (set TOSSOPT_CACHE to a writable folder)")


def rpy_of_axes(closing: Sequence[float], approach: Sequence[float]) -> tuple[float, float, float]:
    """Roll, pitch, yaw [rad] of the ball frame whose x is ``closing`` and y ``approach`` (unit,
    orthogonal, in the parent link's axes): the URDF ``rpy`` of the grasp convention."""
    import numpy as np
    import pinocchio as pin

    x, y = np.asarray(closing, float), np.asarray(approach, float)
    if abs(float(x @ y)) > 1e-9 or not math.isclose(float(np.linalg.norm(x)), 1.0) or not math.isclose(
            float(np.linalg.norm(y)), 1.0):
        raise ValueError("closing and approach must be orthogonal unit vectors")
    rpy = pin.rpy.matrixToRpy(np.column_stack([x, y, np.cross(x, y)]))
    return float(rpy[0]), float(rpy[1]), float(rpy[2])
