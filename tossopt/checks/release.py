"""A clean release: the trajectory reaches the planned release state, and the ball leaves the grasp.

The release state is re-read from the Ruckig trajectory (its ``at_time``) and compared with the
planned one. After release the ball flies ballistically while the hand follows the rest of
the stroke and the fingers open; the ball's gaps to the palm and the fingers over the first
:data:`EXIT_WINDOW` seconds come from one compiled CasADi function over blocks of samples
(:class:`tossopt.checks.dynamics.Blocked`).

Every function here may be called from many threads at once.
"""

from __future__ import annotations

import threading
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from ..ballistics import GRAVITY
from ..errors import PlanCheckFailed
from ..kinematics import frame_placement
from .dynamics import Blocked
from .limits import CHECK_STEP

if TYPE_CHECKING:
    from ..robot import Robot
    from ..trajectory import ThrowTrajectory

RELEASE_STATE_TOLERANCE = 1e-7
"""Largest accepted distance [rad, rad/s] between the trajectory's and the planned release state."""
EXIT_WINDOW = 0.25
"""How long after release [s] the ball's way out of the open grasp is checked."""
EXIT_CLEARANCE = 3e-4
"""Smallest gap [m] the ball must keep from the hand on its way out of the grasp."""


def check_release_state(trajectory: ThrowTrajectory) -> tuple[np.ndarray, np.ndarray, float]:
    """The planned release state ``q = q_pre + λ·u`` [rad], ``dq = u/τ`` [rad/s] (nq,) each,
    and how far [rad, rad/s] the trajectory's own state at the release instant is from it.

    Raises:
        PlanCheckFailed: if it is farther than :data:`RELEASE_STATE_TOLERANCE`.
    """
    lam, tau = trajectory.release_fraction, trajectory.throw_time
    q_rel = trajectory.q_pre + lam * trajectory.stroke
    dq_rel = trajectory.stroke / tau
    q_t, dq_t = trajectory.release_state()
    state_error = float(max(np.max(np.abs(q_t - q_rel)), np.max(np.abs(dq_t - dq_rel))))
    if state_error > RELEASE_STATE_TOLERANCE:
        raise PlanCheckFailed(f"trajectory misses the release state by {state_error:.2e}")
    return q_rel, dq_rel, state_error


def check_release_exit(robot: Robot, trajectory: ThrowTrajectory, position: np.ndarray,
                       velocity: np.ndarray) -> float:
    """:func:`release_exit_margin` [m], at least 0.

    Raises:
        PlanCheckFailed: if the ball would come too close to a finger or the palm.
    """
    exit_margin = release_exit_margin(robot, trajectory, position, velocity)
    if exit_margin < 0:
        raise PlanCheckFailed(
            f"after release the ball would pass within {EXIT_CLEARANCE * 1e3:.1f} mm of a finger or the palm "
            f"(short by {-exit_margin * 1e3:.1f} mm)")
    return exit_margin


def release_exit_margin(robot: Robot, trajectory: ThrowTrajectory, position: np.ndarray,
                        velocity: np.ndarray) -> float:
    """The smallest gap [m] between the flying ball and the gripper's collision boxes after release.

    After release the ball flies ballistically while the hand follows the rest of the stroke and
    the fingers open at the gripper's acceleration and speed limits. In the moving gripper frame
    the gap is the sphere-to-box distance to the palm and to each finger, every
    :data:`CHECK_STEP` over the first :data:`EXIT_WINDOW` seconds (compiled, :func:`exit_gaps`).
    At release the fingers still touch the ball (gap 0); a negative gap means the ball would
    strike the hand, which the simulation showed to spoil a throw.

    Args:
        robot: the robot the throw was planned for.
        trajectory: the throw.
        position, velocity: (3,) the ball's state at release [m], [m/s].

    Returns:
        The smallest gap less the gap required at that instant (a fifth of the fingers' retreat, at most
        :data:`EXIT_CLEARANCE`) [m]: negative when the ball would come too close.
    """
    after = np.arange(CHECK_STEP, EXIT_WINDOW, CHECK_STEP)
    s = trajectory.sample_path(trajectory.release_time + after)[0]
    gaps = exit_gaps(robot)(np.stack([s, after], axis=1),
                            shared=(trajectory.q_pre, trajectory.stroke, position, velocity))
    return float(np.min(gaps))


_EXIT_GAPS: dict[int, tuple[Robot, Blocked]] = {}
_EXIT_GAPS_LOCK = threading.Lock()


def exit_gaps(robot: Robot) -> Blocked:
    """:func:`exit_gap_function` over blocks of samples, compiled (built once per robot, however
    many threads ask at once)."""
    with _EXIT_GAPS_LOCK:
        if id(robot) not in _EXIT_GAPS:  # the robot is kept with it, so its id cannot be reused
            if len(_EXIT_GAPS) >= 8:
                _EXIT_GAPS.pop(next(iter(_EXIT_GAPS)))
            blocked = Blocked(exit_gap_function(robot), f"exit_gaps_{robot.name}_{robot.limits.name}", shared=4)
            _EXIT_GAPS[id(robot)] = (robot, blocked)
        return _EXIT_GAPS[id(robot)][1]


def exit_gap_function(robot: Robot) -> ca.Function:
    """Per sample ``(s, t)`` (path position, time since release), with the stroke ``q_pre, u`` and
    the release state ``p0, v0`` shared: the ball's gap to the palm and the fingers less the gap
    required (see :func:`release_exit_margin`)."""
    grip, radius = robot.gripper, robot.ball.radius
    sample, q_pre, u = ca.SX.sym("sample", 2), ca.SX.sym("q_pre", robot.nq), ca.SX.sym("u", robot.nq)
    p0, v0 = ca.SX.sym("p0", 3), ca.SX.sym("v0", 3)
    t = sample[1]
    rotation, origin = frame_placement(robot.model, robot.object_frame, q_pre + sample[0] * u)
    ball = p0 + v0 * t + ca.DM([0.0, 0.0, -0.5 * GRAVITY]) * t**2
    local = rotation.T @ (ball - origin)
    acc, speed = grip["max_acceleration"], grip["max_speed"]
    t_full = speed / acc
    opened = ca.if_else(t < t_full, 0.5 * acc * t**2, 0.5 * acc * t_full**2 + speed * (t - t_full))
    face = ca.fmin(radius + opened, grip["stroke_per_finger"])  # inner face of each finger
    finger_h = ca.DM(grip["finger_box"]["half_size"])
    gaps = [box_distance(local, ca.DM(grip["palm_box"]["center"]), ca.DM(grip["palm_box"]["half_size"]))]
    for side in (-1.0, 1.0):
        centre = ca.vertcat(side * (face + finger_h[0]), grip["finger_box"]["center_y"], 0.0)
        gaps.append(box_distance(local, centre, finger_h))
    # At release the fingers still touch the ball: the gap required grows with the fingers'
    # own retreat, to EXIT_CLEARANCE.
    margin = ca.mmin(ca.vertcat(*gaps)) - radius - ca.fmin(EXIT_CLEARANCE, 0.2 * opened)
    return ca.Function("exit_gaps", [sample, q_pre, u, p0, v0], [margin])


def box_distance(point: ca.SX, centre: ca.SX | ca.DM | float, half: ca.SX | ca.DM) -> ca.SX:
    """Distance from a point (3,) to an axis-aligned box (0 inside), in closed form."""
    excess = ca.fmax(ca.fabs(point - centre) - half, 0.0)
    return ca.norm_2(excess)
