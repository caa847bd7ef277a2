"""One throw stepped in MuJoCo: the cell set up, then settle, throw and hold, recorded at every step.

:func:`set_up` builds what the throw runs on (the scene's private model with the perturbation
applied, the gripper, the joint sensor and the release controller); :func:`step_through` runs
the arm's and gripper's controllers and MuJoCo on the :class:`~tossopt.sim.schedule.StepClock`
until the ball has been clear of the robot for ``hold`` seconds after the motion, and returns the
:class:`Recording`. What it measures is :mod:`tossopt.sim.measure`'s.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from ..robot import Robot
from .control import ArmController
from .delays import release_timing
from .grasp import GraspMotion, grasp_motion
from .gripper import Gripper, GripperSettings
from .perturb import JointSensor
from .release import CompensatedRelease, LaunchAngleRelease, ReleaseController
from .scene import Scene, SceneOptions, build_scene
from .schedule import StepClock
from .settings import PlanLike, SimSettings


@functools.lru_cache(maxsize=16)
def scene_for(robot: Robot, options: SceneOptions) -> Scene:
    """The compiled scene for a robot and options, built once and reused."""
    return build_scene(robot, options)


@dataclass
class ThrowSetup:
    """What one throw runs on.

    Attributes:
        scene: the compiled scene. model: its private copy, the perturbation applied.
        gripper: the gripper controller. sensor: the arm's joint sensor.
        controller: the release controller. open_time: when it opens [s], if known in advance.
        motion: the grasp frame's planned motion at release. delay: the delay the compensated
            controller subtracts [s] (NaN for the seed's). rig_push: (3,) the sideways exit
            velocity the release rig measured [m/s] (NaN unless it measured the delay).
    """

    scene: Scene
    model: mujoco.MjModel
    gripper: Gripper
    sensor: JointSensor
    controller: ReleaseController
    open_time: float | None
    motion: GraspMotion
    delay: float
    rig_push: np.ndarray


def set_up(plan: PlanLike, settings: SimSettings, open_at: float | None) -> ThrowSetup:
    """The cell of one throw: scene, perturbed model, gripper, sensor and release controller.

    ``open_at`` [s]: open then, whatever the controller would say (see :func:`tossopt.sim.simulate`).
    """
    robot = plan.robot
    options = settings.scene_options or SceneOptions.for_robot(robot)
    if options.timestep != settings.dt or options.fine_timestep != settings.release_dt:
        options = dataclasses.replace(options, timestep=settings.dt, fine_timestep=settings.release_dt)
    scene = scene_for(robot, options)
    gripper_period = settings.gripper_period
    if gripper_period is None:
        gripper_period = 0.05 if settings.release == "seed" else 0.0
    base = settings.gripper_settings or GripperSettings.from_robot_facts(robot.gripper)
    gripper_settings = dataclasses.replace(base, command_period=gripper_period)
    model = scene.private_model()
    perturbation = settings.perturbation
    perturbation.apply(scene, model)
    delay_error = perturbation.opening_delay
    if open_at is not None:
        gripper_settings = dataclasses.replace(gripper_settings, command_period=0.0)
    late = settings.release == "seed" and open_at is None and delay_error > 0
    gripper = Gripper(scene, gripper_settings, model, latency=delay_error if late else 0.0)
    sensor = JointSensor(perturbation)
    trajectory = plan.trajectory
    release_time = float(plan.release.time)
    motion = grasp_motion(robot, *trajectory.at(min(max(release_time, 0.0), trajectory.duration)))
    delay = math.nan
    rig_push = np.full(3, math.nan)
    controller: ReleaseController
    open_time: float | None = None
    fine = settings.release_dt
    if settings.release == "compensated":
        if settings.opening_delay_s is None:
            timing = release_timing(scene, motion, dataclasses.replace(gripper_settings, command_period=0.0), fine)
            delay, rig_push = timing.delay, np.asarray(timing.push)
        else:
            delay = float(settings.opening_delay_s)
        # The real gripper starts ``delay_error`` after the command the controller gives.
        controller = CompensatedRelease(release_time + delay_error, delay, fine)
        open_time = controller.open_time
    elif open_at is not None:
        controller = CompensatedRelease(open_at, 0.0, fine)
        open_time = controller.open_time
    else:
        planned_v = np.asarray(plan.release.velocity, dtype=float)
        controller = LaunchAngleRelease.for_trajectory(robot, trajectory, planned_v,
                                                       math.radians(settings.threshold_deg))
    return ThrowSetup(scene, model, gripper, sensor, controller, open_time, motion, delay, rig_push)


@dataclass(frozen=True)
class Recording:
    """What was recorded at each of the M steps taken (the state at the start of each step).

    Attributes:
        times: (M,) [s]. ball_positions, ball_velocities: (M, 3) [m], [m/s].
        joint_positions, joint_velocities, joint_references: (M, 7) [rad], [rad/s], [rad].
        joint_torques, commanded_torques: (M, 7) applied and before clipping [N·m].
        finger_positions: (M, 2) [m]. finger_contact, robot_contact: (M,) after each step.
        separation: the step after which the ball first touched no finger once the fingers
            opened, or None. friction_use: the largest share of the grip's friction the held
            ball needed during the throw.
    """

    times: np.ndarray
    ball_positions: np.ndarray
    ball_velocities: np.ndarray
    joint_positions: np.ndarray
    joint_velocities: np.ndarray
    joint_references: np.ndarray
    joint_torques: np.ndarray
    commanded_torques: np.ndarray
    finger_positions: np.ndarray
    finger_contact: np.ndarray
    robot_contact: np.ndarray
    separation: int | None
    friction_use: float


@dataclass
class ContactLog:
    """The ball's contacts after each step of a throw, when it separated from the fingers, and
    whether the throw may end (shared by every engine's step loop)."""

    finger: list[bool] = field(default_factory=list)
    robot: list[bool] = field(default_factory=list)
    separation: int | None = None
    """The step after which the ball first touched no finger once the fingers opened."""
    last_contact: float = -math.inf

    def add(self, k: int, t: float, on_finger: bool, other: bool, opened: bool) -> None:
        """Step ``k`` at ``t`` [s]: the ball touches a finger / another robot part; the fingers opened."""
        self.finger.append(on_finger)
        self.robot.append(on_finger or other)
        if on_finger or other:
            self.last_contact = t
        if self.separation is None and opened and not on_finger:
            self.separation = k

    def done(self, t: float, duration: float, hold: float) -> bool:
        """Whether the motion has ended and the ball has been clear of the robot for ``hold`` [s]."""
        return t >= duration and self.separation is not None and t - self.last_contact >= hold - 1e-9


def step_through(plan: PlanLike, settings: SimSettings, setup: ThrowSetup, clock: StepClock) -> Recording:
    """Settle, throw and hold: every step, the release controller, the gripper, the arm and MuJoCo."""
    scene, model, gripper, sensor, controller = setup.scene, setup.model, setup.gripper, setup.sensor, setup.controller
    perturbation = settings.perturbation
    trajectory = plan.trajectory
    arm = ArmController(scene, settings.gains)
    data = mujoco.MjData(model)
    scene.place(data, trajectory.at(0.0)[0])
    perturbation.place_ball(scene, model, data)
    gripper.grip(data)
    bq, bv = scene.ball_qpos, scene.ball_dof
    rec_t: list[float] = []
    rec: dict[str, list[np.ndarray]] = {k: [] for k in ("ball_p", "ball_v", "q", "dq", "q_ref", "tau", "cmd",
                                                      "fingers")}
    contacts = ContactLog()
    friction_use = 0.0
    k = 0
    while k < len(clock.times) - 1:
        t = float(clock.times[k])
        q = data.qpos[scene.arm_qpos].copy()
        dq = data.qvel[scene.arm_dof].copy()
        rec_t.append(t)
        rec["q"].append(q)
        rec["dq"].append(dq)
        rec["q_ref"].append(clock.q_ref[k])
        rec["ball_p"].append(data.qpos[bq : bq + 3].copy())
        rec["ball_v"].append(data.qvel[bv : bv + 3].copy())
        rec["fingers"].append(data.qpos[scene.finger_qpos].copy())
        q_seen, dq_seen = sensor.read(q, dq)
        if gripper.requested_at is None and t >= -1e-12 and controller.should_open(t, q_seen, dq_seen):
            gripper.request_open(t)
            command = gripper.command_time
            if not clock.refined and command is not None:
                clock.refine(k, command)  # fine steps from here on around the actual open command
        gripper.update(t, data)
        times, dq_mid = clock.times, clock.dq_mid
        h = float(times[k + 1] - t)
        # Semi-implicit Euler: the measured velocity is the mean over the step just taken (the
        # reference's at its midpoint), the position the one at t. Track the reference in that
        # sense, so that the feedback does not fight a half-step lead of the positions (which
        # cost ~3 mm/s of release speed, and jumps when the step changes).
        v_before = dq_mid[k - 1] if k > 0 else clock.dq_ref[0]
        rec["tau"].append(arm.apply(data, clock.q_ref[k], v_before, (dq_mid[k] - v_before) / h,
                                    holding=contacts.separation is None,
                                    measured=(q_seen, dq_seen) if perturbation.noisy else None))
        rec["cmd"].append(arm.last_command)
        model.opt.timestep = float(times[k + 1] - t)
        mujoco.mj_step(model, data)
        # From the start of the throw: while settling the grip is still building up.
        use = gripper.check_stiction(t, data) if t >= 0.0 else math.nan
        if math.isfinite(use):
            friction_use = max(friction_use, use)
        contacts.add(k, t, *scene.ball_touches(data), opened=gripper.opened_at is not None)
        k += 1
        if contacts.done(t, trajectory.duration, settings.hold):
            break
    return Recording(
        times=np.array(rec_t), ball_positions=np.array(rec["ball_p"]), ball_velocities=np.array(rec["ball_v"]),
        joint_positions=np.array(rec["q"]), joint_velocities=np.array(rec["dq"]),
        joint_references=np.array(rec["q_ref"]), joint_torques=np.array(rec["tau"]),
        commanded_torques=np.array(rec["cmd"]), finger_positions=np.array(rec["fingers"]),
        finger_contact=np.array(contacts.finger), robot_contact=np.array(contacts.robot),
        separation=contacts.separation, friction_use=friction_use)
