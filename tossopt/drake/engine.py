"""One throw in the Drake cell: the MuJoCo engine's phases, controllers and measurement, on Drake's physics.

What is shared with :func:`tossopt.sim.simulate` is taken from it, not rewritten: the checked
settings (:class:`tossopt.sim.settings.SimSettings`), the arm's computed-torque law
(:class:`tossopt.sim.ArmController`, the planner's Pinocchio model, clipped at the effort limits
under ``"datasheet"``) with its midpoint-velocity reference (Drake's discrete step, like MuJoCo's,
is semi-implicit: the velocity after a step is the step's mean), the release controllers
(:class:`tossopt.sim.CompensatedRelease` with the delay measured in the Drake cell's own release
rig, :mod:`tossopt.drake.rig`; the seed's :class:`tossopt.sim.LaunchAngleRelease`), the joint
sensor, the :class:`~tossopt.sim.rollout.Recording` and the seed's measurement
(:func:`tossopt.sim.measure.measure`) into a :class:`tossopt.sim.SimResult`.

The clock differs in one respect: a discrete Drake plant has one step, so the whole throw runs at
``DrakeSettings.time_step`` (0.1 ms, the MuJoCo engine's release-window step) and the open
command falls on the step nearest its instant.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, cast

import numpy as np

from ..errors import InvalidRequest
from ..sim.control import ArmController
from ..sim.grasp import GraspMotion, grasp_motion
from ..sim.gripper import GripperSettings
from ..sim.measure import measure
from ..sim.perturb import JointSensor
from ..sim.release import CompensatedRelease, LaunchAngleRelease, ReleaseController
from ..sim.result import SimResult
from ..sim.rollout import ContactLog, Recording, ThrowSetup, scene_for
from ..sim.scene import SceneOptions
from ..sim.schedule import joint_reference
from ..sim.settings import PlanLike, SimSettings
from .cell import DrakeCell, cell_for, require_drake
from .gripper import DrakeGripper
from .rig import release_timing_drake
from .settings import DrakeSettings
from .stepper import Stepper


@dataclass
class DrakeSetup:
    """What one Drake throw runs on, with the fields :func:`tossopt.sim.measure.measure` reads.

    Attributes:
        cell: the Drake cell. gripper: its gripper controller. sensor: the arm's joint sensor.
        controller: the release controller. motion: the grasp frame's planned motion at release.
        delay: the delay the compensated controller subtracts [s] (NaN for the seed's).
        rig_push: (3,) the sideways exit velocity the Drake rig measured [m/s] (NaN unless it ran).
    """

    cell: DrakeCell
    gripper: DrakeGripper
    sensor: JointSensor
    controller: ReleaseController
    motion: GraspMotion
    delay: float
    rig_push: np.ndarray


def check_options(options: Any, settings: SimSettings) -> DrakeSettings:
    """The Drake options, checked against what the Drake cell models.

    Raises:
        InvalidRequest: options that are not :class:`DrakeSettings`, or a perturbation the Drake
            cell does not model (another ball mass, an off-centre grasp, other friction).
    """
    if options is not None and not isinstance(options, DrakeSettings):
        raise InvalidRequest(f"engine_options for engine='drake' must be a tossopt.drake.DrakeSettings or None, "
                             f"got {type(options).__name__}")
    p = settings.perturbation
    if p.mass_factor != 1.0 or p.friction is not None or np.any(p.ball_offset != 0.0):
        raise InvalidRequest(f"the Drake cell models a gripper delay and noisy joint sensors, not {p.describe()}: "
                             f"leave mass_factor, ball_offset and friction at their defaults, or use engine='mujoco'")
    return options or DrakeSettings()


def set_up(plan: PlanLike, settings: SimSettings, options: DrakeSettings, open_at: float | None) -> DrakeSetup:
    """The Drake cell of one throw, its gripper, sensor and release controller (as the MuJoCo engine's)."""
    robot = plan.robot
    cell = cell_for(robot, options, settings.scene_options or SceneOptions.for_robot(robot))
    gripper_period = settings.gripper_period
    if gripper_period is None:
        gripper_period = 0.05 if settings.release == "seed" else 0.0
    base = settings.gripper_settings or GripperSettings.from_robot_facts(robot.gripper)
    gripper_settings = dataclasses.replace(base, command_period=0.0 if open_at is not None else gripper_period)
    delay_error = settings.perturbation.opening_delay
    late = settings.release == "seed" and open_at is None and delay_error > 0
    gripper = DrakeGripper(cell, gripper_settings, latency=delay_error if late else 0.0)
    trajectory = plan.trajectory
    release_time = float(plan.release.time)
    motion = grasp_motion(robot, *trajectory.at(min(max(release_time, 0.0), trajectory.duration)))
    delay, rig_push = math.nan, np.full(3, math.nan)
    step = options.time_step
    controller: ReleaseController
    if settings.release == "compensated":
        if settings.opening_delay_s is None:
            timing = release_timing_drake(cell, motion, gripper_settings)
            delay, rig_push = timing.delay, np.asarray(timing.push)
        else:
            delay = float(settings.opening_delay_s)
        controller = CompensatedRelease(release_time + delay_error, delay, step)
    elif open_at is not None:
        controller = CompensatedRelease(open_at, 0.0, step)
    else:
        controller = LaunchAngleRelease.for_trajectory(robot, trajectory, np.asarray(plan.release.velocity, float),
                                                       math.radians(settings.threshold_deg))
    return DrakeSetup(cell, gripper, JointSensor(settings.perturbation), controller, motion, delay, rig_push)


def step_through(plan: PlanLike, settings: SimSettings, setup: DrakeSetup) -> Recording:
    """Settle, throw and hold at every step of the Drake cell; the record of :mod:`tossopt.sim.rollout`'s."""
    cell, gripper, sensor, controller = setup.cell, setup.gripper, setup.sensor, setup.controller
    trajectory = plan.trajectory
    h = cell.settings.time_step
    n_settle = round(settings.settle / h)
    n_total = n_settle + math.ceil((trajectory.duration + settings.max_hold) / h - 1e-9)
    times = (np.arange(n_total + 1) - n_settle) * h
    q_ref, dq_ref, _ = joint_reference(trajectory, times)
    dq_mid = joint_reference(trajectory, 0.5 * (times[:-1] + times[1:]))[1]
    arm = ArmController(scene_for(plan.robot, SceneOptions()), settings.gains)
    limit = np.asarray(plan.robot.limits.effort) if cell.torque_limited else None
    stepper = Stepper(cell, float(times[0]))
    context = stepper.plant_context
    cell.place(context, q_ref[0])
    names = ("ball_p", "ball_v", "q", "dq", "tau", "cmd", "fingers")
    rec: dict[str, list[np.ndarray]] = {name: [] for name in names}
    contacts = ContactLog()
    k = 0
    while k < n_total:
        t = float(times[k])
        q, dq = cell.arm_state(context)
        ball_p, ball_v = cell.ball_state(context)
        fingers = cell.finger_positions(context)
        for name, value in zip(names[:4], (ball_p, ball_v, q, dq)):
            rec[name].append(value)
        rec["fingers"].append(fingers)
        q_seen, dq_seen = sensor.read(q, dq)
        if gripper.requested_at is None and t >= -1e-12 and controller.should_open(t, q_seen, dq_seen):
            gripper.request_open(t)
        finger_q, finger_v, finger_f = gripper.update(t, fingers)
        v_before = dq_mid[k - 1] if k > 0 else dq_ref[0]
        command = arm.torque(q_seen, dq_seen, q_ref[k], v_before, (dq_mid[k] - v_before) / h,
                             holding=contacts.separation is None)
        applied = command if limit is None else np.clip(command, -limit, limit)
        rec["cmd"].append(command)
        rec["tau"].append(applied)
        stepper.set_inputs(applied, finger_q, finger_v, finger_f)
        # Contact in the state the step starts from, as MuJoCo's contacts after mj_step are.
        contacts.add(k, t, *cell.ball_touches(context), opened=gripper.opened_at is not None)
        stepper.step()
        k += 1
        if contacts.done(t, trajectory.duration, settings.hold):
            break
    m = len(contacts.finger)
    return Recording(
        times=times[:m], ball_positions=np.array(rec["ball_p"]), ball_velocities=np.array(rec["ball_v"]),
        joint_positions=np.array(rec["q"]), joint_velocities=np.array(rec["dq"]), joint_references=q_ref[:m],
        joint_torques=np.array(rec["tau"]), commanded_torques=np.array(rec["cmd"]),
        finger_positions=np.array(rec["fingers"]), finger_contact=np.array(contacts.finger),
        robot_contact=np.array(contacts.robot), separation=contacts.separation, friction_use=math.nan)


def run_drake_throw(plan: PlanLike, settings: SimSettings, started: float, *, open_at: float | None,
                    options: Any = None) -> SimResult:
    """:func:`tossopt.simulate` with ``engine="drake"``, after its settings are checked.

    Raises:
        EngineUnavailable: pydrake is not installed.
        InvalidRequest: as :func:`check_options` says.
    """
    require_drake()
    drake_settings = check_options(options, settings)
    setup = set_up(plan, settings, drake_settings, open_at)
    recording = step_through(plan, settings, setup)
    step = drake_settings.time_step
    measured = dataclasses.replace(settings, dt=step, release_dt=step)
    # measure() reads the gripper's open and slip times, the delay, the motion and the rig's push.
    return measure(plan, measured, cast(ThrowSetup, setup), recording, started)
