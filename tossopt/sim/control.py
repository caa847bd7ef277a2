"""Arm control at the physics rate: computed torque (inverse dynamics of the reference plus PD).

The control law is the seed's Drake ``InverseDynamicsController`` in form::

    τ = RNEA(q, dq, ddq_ref + kp (q_ref − q) + kd (dq_ref − dq))

with the RNEA of the planner's own Pinocchio model (``Robot.model``, ball mass at the grasp)
while the ball is held and of the same arm without the ball after release. The feedback gains
are accelerations per unit error [1/s², 1/s]; with a perfect model the feedback stays idle and
the arm follows the reference exactly. Torques are clipped at the effort limits under the
``"datasheet"`` profile (the scene's motors clip again, so the limit holds either way).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import pinocchio as pin

from ..errors import InvalidRequest
from ..validation import finite_number
from .scene import Scene


@dataclass(frozen=True)
class ArmGains:
    """Feedback of the computed-torque law.

    Attributes:
        kp: position gain [1/s²]. kd: velocity gain [1/s].
    The default is a critically damped 40 rad/s loop: stiff against the ball's and fingers'
    unmodelled forces, well inside what a 1 ms step integrates (the seed used kp 100, kd 20).
    """

    kp: float = 1600.0
    kd: float = 80.0

    def __post_init__(self) -> None:
        for name, unit in (("kp", "[1/s²]"), ("kd", "[1/s]")):
            value = finite_number(getattr(self, name), f"gain {name}", expected=f"a number {unit}")
            if value < 0:
                raise InvalidRequest(f"gain {name} must be 0 or more {unit}, got {value:g}")
            object.__setattr__(self, name, value)


def _arm_without_ball(scene: Scene) -> pin.Model:
    robot = scene.robot
    return pin.buildReducedModel(robot.full_model, robot.finger_joint_ids(), robot.grip_configuration())


class ArmController:
    """Computed-torque control of the arm joints of a scene.

    Args:
        scene: the scene whose arm motors it drives.
        gains: feedback gains; default :class:`ArmGains()`.
    """

    def __init__(self, scene: Scene, gains: ArmGains | None = None) -> None:
        self.scene = scene
        self.gains = gains or ArmGains()
        self._with_ball = scene.robot.model
        self._without_ball = _arm_without_ball(scene)
        self._data_with = self._with_ball.createData()
        self._data_without = self._without_ball.createData()
        self._limit = np.asarray(scene.robot.limits.effort) if scene.torque_limited else None
        self.last_command = np.zeros(scene.robot.nq)

    def __repr__(self) -> str:
        clipped = "clipped at the effort limits" if self._limit is not None else "unclipped"
        return f"ArmController({self.scene.robot.name}, kp={self.gains.kp:g}, kd={self.gains.kd:g}, {clipped})"

    def torque(self, q: np.ndarray, dq: np.ndarray, q_ref: np.ndarray, dq_ref: np.ndarray,
               ddq_ref: np.ndarray, *, holding: bool) -> np.ndarray:
        """Joint torques [N·m] (unclipped) for measured ``q``, ``dq`` and a reference (all (nq,)).

        Args:
            holding: whether the ball is still in the hand (selects the model with its mass).
        """
        acc = ddq_ref + self.gains.kp * (q_ref - q) + self.gains.kd * (dq_ref - dq)
        if holding:
            return np.asarray(pin.rnea(self._with_ball, self._data_with, q, dq, acc))
        return np.asarray(pin.rnea(self._without_ball, self._data_without, q, dq, acc))

    def apply(self, data: mujoco.MjData, q_ref: np.ndarray, dq_ref: np.ndarray, ddq_ref: np.ndarray,
              *, holding: bool, measured: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
        """Compute the torque from the state in ``data``, clip it and write it to ``data.ctrl``.

        Args:
            measured: ``(q, dq)`` (nq,) as the sensors read them [rad], [rad/s]; default the true
                state in ``data``.

        Returns:
            The clipped torque (nq,) [N·m]; the unclipped one is kept in ``last_command``.
        """
        scene = self.scene
        q, dq = measured if measured is not None else (data.qpos[scene.arm_qpos], data.qvel[scene.arm_dof])
        command = self.torque(q, dq, q_ref, dq_ref, ddq_ref, holding=holding)
        self.last_command = command
        applied = command if self._limit is None else np.clip(command, -self._limit, self._limit)
        data.ctrl[scene.arm_actuators] = applied
        return applied
