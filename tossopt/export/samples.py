"""A plan at a controller's rate: the joint samples a robot is sent, and the gripper's open command.

:func:`controller_trajectory` samples the plan's trajectory with
:meth:`~tossopt.trajectory.ThrowTrajectory.sample` at ``rate_hz`` and adds what a cell needs
beside the joints: their names (from the URDF, through the robot's Pinocchio model) and the
instant to command the gripper open (:func:`tossopt.export.gripper.open_command`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..arrays import readonly
from ..errors import InvalidRequest
from .gripper import OpenCommand, open_command

DEFAULT_RATE_HZ = 1000.0
"""The export rate unless one is asked for [Hz]: the iiwa's FRI and libfranka run at 1 kHz."""


@dataclass(frozen=True, eq=False)
class ControllerTrajectory:
    """A throw sampled at a controller's rate: N points, ``1/rate_hz`` apart, from rest to rest.

    Attributes:
        robot: the arm's name. limits: the limits profile the plan was made under.
        joint_names: (n,) the arm's joints in the order of the columns, from the URDF.
        rate_hz: the sampling rate [Hz].
        times: (N,) ``k / rate_hz`` [s], from 0 to the first tick at or after the end of the motion.
        positions: (N, n) [rad]. velocities: (N, n) [rad/s]. accelerations: (N, n) [rad/s²].
        jerks: (N, n) [rad/s³] (not exported: a controller derives them; the safety check reads them).
        q_pre: (n,) where the robot must rest before the first point [rad].
        q_post: (n,) where it comes to rest [rad].
        gripper: when to command the gripper open (:class:`~tossopt.export.gripper.OpenCommand`).
    """

    robot: str
    limits: str
    joint_names: tuple[str, ...]
    rate_hz: float
    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    jerks: np.ndarray
    q_pre: np.ndarray
    q_post: np.ndarray
    gripper: OpenCommand

    def __post_init__(self) -> None:
        n = len(self.joint_names)
        for key in ("times", "positions", "velocities", "accelerations", "jerks", "q_pre", "q_post"):
            object.__setattr__(self, key, readonly(np.asarray(getattr(self, key), dtype=float) + 0.0))  # no -0.0
        shapes = {"times": (self.times.size,), "q_pre": (n,), "q_post": (n,),
                  **{key: (self.times.size, n) for key in ("positions", "velocities", "accelerations", "jerks")}}
        for key, shape in shapes.items():
            if getattr(self, key).shape != shape:
                raise InvalidRequest(f"ControllerTrajectory.{key} must have shape {shape} for {n} joints and "
                                     f"{self.times.size} times, got {getattr(self, key).shape}")
        if self.times.size < 2:
            raise InvalidRequest(f"a controller trajectory needs at least two points, got {self.times.size}")

    def __repr__(self) -> str:
        return (f"ControllerTrajectory({self.robot}, {len(self.joint_names)} joints, {self.times.size} points at "
                f"{self.rate_hz:g} Hz over {self.times[-1]:.3f} s, gripper open command at "
                f"{self.gripper.time:.4f} s)")

    @property
    def duration(self) -> float:
        """The time of the last point [s] (the motion itself ends less than one period earlier)."""
        return float(self.times[-1])

    @functools.cached_property
    def gripper_open(self) -> np.ndarray:
        """(N,) whether the open command has been given at each point (read-only): from the tick
        nearest the command time on, the rule of the simulation's compensated release."""
        is_open = self.times >= self.gripper.time - 0.5 / self.rate_hz
        is_open.setflags(write=False)
        return is_open


def controller_trajectory(plan: Any, rate_hz: float = DEFAULT_RATE_HZ, *,
                          opening_delay: float | None = None) -> ControllerTrajectory:
    """Sample a plan at a controller's rate, with the gripper's open command.

    Args:
        plan: a :class:`tossopt.Plan`.
        rate_hz: the controller's rate [Hz] (1000 for the iiwa's FRI, 500 for UR's RTDE).
        opening_delay: how long before the planned release to command the gripper open [s];
            default: the delay :func:`tossopt.simulate`'s compensated release uses for this plan
            (:func:`tossopt.export.gripper.open_command`).

    Returns:
        The :class:`ControllerTrajectory` (not yet checked: :func:`tossopt.export.check_safe`).

    Raises:
        InvalidRequest: not a plan, a rate out of ``(0, 100000]`` Hz, or a delay that puts the
            command outside the motion.
    """
    trajectory, robot = getattr(plan, "trajectory", None), getattr(plan, "robot", None)
    if trajectory is None or robot is None or not hasattr(plan, "release"):
        raise InvalidRequest(f"export takes a plan from tossopt.plan(...), got {type(plan).__name__}")
    samples = trajectory.sample(rate_hz=rate_hz)
    model = robot.model
    names = tuple(str(model.names[joint]) for joint in range(1, model.njoints))
    return ControllerTrajectory(
        robot=robot.name, limits=robot.limits.name, joint_names=names, rate_hz=float(rate_hz), times=samples.times,
        positions=samples.q, velocities=samples.dq, accelerations=samples.ddq, jerks=samples.dddq,
        q_pre=trajectory.q_pre, q_post=trajectory.q_post, gripper=open_command(plan, opening_delay))
