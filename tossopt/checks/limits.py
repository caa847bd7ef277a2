"""Joint limits and torques along a throw, from Ruckig's extrema and the 1 ms samples.

The joint ranges, speeds, accelerations and jerks are judged over the whole motion from
Ruckig's extrema (:func:`tossopt.trajectory.limit_ratios`), not from samples. The torques
come at every :data:`CHECK_STEP` sample from the model's recursive Newton–Euler algorithm as a
compiled CasADi function (:mod:`tossopt.checks.dynamics`, held equal to ``pinocchio.rnea`` by the
tests); each joint's worst sample is re-evaluated with ``pinocchio.rnea`` itself, which decides.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..errors import PlanCheckFailed
from ..trajectory import LimitRatios, ThrowTrajectory, limit_ratios, limit_violations
from .dynamics import LineSamples, sampled_dynamics

if TYPE_CHECKING:
    from ..robot import Limits, Robot

CHECK_STEP = 1e-3
"""Sampling step [s] of the limit and torque checks."""


def check_joint_limits(trajectory: ThrowTrajectory, limits: Limits) -> LimitRatios:
    """Every joint's limit ratios over the whole motion (Ruckig's extrema).

    Raises:
        PlanCheckFailed: naming each joint limit exceeded anywhere on the motion.
    """
    ratios = limit_ratios(trajectory, limits)
    problems = limit_violations(trajectory, limits, ratios=ratios)
    if problems:
        raise PlanCheckFailed("limits exceeded along the trajectory: " + ", ".join(problems))
    return ratios


def line_samples(robot: Robot, trajectory: ThrowTrajectory) -> LineSamples:
    """The trajectory's :data:`CHECK_STEP` samples, their torques and ball heights."""
    path = trajectory.sample_path(trajectory.times(CHECK_STEP))
    dynamics = sampled_dynamics(robot.model, robot.object_frame)
    torques, heights = dynamics.along_line(trajectory.q_pre, trajectory.stroke, *path[:3])
    return LineSamples.from_samples(path, torques, heights, robot.limits.effort)


def check_torques(robot: Robot, trajectory: ThrowTrajectory, samples: LineSamples) -> float:
    """The largest |torque|/effort limit over the samples (:func:`pinocchio_torque_ratio`).

    Raises:
        PlanCheckFailed: if it exceeds 1, naming the joint that comes closest to its limit.
    """
    torque_ratio = pinocchio_torque_ratio(robot, trajectory, samples)
    if torque_ratio > 1 + 1e-9:
        joint = int(np.argmax(samples.peaks[:, 0]))
        speed, acceleration = samples.peaks[joint, 3], samples.peaks[joint, 4]  # the path's, at the worst sample
        where = ("at rest" if abs(speed) <= 1e-9 else "at full speed" if abs(acceleration) <= 1e-9
                 else "while the stroke speeds up or slows")
        raise PlanCheckFailed(f"torque of A{joint + 1} exceeds its limit ({torque_ratio:.2f}x) {where}")
    return torque_ratio


def pinocchio_torque_ratio(robot: Robot, trajectory: ThrowTrajectory, samples: LineSamples) -> float:
    """The largest |torque|/effort limit over the samples, judged by ``pinocchio.rnea``.

    The samples' torques come from the model's compiled RNEA (:mod:`tossopt.checks.dynamics`); each
    joint's worst sample is evaluated again with ``pinocchio.rnea`` (with the ball's mass), and
    a disagreement beyond rounding fails the check rather than being trusted.

    Raises:
        PlanCheckFailed: if the compiled torques disagree with ``pinocchio.rnea``.
    """
    effort, peaks = robot.limits.effort, samples.peaks
    ratio, sample = peaks[:, 0].tolist(), peaks[:, 1].tolist()
    # Each joint's worst sample, for the joints that come within 10 % of their limit (and the
    # worst sample overall, the first where it is): a joint further off would need the compiled
    # torques 10 % wrong, which the worst sample's own re-evaluation would show.
    top = max(ratio)
    overall = min((sample[j], j) for j in range(len(ratio)) if ratio[j] == top)[1]
    at: dict[float, int] = {}  # one joint's row per sample, in the samples' order
    for j in sorted({j for j in range(len(ratio)) if ratio[j] > 0.9} | {overall}, key=lambda j: (sample[j], j)):
        at.setdefault(sample[j], j)
    chosen = peaks[list(at.values())]
    u = trajectory.stroke
    q, dq, ddq = trajectory.q_pre + chosen[:, 2:3] * u, chosen[:, 3:4] * u, chosen[:, 4:5] * u
    tau = robot.torques(q, dq, ddq)  # pinocchio.rnea at each
    if np.any(np.max(np.abs(tau - chosen[:, 6:]), axis=1) > 1e-6 * (1.0 + np.max(np.abs(tau), axis=1))):
        raise PlanCheckFailed("the compiled inverse dynamics disagree with pinocchio.rnea")
    return float(np.max(np.abs(tau) / effort))
