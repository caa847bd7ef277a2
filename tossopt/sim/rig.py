"""The release rig: the throw without the throw, to measure how the ball leaves the opening fingers.

The same scene, gripper controller and grip as a throw, the gripper fixed in space, and on the
ball and the fingers the inertial forces they feel in the grasp frame at release
(:class:`~tossopt.sim.grasp.GraspMotion`). After the open command the rig reads the *effective*
release delay from the velocity the ball leaves with (:class:`ReleaseTiming`): what the
compensated release controller subtracts (:func:`tossopt.sim.delays.measure_release`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import mujoco
import numpy as np

from ..errors import InvalidRequest, SimulationFailed
from ..validation import finite_number
from .control import ArmController
from .grasp import GraspMotion, vector_text
from .gripper import Gripper, GripperSettings
from .scene import Scene, rest_configuration


def check_rig_arguments(scene: Scene, q: np.ndarray | None, settle: float, max_time: float,
                        release_dt: float | None, settings: GripperSettings | None) -> np.ndarray:
    """Check the arguments of a rig measurement; returns ``q`` (nq,) [rad].

    Raises:
        InvalidRequest: arguments of the wrong type, shape or range.
    """
    if not isinstance(scene, Scene):
        raise InvalidRequest(f"scene must be a tossopt.sim.Scene (build_scene(robot)), got {type(scene).__name__}")
    if settings is not None and not isinstance(settings, GripperSettings):
        raise InvalidRequest(f"settings must be a GripperSettings or None, got {type(settings).__name__}")
    for name, value, high in (("settle", settle, 10.0), ("max_time", max_time, 10.0)):
        number = finite_number(value, name, expected="a number [s]")
        if not 0 < number <= high:
            raise InvalidRequest(f"{name} must be above 0 and at most {high:g} s, got {number:g}")
    if release_dt is not None:
        step = finite_number(release_dt, "release_dt", expected="a number [s]")
        if not 1e-6 <= step <= scene.timestep:
            raise InvalidRequest(f"release_dt must lie in [1e-06, {scene.timestep:g}] s (at most the scene's "
                                 f"step), got {step:g}")
    try:
        n = scene.robot.nq
        joints = rest_configuration(scene.robot) if q is None else np.asarray(q, dtype=float).reshape(n)
    except (TypeError, ValueError) as exc:
        raise InvalidRequest(f"q must be {scene.robot.nq} joint positions [rad], got {q!r}") from exc
    if not np.all(np.isfinite(joints)):
        raise InvalidRequest(f"q must be finite, got {joints.tolist()}")
    return joints


@dataclass(frozen=True)
class ReleaseTiming:
    """What the release rig measured for one load on the ball.

    After the open command the grip force collapses, the fingers back off the ball at their
    5 m/s² and, for a few milliseconds, the ball is held only by light, sliding contact. What
    the throw cares about is not when that contact ends but when the ball stopped moving with
    the gripper: ``delay`` is the instant a sharp release would have to happen to send the
    ball out with the velocity it really leaves with. With the load ``a`` (the ball's
    acceleration relative to the gripper once free) and the exit velocity ``u`` relative to
    the gripper at the first contact-free instant ``t_free``, ``delay = t_free − u·â/|a|``,
    measured from the open command.

    Attributes:
        delay: effective release delay [s] (``separation`` if the load is below 1 m/s²).
        separation: open command → first instant without ball–finger contact [s].
        exit_velocity: (3,) ball velocity relative to the gripper at ``t_free``, grasp frame [m/s].
        push: (3,) the part of ``exit_velocity`` across the load: what the fingers added
            sideways, which no timing can compensate [m/s].
        exit_offset: (3,) ball centre relative to the grasp frame at ``t_free`` [m].
        load: (3,) the load, grasp frame [m/s²].
        timestep: the rig's step around the release [s].
    """

    delay: float
    separation: float
    exit_velocity: np.ndarray
    push: np.ndarray
    exit_offset: np.ndarray
    load: np.ndarray
    timestep: float

    def __post_init__(self) -> None:
        for name in ("exit_velocity", "push", "exit_offset", "load"):
            array = np.array(getattr(self, name), dtype=float)
            array.setflags(write=False)
            object.__setattr__(self, name, array)

    def __repr__(self) -> str:
        return (f"ReleaseTiming(delay {1e3 * self.delay:.2f} ms, separation {1e3 * self.separation:.2f} ms, "
                f"sideways push {1e3 * float(np.linalg.norm(self.push)):.1f} mm/s, load {vector_text(self.load)} m/s², "
                f"step {1e3 * self.timestep:g} ms)")


@dataclass(frozen=True)
class RigRun:
    """One run of the release rig: what it measured at the release, and while opening and holding.

    Attributes:
        timing: the :class:`ReleaseTiming`. one_centimetre: open command → fingers 1 cm more open [s]
            (NaN unless asked for). grip_force: finger servo force while holding, per finger [N].
        held_drift: how far the ball moved relative to the gripper while held [m].
    """

    timing: ReleaseTiming
    one_centimetre: float
    grip_force: float
    held_drift: float


def run_rig(scene: Scene, q: np.ndarray, motion: GraspMotion, settle: float, settings: GripperSettings,
            release_dt: float, max_time: float, pre_window: float = 0.005,
            one_centimetre: bool = False) -> RigRun:
    """The release rig: the gripper held still at ``q``; the ball and the fingers feel the
    inertial forces of the grasp frame's ``motion`` (see :class:`GraspMotion`).

    The grip settles for ``settle`` seconds at the scene's step, then from ``pre_window`` before
    the open command the rig steps at ``release_dt``, as a throw does; with ``one_centimetre`` it
    also waits until the fingers have opened 1 cm more.

    Raises:
        SimulationFailed: the ball has not left the fingers within ``max_time`` of the command.
    """
    model = scene.private_model()
    data = mujoco.MjData(model)
    scene.place(data, q)
    gripper = Gripper(scene, dataclasses.replace(settings, command_period=0.0), model)
    gripper.grip(data)
    rotation = data.site_xmat[scene.ball_site].reshape(3, 3).copy()
    origin = data.site_xpos[scene.ball_site].copy()
    load = motion.load
    ball_body = int(model.geom_bodyid[scene.ball_geom])
    bodies = [ball_body] + [int(model.jnt_bodyid[model.dof_jntid[d]]) for d in scene.finger_dof]
    masses = model.body_mass[bodies].copy()

    def apply_load() -> None:
        # Net of the world's gravity, which MuJoCo adds itself; the fixture carries no extra load.
        for body, mass in zip(bodies, masses):
            r = rotation.T @ (data.xipos[body] - origin)
            u = rotation.T @ data.qvel[scene.ball_dof : scene.ball_dof + 3] if body == ball_body else np.zeros(3)
            data.xfrc_applied[body, :3] = mass * (rotation @ motion.relative_acceleration(r, u)
                                                  - model.opt.gravity)

    q = np.array(q, dtype=float)
    arm = ArmController(scene)
    zeros = np.zeros(scene.robot.nq)
    finger_open0 = 0.0
    grip_force = math.nan
    drift = 0.0
    offset0 = ball_in_gripper(scene, data)
    t_cmd = math.nan
    t_sep: float | None = None
    t_cm: float | None = None
    timing: ReleaseTiming | None = None
    coarse = scene.timestep
    # Coarse steps while the grip settles, then fine ones from ``pre_window`` before the command,
    # as in a throw.
    n_fine_pre = math.ceil(pre_window / release_dt - 1e-9)
    n_coarse = max(1, math.ceil((settle - n_fine_pre * release_dt) / coarse - 1e-9))
    t_window = n_coarse * coarse
    n_settle = n_coarse + n_fine_pre
    n_release = round(max_time / release_dt)
    for k in range(n_settle + n_release):
        if k < n_coarse:
            t, h = k * coarse, coarse
        else:
            t, h = t_window + (k - n_coarse) * release_dt, release_dt
        if k == n_settle:
            t_cmd = t
            gripper.request_open(t)
            finger_open0 = float(np.mean(data.qpos[scene.finger_qpos]))
            grip_force = float(np.mean(np.abs(data.actuator_force[scene.finger_actuators])))
        gripper.update(t, data)
        apply_load()
        arm.apply(data, q, zeros, zeros, holding=True)
        model.opt.timestep = h
        ball_v = data.qvel[scene.ball_dof : scene.ball_dof + 3].copy()
        offset = ball_in_gripper(scene, data)
        mujoco.mj_step(model, data)
        # The fixture: the arm, held by its controller against its weight, does not move at all.
        data.qpos[scene.arm_qpos] = q
        data.qvel[scene.arm_dof] = 0.0
        on_finger, other = scene.ball_touches(data)
        if k < n_settle:
            drift = max(drift, float(np.linalg.norm(offset - offset0)))
            continue
        if t_sep is None and not (on_finger or other):
            # The step from t ran without contact: the state at t is the exit state.
            t_sep = t - t_cmd
            u = rotation.T @ ball_v
            norm = float(np.linalg.norm(load))
            if norm >= 1.0:
                along = float(u @ load) / norm
                delay = t_sep - along / norm
                push = u - along * load / norm
            else:
                delay, push = t_sep, u
            timing = ReleaseTiming(delay=delay, separation=t_sep, exit_velocity=u, push=push,
                                   exit_offset=offset, load=load, timestep=release_dt)
        if t_cm is None and np.mean(data.qpos[scene.finger_qpos]) >= finger_open0 + 0.01:
            t_cm = t + h - t_cmd
        if timing is not None and (t_cm is not None or not one_centimetre):
            return RigRun(timing, math.nan if t_cm is None else t_cm, grip_force, drift)
    raise SimulationFailed(f"the gripper did not release the ball within {max_time} s of the open command "
                           f"(load {np.round(load, 2).tolist()} m/s² in the grasp frame): the fingers could not "
                           f"open, or the load holds the ball against a finger; give a longer max_time or check "
                           f"the gripper settings")


def ball_in_gripper(scene: Scene, data: mujoco.MjData) -> np.ndarray:
    """The ball centre relative to the grasp site, in the site's frame [m].

    Positions and site frames must be of the same instant: call it before ``mj_step`` (which
    leaves ``qpos`` one step ahead of ``site_xpos``) or after ``mj_forward``.
    """
    rotation = data.site_xmat[scene.ball_site].reshape(3, 3)
    offset = data.qpos[scene.ball_qpos : scene.ball_qpos + 3] - data.site_xpos[scene.ball_site]
    return np.asarray(rotation.T @ offset)
