"""Independent checks of a solved throw, with numeric Pinocchio and closed-form ballistics.

The optimiser's own model (CasADi kinematics, the ramp-distance bound) is not trusted here:
the release state is re-read from the Ruckig trajectory (its ``at_time``), the ball state from
Pinocchio, the landing from the closed-form descending crossing, and the joint limits from
Ruckig's extrema of the whole motion. Torques and the ball's height at every 1 ms sample come
from the Pinocchio model's recursive Newton–Euler algorithm as a compiled CasADi function
(:mod:`tossopt.dynamics`, held equal to ``pinocchio.rnea`` by the tests); each joint's worst
sample is re-evaluated with ``pinocchio.rnea`` itself, which decides. Last, the motion's
safety: no self-collision, no ball strike on the robot after release, nothing below the base
plane (:mod:`tossopt.collision`, coal's distances).

:func:`verify_plan` may be called from many threads at once.
"""

from __future__ import annotations

import math
import threading
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from .ballistics import GRAVITY, descending_crossing
from .collision import check_motion
from .dynamics import Blocked, LineSamples, sampled_dynamics
from .errors import PlanCheckFailed
from .kinematics import frame_placement
from .trajectory import ThrowTrajectory, limit_ratios, limit_violations

if TYPE_CHECKING:
    from .planning.problem import ProblemSettings
    from .robot import Robot
    from .validation import AngleRequest

LANDING_TOLERANCE = 1e-3
"""Largest accepted distance [m] between predicted landing and target."""
ANGLE_TOLERANCE = math.radians(0.1)
"""Largest accepted approach-angle error [rad] for an exact request."""
CHECK_STEP = 1e-3
"""Sampling step [s] of the limit and torque checks."""
EXIT_WINDOW = 0.25
"""How long after release [s] the ball's way out of the open grasp is checked."""
EXIT_CLEARANCE = 3e-4
"""Smallest gap [m] the ball must keep from the hand on its way out of the grasp."""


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
            on its way out of the grasp, beyond what is required (see :func:`release_exit_margin`).
        self_clearance, ball_clearance, floor_clearance: the smallest distance [m] between two
            links along the stroke, between the flying ball and the robot, and of any moving link
            above the base plane (:mod:`tossopt.collision`, each at least its margin).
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
    release_exit_margin: float
    self_clearance: float
    ball_clearance: float
    floor_clearance: float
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
    q_t, dq_t = trajectory.release_state()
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

    ratios = limit_ratios(trajectory, lim)
    problems = limit_violations(trajectory, lim, ratios=ratios)
    if problems:
        raise PlanCheckFailed("limits exceeded along the trajectory: " + ", ".join(problems))
    samples = _line_samples(robot, trajectory)
    torque_ratio = _pinocchio_torque_ratio(robot, trajectory, samples)
    if torque_ratio > 1 + 1e-9:
        joint = int(np.argmax(samples.peaks[:, 0]))
        raise PlanCheckFailed(f"torque of A{joint + 1} exceeds its limit ({torque_ratio:.2f}x)")
    min_height = samples.lowest
    if min_height < robot.ball.radius:
        raise PlanCheckFailed(f"the ball dips to {min_height:.3f} m, below the robot's base plane")
    exit_margin = release_exit_margin(robot, trajectory, position, velocity)
    if exit_margin < 0:
        raise PlanCheckFailed(
            f"after release the ball would pass within {EXIT_CLEARANCE * 1e3:.1f} mm of a finger or the palm "
            f"(short by {-exit_margin * 1e3:.1f} mm)")
    safety = check_motion(robot, trajectory, position, velocity)
    safety.raise_if_unsafe()
    return PlanChecks(
        landing=crossing.position,
        approach_angle=angle,
        release_position=position,
        release_velocity=velocity,
        landing_error=landing_error,
        angle_error=angle_error,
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
    )


def wait_compiled(robot: Robot, timeout: float | None = None) -> bool:
    """Block until the checks' compiled functions for ``robot`` are in use (the first use on a
    machine compiles them in the background; later processes load them from the cache). True if
    they are."""
    dynamics = sampled_dynamics(robot.model, robot.object_frame).wait_compiled(timeout)
    return _exit_gaps(robot).wait(timeout) and dynamics


def _line_samples(robot: Robot, trajectory: ThrowTrajectory) -> LineSamples:
    """The trajectory's :data:`CHECK_STEP` samples, their torques and ball heights."""
    path = trajectory.sample_path(trajectory.times(CHECK_STEP))
    dynamics = sampled_dynamics(robot.model, robot.object_frame)
    torques, heights = dynamics.along_line(trajectory.q_pre, trajectory.stroke, *path[:3])
    return LineSamples.from_samples(path, torques, heights, robot.limits.effort)


def _pinocchio_torque_ratio(robot: Robot, trajectory: ThrowTrajectory, samples: LineSamples) -> float:
    """The largest |torque|/effort limit over the samples, judged by ``pinocchio.rnea``.

    The samples' torques come from the model's compiled RNEA (:mod:`tossopt.dynamics`); each
    joint's worst sample is evaluated again with ``pinocchio.rnea`` (with the ball's mass), and
    a disagreement beyond rounding fails the check rather than being trusted.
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


def release_exit_margin(robot: Robot, trajectory: ThrowTrajectory, position: np.ndarray,
                        velocity: np.ndarray) -> float:
    """The smallest gap [m] between the flying ball and the gripper's collision boxes after release.

    After release the ball flies ballistically while the hand follows the rest of the stroke and
    the fingers open at the gripper's acceleration and speed limits. In the moving gripper frame
    the gap is the sphere-to-box distance to the palm and to each finger, every
    :data:`CHECK_STEP` over the first :data:`EXIT_WINDOW` seconds (compiled, :func:`_exit_gaps`).
    At release the fingers still touch the ball (gap 0); a negative gap means the ball would
    strike the hand, which the simulation showed to spoil a throw.

    Returns:
        The smallest gap less the gap required at that instant (a fifth of the fingers' retreat, at most
        :data:`EXIT_CLEARANCE`) [m]: negative when the ball would come too close.
    """
    after = np.arange(CHECK_STEP, EXIT_WINDOW, CHECK_STEP)
    s = trajectory.sample_path(trajectory.release_time + after)[0]
    gaps = _exit_gaps(robot)(np.stack([s, after], axis=1),
                             shared=(trajectory.q_pre, trajectory.stroke, position, velocity))
    return float(np.min(gaps))


_EXIT_GAPS: dict[int, tuple[Robot, Blocked]] = {}
_EXIT_GAPS_LOCK = threading.Lock()


def _exit_gaps(robot: Robot) -> Blocked:
    """:func:`_exit_gap_function` over blocks of samples, compiled (built once per robot, however
    many threads ask at once)."""
    with _EXIT_GAPS_LOCK:
        if id(robot) not in _EXIT_GAPS:  # the robot is kept with it, so its id cannot be reused
            if len(_EXIT_GAPS) >= 8:
                _EXIT_GAPS.pop(next(iter(_EXIT_GAPS)))
            blocked = Blocked(_exit_gap_function(robot), f"exit_gaps_{robot.name}_{robot.limits.name}", shared=4)
            _EXIT_GAPS[id(robot)] = (robot, blocked)
        return _EXIT_GAPS[id(robot)][1]


def _exit_gap_function(robot: Robot) -> ca.Function:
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
