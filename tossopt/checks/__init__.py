"""The independent checks of a solved throw: no plan is returned until it passes them all.

:func:`verify_plan` runs them in order and returns their residuals (:class:`PlanChecks`):

* :mod:`~tossopt.checks.release`: the trajectory reaches the planned release state, and the ball
  leaves the opening grasp clear of the fingers and the palm (:func:`release_exit_margin`);
* :mod:`~tossopt.checks.landing`: the closed-form landing hits the target at the requested angle;
* :mod:`~tossopt.checks.limits`: joint limits over the whole motion (Ruckig's extrema), torques at
  1 ms samples (the compiled RNEA of :mod:`~tossopt.checks.dynamics`, decided by ``pinocchio.rnea``);
* :mod:`~tossopt.checks.collision`: no self-collision, no ball strike after release, nothing below
  the base plane (coal's distances on :mod:`~tossopt.checks.geometry`, pairs from
  :mod:`~tossopt.checks.pairs`), certified between samples (:func:`check_motion`);
* :mod:`~tossopt.checks.timing`: how far the landing moves when the ball leaves early or late
  (:func:`release_timing`), within :data:`JITTER_TOLERANCE` over a requested window.
"""

from .collision import (
    BALL_MARGIN,
    FLOOR_MARGIN,
    GRIPPER_EXIT_WINDOW,
    SafetyChecker,
    SafetyReport,
    check_motion,
    safety_checker,
)
from .dynamics import Blocked, LineSamples, SampledDynamics, sampled_dynamics
from .geometry import SELF_MARGIN, CollisionModel
from .landing import ANGLE_TOLERANCE, LANDING_TOLERANCE, Landing, check_landing
from .limits import CHECK_STEP, check_joint_limits, check_torques, line_samples, pinocchio_torque_ratio
from .pairs import moving_joints, self_pairs
from .release import (
    EXIT_CLEARANCE,
    EXIT_WINDOW,
    check_release_exit,
    check_release_state,
    release_exit_margin,
)
from .report import PlanChecks, verify_plan, wait_compiled
from .timing import JITTER_TOLERANCE, ReleaseTiming, check_release_timing, release_timing

__all__ = [
    "ANGLE_TOLERANCE",
    "JITTER_TOLERANCE",
    "ReleaseTiming",
    "check_release_timing",
    "release_timing",
    "BALL_MARGIN",
    "CHECK_STEP",
    "EXIT_CLEARANCE",
    "EXIT_WINDOW",
    "FLOOR_MARGIN",
    "GRIPPER_EXIT_WINDOW",
    "LANDING_TOLERANCE",
    "SELF_MARGIN",
    "Blocked",
    "CollisionModel",
    "Landing",
    "LineSamples",
    "PlanChecks",
    "SafetyChecker",
    "SafetyReport",
    "SampledDynamics",
    "check_joint_limits",
    "check_landing",
    "check_motion",
    "check_release_exit",
    "check_release_state",
    "check_torques",
    "line_samples",
    "moving_joints",
    "pinocchio_torque_ratio",
    "release_exit_margin",
    "safety_checker",
    "sampled_dynamics",
    "self_pairs",
    "verify_plan",
    "wait_compiled",
]
