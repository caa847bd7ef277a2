"""Robot: a Pinocchio model of an arm with its gripper, its limits and its object frame."""

from __future__ import annotations

import functools
import json
import threading
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from .arrays import readonly as _readonly
from .errors import InvalidRequest, UnknownRobot

ROBOT_NAMES = ("iiwa7", "iiwa14")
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
    """The thrown object: a sphere of ``radius`` [m] and ``mass`` [kg]."""

    radius: float = 0.04
    mass: float = 0.028


@dataclass(frozen=True, eq=False)
class Robot:
    """An arm with its gripper, ready for planning.

    Attributes:
        name: the robot's name (``"iiwa7"``, ``"iiwa14"``).
        model: the ``pinocchio.Model`` (``nq`` joints) used for planning: the arm with its fingers
            locked closed on the ball, the ball's mass added at the object frame.
        full_model: the model with the two finger joints (for playback and simulation).
        object_frame: name of the frame at the grasped ball's centre.
        limits: the arm's joint limits, one value per joint of ``model``.
        ball: the thrown object.
        urdf_path: the URDF the models were built from.
        gripper: gripper facts from ``limits.json`` (finger joint names, force, speed).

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
    gripper: dict[str, Any] = field(default_factory=dict)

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


def _check_name(value: str, allowed: tuple[str, ...], what: str) -> None:
    if not isinstance(value, str) or value not in allowed:
        raise UnknownRobot(
            f"unknown {what} {value!r}: choose one of {', '.join(repr(a) for a in allowed)}"
        )


_LOADING = threading.Lock()


def load_robot(name: str = "iiwa7", limits: str = "datasheet") -> Robot:
    """Load an iiwa with its WSG 50-like gripper (once per name and limits profile: every call,
    from any thread, gets the same :class:`Robot`).

    Args:
        name: ``"iiwa7"`` (KUKA LBR iiwa 7 R800, the seed's arm) or ``"iiwa14"``.
        limits: ``"datasheet"`` (real limits) or ``"seed"`` (relaxed, not physical).

    Raises:
        UnknownRobot: for any other name.
    """
    with _LOADING:
        return _load_robot(name, limits)


@functools.lru_cache(maxsize=8)
def _load_robot(name: str, limits: str) -> Robot:
    _check_name(name, ROBOT_NAMES, "robot")
    _check_name(limits, LIMIT_PROFILES, "limits profile")
    facts = _facts()
    entry = facts["robots"][name]
    urdf = robots_dir() / entry["urdf"]
    full = pin.buildModelFromUrdf(str(urdf))
    ball = Ball(**facts["ball"])
    gripper = facts["gripper"]
    finger_ids = [full.getJointId(j) for j in gripper["finger_joints"]]
    closed = pin.neutral(full)
    for jid in finger_ids:
        closed[full.joints[jid].idx_q] = ball.radius
    model = pin.buildReducedModel(full, finger_ids, closed)
    frame = model.frames[model.getFrameId(entry["object_frame"])]
    # The ball rides on the last link until release: add its inertia at the object frame.
    model.appendBodyToJoint(
        frame.parentJoint,
        pin.Inertia.FromSphere(ball.mass, ball.radius),
        frame.placement,
    )
    return Robot(
        name=name,
        model=model,
        full_model=full,
        object_frame=entry["object_frame"],
        limits=Limits.load(name, limits),
        ball=ball,
        urdf_path=urdf,
        gripper=dict(gripper),
    )
