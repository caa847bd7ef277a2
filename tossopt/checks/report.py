"""Independent checks of a solved throw, in order, and the residuals they leave (:class:`PlanChecks`).

The optimiser's own model (CasADi kinematics, the ramp-distance bound) is not trusted here:
the release state is re-read from the Ruckig trajectory (:mod:`tossopt.checks.release`), the
ball state from Pinocchio and the landing from the closed-form descending crossing
(:mod:`tossopt.checks.landing`), the joint limits from Ruckig's extrema of the whole motion and
the torques and the ball's height from the 1 ms samples (:mod:`tossopt.checks.limits`); then the
ball's clean exit from the opening grasp (:mod:`tossopt.checks.release`) and last, the motion's
safety: no self-collision, no ball strike on the robot after release, nothing below the base
plane (:mod:`tossopt.checks.collision`, coal's distances).

:func:`verify_plan` may be called from many threads at once.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import PlanCheckFailed
from .collision import check_motion
from .dynamics import sampled_dynamics
from .landing import check_landing
from .limits import check_joint_limits, check_torques, line_samples
from .release import check_release_exit, check_release_state, exit_gaps
from .timing import check_release_timing

if TYPE_CHECKING:
    from ..robot import Robot
    from ..trajectory import ThrowTrajectory
    from ..validation import AngleRequest


@dataclass(frozen=True)
class PlanChecks:
    """Residuals of the independent checks of a plan (all passed, or it would not exist).

    Attributes:
        landing_error: |predicted landing − target| [m].
        angle_error: distance of the achieved approach angle from the request [rad] (0 inside a range).
        release_state_error: max |trajectory state at release − planned release state|.
        max_speed_ratio, max_acceleration_ratio: largest |value|/limit over the whole motion (Ruckig's
            extrema). max_torque_ratio: largest |torque|/limit over the 1 ms samples.
        min_ball_height: lowest ball-centre height over the stroke [m].
        release_exit_margin: smallest room [m] the ball keeps from the opening fingers and the palm
            on its way out of the grasp, beyond what is required (see
            :func:`tossopt.checks.release.release_exit_margin`).
        self_clearance, ball_clearance, floor_clearance: the smallest distance [m] between two
            links along the stroke, between the flying ball and the robot, and of any moving link
            above the base plane (:mod:`tossopt.checks.collision`, each at least its margin).
        samples: number of 1 ms samples checked.
        release_sensitivity: how fast the landing moves with the release instant [m/s, = mm per
            ms of release error] (:mod:`tossopt.checks.timing`).
        release_jitter: the window of release errors checked, ``±release_jitter`` [s] (0: none).
        jitter_shift: the largest landing shift over that window [m].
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
    release_exit_margin: float
    self_clearance: float
    ball_clearance: float
    floor_clearance: float
    samples: int
    release_sensitivity: float = float("nan")
    release_jitter: float = 0.0
    jitter_shift: float = 0.0

    def __repr__(self) -> str:
        return (f"PlanChecks(landing {self.landing_error * 1e3:.3f} mm off, "
                f"angle {math.degrees(self.angle_error):.3f}° off, peaks: speed {self.max_speed_ratio:.0%}, "
                f"torque {self.max_torque_ratio:.0%}; clearances: "
                f"self {self.self_clearance * 1e3:.0f} mm, ball {self.ball_clearance * 1e3:.0f} mm, "
                f"floor {self.floor_clearance * 1e3:.0f} mm; {self.samples} samples)")

    def to_dict(self) -> dict[str, float | int | list[float]]:
        out = asdict(self)
        return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in out.items()}


def verify_plan(
    robot: Robot,
    trajectory: ThrowTrajectory,
    target: np.ndarray,
    request: AngleRequest,
    settings: object | None = None,
    release_jitter: float = 0.0,
) -> PlanChecks:
    """Check a throw; raise :class:`PlanCheckFailed` on the first failed check.

    Args:
        robot: the robot the throw was planned for.
        trajectory: the throw.
        target: (3,) the target [m].
        request: the requested approach angle.
        settings: the problem's settings (:class:`tossopt.planning.problem.ProblemSettings`), which
            none of the checks reads: the checks depend on no planner.
        release_jitter: the landing must stay within :data:`.timing.JITTER_TOLERANCE` when the
            ball leaves up to this many seconds early or late (0: not checked).

    Returns:
        The residuals of every check.

    Raises:
        PlanCheckFailed: naming the first check that failed.
    """
    q_rel, dq_rel, state_error = check_release_state(trajectory)
    position, velocity = robot.object_state(q_rel, dq_rel)
    landing = check_landing(position, velocity, target, request)
    ratios = check_joint_limits(trajectory, robot.limits)
    samples = line_samples(robot, trajectory)
    torque_ratio = check_torques(robot, trajectory, samples)
    min_height = samples.lowest
    if min_height < robot.ball.radius:
        raise PlanCheckFailed(f"the ball dips to {min_height:.3f} m, below the robot's base plane")
    exit_margin = check_release_exit(robot, trajectory, position, velocity)
    safety = check_motion(robot, trajectory, position, velocity)
    safety.raise_if_unsafe()
    timing = check_release_timing(robot, trajectory, float(target[2]), release_jitter)
    return PlanChecks(
        landing=landing.position,
        approach_angle=landing.approach_angle,
        release_position=position,
        release_velocity=velocity,
        landing_error=landing.landing_error,
        angle_error=landing.angle_error,
        release_state_error=state_error,
        max_speed_ratio=float(np.max(ratios.velocity)),
        max_acceleration_ratio=float(np.max(ratios.acceleration)),
        max_torque_ratio=torque_ratio,
        min_ball_height=min_height,
        release_exit_margin=exit_margin,
        self_clearance=safety.self_distance,
        ball_clearance=safety.ball_distance,
        floor_clearance=safety.floor_height,
        samples=samples.count,
        release_sensitivity=timing.sensitivity,
        release_jitter=timing.window,
        jitter_shift=timing.worst_shift,
    )


def wait_compiled(robot: Robot, timeout: float | None = None) -> bool:
    """Block until the checks' compiled functions for ``robot`` are in use (the first use on a
    machine compiles them in the background; later processes load them from the cache). True if
    they are."""
    dynamics = sampled_dynamics(robot.model, robot.object_frame).wait_compiled(timeout)
    return exit_gaps(robot).wait(timeout) and dynamics
