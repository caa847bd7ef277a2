"""Independent checks of a solved throw, with numeric Pinocchio and closed-form ballistics.

The optimiser's own model (CasADi kinematics, the ramp-distance bound) is not trusted here:
the release state is re-read from the Ruckig trajectory, the ball state from Pinocchio, the
landing from the closed-form descending crossing, and limits from 1 ms samples.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from .ballistics import descending_crossing
from .errors import PlanCheckFailed
from .trajectory import ThrowTrajectory, limit_violations

if TYPE_CHECKING:
    from .problem import ProblemSettings
    from .robot import Robot
    from .validation import AngleRequest

LANDING_TOLERANCE = 1e-3
"""Largest accepted distance [m] between predicted landing and target."""
ANGLE_TOLERANCE = math.radians(0.1)
"""Largest accepted approach-angle error [rad] for an exact request."""
CHECK_STEP = 1e-3
"""Sampling step [s] of the limit and torque checks."""


@dataclass(frozen=True)
class PlanChecks:
    """Residuals of the independent checks of a plan (all passed, or it would not exist).

    Attributes:
        landing_error: |predicted landing − target| [m].
        angle_error: distance of the achieved approach angle from the request [rad] (0 inside a range).
        release_state_error: max |trajectory state at release − planned release state|.
        max_speed_ratio, max_acceleration_ratio, max_torque_ratio: largest |value|/limit over samples.
        min_ball_height: lowest ball-centre height over the stroke [m].
        samples: number of 1 ms samples checked.
    """

    landing: np.ndarray
    approach_angle: float
    release_position: np.ndarray
    release_velocity: np.ndarray
    landing_error: float
    angle_error: float
    release_state_error: float
    max_speed_ratio: float
    max_acceleration_ratio: float
    max_torque_ratio: float
    min_ball_height: float
    samples: int

    def to_dict(self) -> dict[str, float | int | list[float]]:
        out = asdict(self)
        return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in out.items()}


def verify_plan(
    robot: Robot,
    trajectory: ThrowTrajectory,
    target: np.ndarray,
    request: AngleRequest,
    settings: ProblemSettings,
) -> PlanChecks:
    """Check a throw; raise :class:`PlanCheckFailed` on the first failed check."""
    lim = robot.limits
    lam, tau = trajectory.release_fraction, trajectory.throw_time
    q_rel = trajectory.q_pre + lam * trajectory.stroke
    dq_rel = trajectory.stroke / tau
    q_t, dq_t, _ = trajectory.at(trajectory.release_time)
    state_error = float(max(np.max(np.abs(q_t - q_rel)), np.max(np.abs(dq_t - dq_rel))))
    if state_error > 1e-7:
        raise PlanCheckFailed(f"trajectory misses the release state by {state_error:.2e}")

    position, velocity = robot.object_state(q_rel, dq_rel)
    crossing = descending_crossing(position, velocity, float(target[2]))
    if crossing is None:
        raise PlanCheckFailed("the ball never comes down through the target height")
    landing_error = float(np.linalg.norm(crossing.position - target))
    if landing_error > LANDING_TOLERANCE:
        raise PlanCheckFailed(f"predicted landing misses the target by {landing_error * 1e3:.2f} mm")
    angle = crossing.approach_angle
    angle_error = max(request.low - angle, angle - request.high, 0.0)
    if angle_error > ANGLE_TOLERANCE:
        raise PlanCheckFailed(f"approach angle {math.degrees(angle):.3f}° is off the request {request.describe()}")

    times = trajectory.times(CHECK_STEP)
    problems = limit_violations(trajectory, lim, times)
    if problems:
        raise PlanCheckFailed("limits exceeded along the trajectory: " + ", ".join(problems))
    q, dq, ddq, _ = trajectory.sample(times)
    torques, heights = _torques_and_ball_heights(robot, q, dq, ddq)
    torque_ratio = float(np.max(np.abs(torques) / lim.effort))
    if torque_ratio > 1 + 1e-9:
        joint = int(np.argmax(np.max(np.abs(torques) / lim.effort, axis=0)))
        raise PlanCheckFailed(f"torque of A{joint + 1} exceeds its limit ({torque_ratio:.2f}x)")
    min_height = float(np.min(heights))
    if min_height < robot.ball.radius:
        raise PlanCheckFailed(f"the ball dips to {min_height:.3f} m, below the robot's base plane")
    return PlanChecks(
        landing=crossing.position,
        approach_angle=angle,
        release_position=position,
        release_velocity=velocity,
        landing_error=landing_error,
        angle_error=angle_error,
        release_state_error=state_error,
        max_speed_ratio=float(np.max(np.abs(dq) / lim.velocity)),
        max_acceleration_ratio=float(np.max(np.abs(ddq) / lim.acceleration)),
        max_torque_ratio=torque_ratio,
        min_ball_height=min_height,
        samples=int(times.size),
    )


def _torques_and_ball_heights(robot: Robot, q: np.ndarray, dq: np.ndarray,
                              ddq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pinocchio RNEA torques [N*m] and the ball centre's height [m] (Pinocchio forward
    kinematics) at every sample, in one loop."""
    model = robot.model
    data = model.createData()
    frame_id = robot.object_frame_id
    torques = np.empty_like(q)
    heights = np.empty(q.shape[0])
    rnea, fk, frame_placement = pin.rnea, pin.forwardKinematics, pin.updateFramePlacement
    for k in range(q.shape[0]):
        torques[k] = rnea(model, data, q[k], dq[k], ddq[k])
        fk(model, data, q[k])
        heights[k] = frame_placement(model, data, frame_id).translation[2]
    return torques, heights
