"""Robot: a Pinocchio model of an arm with its gripper, its limits and its object frame."""

from __future__ import annotations

import functools
import json
import math
import threading
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from .arrays import readonly as _readonly
from .description import (
    Placement,
    compose_urdf,
    example_robot_data_dir,
    example_robot_file,
    rpy_of_axes,
)
from .errors import InvalidRequest, RobotFilesMissing, UnknownRobot
from .gripper import Gripper

ROBOT_NAMES = ("iiwa7", "iiwa14", "panda", "ur5", "xarm7")
"""The shipped robots: two hand-written iiwa models, and three arms of example-robot-data."""
LIMIT_PROFILES = ("datasheet", "seed")


def robots_dir() -> Path:
    """The folder holding the URDF files and ``limits.json``.

    Installed, it is ``tossopt/robots`` (the wheel maps the top-level ``robots/`` there); in a
    source checkout it is ``robots/`` beside the package.
    """
    here = Path(__file__).resolve().parent
    for candidate in (here / "robots", here.parent / "robots"):
        if (candidate / "limits.json").is_file():
            return candidate
    raise FileNotFoundError(f"tossopt's robot files are missing: no limits.json in {here / 'robots'}")


@functools.lru_cache(maxsize=1)
def _facts() -> dict[str, Any]:
    return json.loads((robots_dir() / "limits.json").read_text())


@dataclass(frozen=True)
class Limits:
    """Per-joint limits of the arm (one value per joint in each, SI units; any number of joints).

    Attributes:
        position_lower, position_upper: joint range [rad].
        velocity: speed limit [rad/s]. acceleration: [rad/s^2]. jerk: [rad/s^3].
        effort: torque limit [N*m].
        name: the profile's name (``"datasheet"`` or ``"seed"``); note: its source.

    Raises:
        InvalidRequest: if an array is not one finite number per joint, the arrays differ in
            length, a lower position is not below its upper one, or a rate or effort is not positive.
    """

    position_lower: np.ndarray
    position_upper: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray
    effort: np.ndarray
    name: str = "datasheet"
    note: str = ""

    def __post_init__(self) -> None:
        keys = ("position_lower", "position_upper", "velocity", "acceleration", "jerk", "effort")
        for key in keys:
            value = _readonly(getattr(self, key))
            if value.ndim != 1 or value.size == 0 or not np.all(np.isfinite(value)):
                raise InvalidRequest(f"limit {key} must be one finite number per joint, got {value}")
            object.__setattr__(self, key, value)
        sizes = {key: getattr(self, key).size for key in keys}
        if len(set(sizes.values())) > 1:
            raise InvalidRequest("every limit needs one value per joint, got "
                                 + ", ".join(f"{n} for {key}" for key, n in sizes.items()))
        if np.any(self.position_lower >= self.position_upper):
            joints = ", ".join(f"A{j + 1}" for j in np.flatnonzero(self.position_lower >= self.position_upper))
            raise InvalidRequest(f"position_lower must lie below position_upper (not at {joints})")
        for key in ("velocity", "acceleration", "jerk", "effort"):
            if np.any(getattr(self, key) <= 0):
                raise InvalidRequest(f"limit {key} must be positive, got {getattr(self, key)}")

    @property
    def n_joints(self) -> int:
        """The number of joints the limits are for."""
        return int(self.velocity.size)

    @classmethod
    def load(cls, robot: str, profile: str) -> Limits:
        """Read a profile from ``robots/limits.json``."""
        data = _facts()["robots"][robot]["limits"][profile]
        return cls(
            position_lower=data["position_lower"],
            position_upper=data["position_upper"],
            velocity=data["velocity"],
            acceleration=data["acceleration"],
            jerk=data["jerk"],
            effort=data["effort"],
            name=profile,
            note=data.get("note", ""),
        )


@dataclass(frozen=True)
class Ball:
    """The thrown object: a sphere of ``radius`` [m] and ``mass`` [kg].

    Raises:
        InvalidRequest: if either is not a positive finite number.
    """

    radius: float = 0.04
    mass: float = 0.028

    def __post_init__(self) -> None:
        for key, unit in (("radius", "[m]"), ("mass", "[kg]")):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
                raise InvalidRequest(f"ball {key} must be a positive number {unit}, got {value!r}")
            object.__setattr__(self, key, float(value))


@dataclass(frozen=True, eq=False)
class Robot:
    """An arm with its gripper, ready for planning.

    Attributes:
        name: the robot's name (``"iiwa7"``, ``"panda"``, or a user's).
        model: the ``pinocchio.Model`` (``nq`` joints) used for planning: the arm with its fingers
            locked closed on the ball, the ball's mass added at the object frame.
        full_model: the model with the two finger joints (for playback and simulation).
        object_frame: name of the frame at the grasped ball's centre (axes: see :mod:`tossopt.gripper`).
        limits: the arm's joint limits, one value per joint of ``model``.
        ball: the thrown object.
        urdf_path: the URDF the models were built from (mesh paths absolute).
        gripper: the gripper's facts (a :class:`~tossopt.gripper.Gripper`).
        srdf_path: the arm's SRDF, whose disabled pairs the self-collision check skips, or ``None``.

    Raises:
        InvalidRequest: if the limits are not for ``model``'s ``nq`` joints.
    """

    name: str
    model: pin.Model
    full_model: pin.Model
    object_frame: str
    limits: Limits
    ball: Ball
    urdf_path: Path
    gripper: Gripper
    srdf_path: Path | None = None

    def __repr__(self) -> str:
        return (f"Robot({self.name}, {self.nq} joints, {self.limits.name} limits, ball {self.ball.radius * 100:.0f} cm "
                f"{self.ball.mass * 1e3:.0f} g)")

    @functools.cached_property
    def object_frame_id(self) -> int:
        """Index of :attr:`object_frame` in :attr:`model` (looked up once: the lookup compares names)."""
        return int(self.model.getFrameId(self.object_frame))

    @property
    def nq(self) -> int:
        return int(self.model.nq)

    def __post_init__(self) -> None:
        if self.limits.n_joints != self.model.nq:
            raise InvalidRequest(
                f"limits {self.limits.name!r} give {self.limits.n_joints} values per joint, but robot "
                f"{self.name!r} has {self.model.nq} joints: give one value per joint of the model")
        object.__setattr__(self, "_workspaces", threading.local())

    @property
    def _data(self) -> pin.Data:
        """This thread's Pinocchio workspace for :attr:`model`, made once per thread (making one
        costs more than a forward-kinematics pass); the methods below fill it and copy out what
        they return, so many threads may call them at once."""
        workspaces = self.__dict__["_workspaces"]
        data = getattr(workspaces, "data", None)
        if data is None:
            data = workspaces.data = self.model.createData()
        return data

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state.pop("_workspaces", None)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self.__post_init__()

    def object_placement(self, q: np.ndarray) -> pin.SE3:
        """World placement of the object frame at configuration ``q`` (nq,) [rad]."""
        data = self._data
        pin.forwardKinematics(self.model, data, np.asarray(q, dtype=float))
        return pin.updateFramePlacement(self.model, data, self.object_frame_id).copy()

    def object_state(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Ball-centre position [m] and velocity [m/s] in the world frame, numerically."""
        data, frame = self._data, self.object_frame_id
        pin.forwardKinematics(self.model, data, np.asarray(q, dtype=float), np.asarray(dq, dtype=float))
        position = pin.updateFramePlacement(self.model, data, frame).translation.copy()
        velocity = pin.getFrameVelocity(self.model, data, frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        return position, velocity.linear.copy()

    def torques(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """Inverse-dynamics joint torques [N*m] (Pinocchio RNEA), rows of samples allowed."""
        data = self._data
        q, dq, ddq = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (q, dq, ddq))
        out = np.empty_like(q)
        for k in range(q.shape[0]):
            out[k] = pin.rnea(self.model, data, q[k], dq[k], ddq[k])
        return out


    def finger_joint_ids(self) -> list[int]:
        """The finger joints' ids in :attr:`full_model`."""
        return [int(self.full_model.getJointId(j)) for j in self.gripper.finger_joints]

    def grip_configuration(self) -> np.ndarray:
        """A configuration of :attr:`full_model` with the fingers closed on the ball (the arm at
        its neutral values): the one the planning model locks the fingers at."""
        q = pin.neutral(self.full_model)
        for jid in self.finger_joint_ids():
            q[self.full_model.joints[jid].idx_q] = self.ball.radius
        return q

    @classmethod
    def from_urdf(cls, urdf: str | Path, *, limits: Limits | Mapping[str, Any], gripper: Gripper | Mapping[str, Any],
                  object_frame: str = "ball_center", ball: Ball | None = None, name: str | None = None,
                  package_dirs: Sequence[str | Path] = (), srdf: str | Path | None = None,
                  object_placement: Placement | None = None) -> Robot:
        """A robot from any URDF of an arm with a two-finger gripper.

        Args:
            urdf: the URDF file; its meshes may be ``package://…`` (found in ``package_dirs``),
                relative or absolute.
            limits: the arm's :class:`Limits` (or a mapping of their fields): URDFs carry no
                acceleration or jerk limits, and often placeholder speeds.
            gripper: the gripper's facts (:class:`~tossopt.gripper.Gripper`, or a mapping of its fields).
            object_frame: the frame at the grasped ball's centre (x: closing axis, y: out of the palm).
            ball: the thrown ball; default :class:`Ball()` (8 cm, 28 g).
            name: the robot's name; default the URDF's file stem.
            package_dirs: folders holding the packages ``package://`` names.
            srdf: an SRDF whose ``disable_collisions`` pairs the self-collision check skips.
            object_placement: add ``object_frame`` at this placement (when the URDF lacks it).

        Raises:
            RobotFilesMissing: a file or mesh is missing.
            InvalidRequest: no such frame or finger joint, limits not one per arm joint.
        """
        name = name or Path(urdf).stem
        dirs = [Path(d) for d in package_dirs]
        path = compose_urdf(Path(urdf), name=name, package_dirs=dirs, object_frame=object_frame,
                                        object_placement=object_placement)
        if not isinstance(limits, Limits):
            limits = Limits(**{k: v for k, v in dict(limits).items() if k in Limits.__dataclass_fields__})
        if not isinstance(gripper, Gripper):
            gripper = Gripper.from_facts(gripper)
        return _build(name, path, limits, gripper, ball or Ball(), object_frame,
                      Path(srdf) if srdf is not None else None)


def _build(name: str, urdf: Path, limits: Limits, gripper: Gripper, ball: Ball, object_frame: str,
           srdf: Path | None) -> Robot:
    full = pin.buildModelFromUrdf(str(urdf))
    if not full.existFrame(object_frame):
        raise InvalidRequest(f"{name}: the URDF has no frame {object_frame!r}; add a fixed link at the grasped ball's "
                             "centre, or pass object_placement=")
    for joint in gripper.finger_joints:
        if not full.existJointName(joint):
            raise InvalidRequest(f"{name}: the URDF has no finger joint {joint!r} (its joints: "
                                 f"{', '.join(list(full.names)[1:])})")
    if srdf is not None and not srdf.is_file():
        raise RobotFilesMissing(f"{name}: no SRDF at {srdf}")
    finger_ids = [full.getJointId(j) for j in gripper.finger_joints]
    closed = pin.neutral(full)
    for jid in finger_ids:
        closed[full.joints[jid].idx_q] = ball.radius
    model = pin.buildReducedModel(full, finger_ids, closed)
    frame = model.frames[model.getFrameId(object_frame)]
    # The ball rides on the last link until release: add its inertia at the object frame.
    model.appendBodyToJoint(frame.parentJoint, pin.Inertia.FromSphere(ball.mass, ball.radius), frame.placement)
    return Robot(name=name, model=model, full_model=full, object_frame=object_frame, limits=limits, ball=ball,
                 urdf_path=urdf, gripper=gripper, srdf_path=srdf)


def _check_name(value: str, allowed: tuple[str, ...], what: str) -> None:
    if not isinstance(value, str) or value not in allowed:
        raise UnknownRobot(
            f"unknown {what} {value!r}: choose one of {', '.join(repr(a) for a in allowed)}"
        )


_LOADING = threading.Lock()


def load_robot(name: str = "iiwa7", limits: str = "datasheet") -> Robot:
    """Load a shipped robot (once per name and limits profile: every call, from any thread, gets
    the same :class:`Robot`).

    Args:
        name: ``"iiwa7"`` (KUKA LBR iiwa 7 R800, the seed's arm), ``"iiwa14"``, or an arm of
            example-robot-data: ``"panda"`` (Franka Emika Panda and its hand), ``"ur5"`` and
            ``"xarm7"`` (with the project's WSG 50-like gripper mounted).
        limits: ``"datasheet"`` (real limits) or ``"seed"`` (relaxed, not physical).

    Raises:
        UnknownRobot: for any other name.
        RobotFilesMissing: an example-robot-data arm whose package or files are not installed.
    """
    with _LOADING:
        return _load_robot(name, limits)


def _placement(facts: Mapping[str, Any]) -> Placement:
    rpy = tuple(facts["rpy"]) if "rpy" in facts else rpy_of_axes(facts["closing"], facts["approach"])
    return Placement(str(facts["parent"]), tuple(facts.get("xyz", (0.0, 0.0, 0.0))), rpy)  # type: ignore[arg-type]


@functools.lru_cache(maxsize=16)
def _load_robot(name: str, limits: str) -> Robot:
    _check_name(name, ROBOT_NAMES, "robot")
    _check_name(limits, LIMIT_PROFILES, "limits profile")
    facts = _facts()
    entry = facts["robots"][name]
    gripper = Gripper.from_facts(facts["grippers"][entry["gripper"]])
    ball = Ball(**{k: v for k, v in entry.get("ball", facts["ball"]).items() if k in ("radius", "mass")})
    source = entry.get("source")
    srdf = None
    if source is None:
        urdf = robots_dir() / entry["urdf"]
    else:
        share = example_robot_data_dir()
        mount = entry.get("gripper_mount")
        urdf = compose_urdf(
            example_robot_file(source["urdf"]), name=name, package_dirs=[share],
            object_frame=entry["object_frame"],
            object_placement=_placement(entry["object_placement"]) if "object_placement" in entry else None,
            gripper_mount=_placement(mount) if mount else None,
            gripper_source=robots_dir() / "iiwa7.urdf")
        srdf = example_robot_file(source["srdf"]) if "srdf" in source else None
    return _build(name, urdf, Limits.load(name, limits), gripper, ball, entry["object_frame"], srdf)
