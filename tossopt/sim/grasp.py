"""How the grasp frame moves at the release instant, and the load that puts on the ball.

The release rig (:mod:`tossopt.sim.rig`) applies this motion's inertial forces to the ball and
the fingers; the compensated release controller's delay is measured under it.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from ..ballistics import GRAVITY
from ..errors import InvalidRequest
from ..robot import Robot


def vector_text(values: np.ndarray) -> str:
    """``(x, y, z)`` to two decimals, never ``-0.00`` (a rounded negative zero reads as a sign)."""
    return "(" + ", ".join(f"{round(float(v), 2) + 0.0:.2f}" for v in values) + ")"


@dataclass(frozen=True)
class GraspMotion:
    """How the grasp frame moves at the release instant, in its own axes (x finger normal, y out of the palm).

    Seen from the grasp frame, a body at ``r`` moving at ``u`` relative to it accelerates at
    ``load − α × r − ω × (ω × r) − 2 ω × u`` plus what the contacts do: the release rig applies
    exactly that to the ball and the fingers.

    Attributes:
        load: (3,) gravity less the frame origin's acceleration [m/s²]: the ball's acceleration
            relative to the gripper just after a sharp release.
        angular_velocity: (3,) ω [rad/s]. angular_acceleration: (3,) α [rad/s²].
    """

    load: np.ndarray
    angular_velocity: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3))
    angular_acceleration: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3))

    def __post_init__(self) -> None:
        for name in ("load", "angular_velocity", "angular_acceleration"):
            value = getattr(self, name)
            try:
                array = np.array(value, dtype=float).reshape(3)
            except (TypeError, ValueError) as exc:
                raise InvalidRequest(f"GraspMotion {name} must be 3 numbers, got {value!r}") from exc
            if not np.all(np.isfinite(array)):
                raise InvalidRequest(f"GraspMotion {name} must be finite, got {array.tolist()}")
            array.setflags(write=False)
            object.__setattr__(self, name, array)

    def __repr__(self) -> str:
        return (f"GraspMotion(load={vector_text(self.load)} m/s², "
                f"angular_velocity={vector_text(self.angular_velocity)} rad/s, "
                f"angular_acceleration={vector_text(self.angular_acceleration)} rad/s²)")

    def relative_acceleration(self, r: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Acceleration [m/s²] relative to the frame of a free point at ``r`` [m] moving at ``u`` [m/s]."""
        w, a = self.angular_velocity, self.angular_acceleration
        return np.asarray(self.load - np.cross(a, r) - np.cross(w, np.cross(w, r)) - 2.0 * np.cross(w, u))

    def key(self) -> tuple[float, ...]:
        """Rounded values (0.01 in SI units), for caching."""
        values = np.concatenate([self.load, self.angular_velocity, self.angular_acceleration])
        return tuple(float(v) for v in np.round(values, 2))


def _joints(value: Any, name: str, n: int) -> np.ndarray:
    try:
        array = np.asarray(value, dtype=float).reshape(n)
    except (TypeError, ValueError) as exc:
        raise InvalidRequest(f"{name} must be {n} joint values, got {value!r}") from exc
    if not np.all(np.isfinite(array)):
        raise InvalidRequest(f"{name} must be finite, got {array.tolist()}")
    return array


def grasp_motion(robot: Robot, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> GraspMotion:
    """How the grasp frame moves at the joint state ``q``, ``dq``, ``ddq`` (nq,), in its own axes.

    Its ``load`` is ``R^T (g − a)``, with ``a`` the frame origin's acceleration and ``R`` its
    rotation: the ball's acceleration relative to the gripper just after a sharp release (the
    relative velocity is zero then, so there is no Coriolis term). x is the finger normal, y
    points out of the palm.
    """
    if not isinstance(robot, Robot):
        raise InvalidRequest(f"grasp_motion() takes a tossopt.Robot, got {type(robot).__name__}")
    model = robot.model
    data = model.createData()
    q, dq, ddq = (_joints(a, name, model.nq) for a, name in ((q, "q"), (dq, "dq"), (ddq, "ddq")))
    pin.forwardKinematics(model, data, q, dq, ddq)
    pin.updateFramePlacements(model, data)
    frame = robot.object_frame_id
    local = pin.ReferenceFrame.LOCAL
    acc = pin.getFrameClassicalAcceleration(model, data, frame, local)
    velocity = pin.getFrameVelocity(model, data, frame, local)
    rotation = data.oMf[frame].rotation
    # LOCAL spatial acceleration: its angular part is the frame's α in its own axes (the
    # angular velocity of a frame does not differ between the spatial and classical forms).
    return GraspMotion(load=rotation.T @ np.array([0.0, 0.0, -GRAVITY]) - acc.linear,
                       angular_velocity=np.asarray(velocity.angular),
                       angular_acceleration=np.asarray(acc.angular))


def release_load(robot: Robot, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
    """``grasp_motion(...).load``: the (3,) ball acceleration relative to the gripper after release [m/s²]."""
    return np.asarray(grasp_motion(robot, q, dq, ddq).load)
