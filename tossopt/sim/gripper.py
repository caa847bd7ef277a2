"""The WSG 50-like gripper: a grip command, a speed- and acceleration-limited opening, its delay.

The fingers are MuJoCo position servos limited to 40 N (see :mod:`tossopt.sim.scene`). The
servo cannot limit speed, so the gripper controller moves the servo set-point along a
trapezoidal profile: from the fingers' measured position, at most ``max_acceleration``
(5 m/s²) up to ``max_speed`` (0.42 m/s), to fully open. The grip command puts the set-point
``squeeze`` metres inside the ball, so the servo pushes with its full force limit; with a private
model (:meth:`Scene.private_model`) the grip also engages the scene's grip lock (stiction),
which lets go when the opening starts.

:func:`measure_release` measures, in a rig built from the same scene, the *effective* release
delay for one release: the gripper held still, the ball and fingers loaded with the inertial
forces of the planned release (:class:`GraspMotion`), the open command given, and the delay
read from the velocity the ball leaves with (:class:`ReleaseTiming`). It is what the
compensated release controller subtracts. :func:`measure_opening_delay` is the same rig with a
plain pull, and also times how long the fingers take to open by 1 cm.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass

import mujoco
import numpy as np

from ..ballistics import GRAVITY
from ..errors import InvalidRequest, SimulationFailed
from ..validation import finite_number
from .control import ArmController
from .scene import Scene


def _triple(values: np.ndarray) -> str:
    return "(" + ", ".join(f"{round(float(v), 2) + 0.0:.2f}" for v in values) + ")"


def _rig_arguments(scene: Scene, q: np.ndarray | None, settle: float, max_time: float,
                   release_dt: float | None, settings: GripperSettings | None) -> np.ndarray:
    """Check a rig's arguments; returns ``q`` (7,) [rad]."""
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
        joints = np.zeros(7) if q is None else np.asarray(q, dtype=float).reshape(7)
    except (TypeError, ValueError) as exc:
        raise InvalidRequest(f"q must be 7 joint positions [rad], got {q!r}") from exc
    if not np.all(np.isfinite(joints)):
        raise InvalidRequest(f"q must be finite, got {joints.tolist()}")
    return joints


@dataclass(frozen=True)
class GripperSettings:
    """Motion limits and grip of the gripper controller.

    Attributes:
        max_speed: finger speed limit [m/s] (WSG 50: 0.42).
        max_acceleration: finger acceleration limit [m/s²] (WSG 50: 5).
        open_position: finger joint value when fully open [m] (the 55 mm stroke per finger).
        squeeze: how far inside the ball surface the grip set-point lies [m]; with the servo's
            stiffness it must ask for more than the force limit so the grip saturates at it.
        command_period: the gripper accepts commands only on this clock [s]; 0 for every step.
            The seed's Drake gripper took commands at 20 Hz (0.05 s).
    """

    max_speed: float = 0.42
    max_acceleration: float = 5.0
    open_position: float = 0.055
    squeeze: float = 0.03
    command_period: float = 0.0

    def __post_init__(self) -> None:
        units = {"max_speed": "[m/s]", "max_acceleration": "[m/s²]", "open_position": "[m]", "squeeze": "[m]",
                 "command_period": "[s]"}
        for name, unit in units.items():
            value = finite_number(getattr(self, name), f"gripper {name}", expected=f"a number {unit}")
            if value < 0 or (value == 0 and name != "command_period"):
                allowed = "0 or more" if name == "command_period" else "positive"
                raise InvalidRequest(f"gripper {name} must be {allowed} {unit}, got {value:g}")
            object.__setattr__(self, name, value)

    @classmethod
    def from_robot_facts(cls, gripper: dict[str, float], *, command_period: float = 0.0) -> GripperSettings:
        """Settings from ``Robot.gripper`` (the facts in ``robots/limits.json``)."""
        return cls(
            max_speed=float(gripper["max_speed"]),
            max_acceleration=float(gripper["max_acceleration"]),
            open_position=float(gripper["stroke_per_finger"]),
            command_period=command_period,
        )

    def next_command_time(self, t: float) -> float:
        """The first gripper clock tick at or after ``t`` [s]."""
        if self.command_period == 0:
            return t
        return math.ceil(t / self.command_period - 1e-9) * self.command_period


def opening_profile(elapsed: float, start: float, settings: GripperSettings) -> tuple[float, float, float]:
    """Finger set-point ``elapsed`` [s] after an open command, starting at rest from ``start`` [m].

    A trapezoid: constant acceleration up to the speed limit, cruise, stop at ``open_position``
    (the stop is abrupt; the servo's damping absorbs it and the ball is long gone by then).

    Returns:
        Position [m], velocity [m/s] and acceleration [m/s²] of the set-point.
    """
    a, v = settings.max_acceleration, settings.max_speed
    t_ramp = v / a
    if elapsed <= 0:
        travel, speed, acc = 0.0, 0.0, 0.0
    elif elapsed < t_ramp:
        travel, speed, acc = 0.5 * a * elapsed**2, a * elapsed, a
    else:
        travel, speed, acc = 0.5 * v * t_ramp + v * (elapsed - t_ramp), v, 0.0
    if start + travel >= settings.open_position:
        return settings.open_position, 0.0, 0.0
    return start + travel, speed, acc


class Gripper:
    """The gripper controller: holds the grip until told to open, then runs the opening profile.

    Args:
        scene: the scene whose finger servos it drives.
        settings: motion limits; defaults to the robot's facts.
        model: the simulation's own model (:meth:`Scene.private_model`), needed to engage the
            grip lock; with the default (``scene.model``) the ball is held by contacts alone.
        latency: how long after its clock tick the opening really starts [s] (>= 0): a gripper
            slower than its controller believes (:class:`tossopt.sim.perturb.Perturbation`).
    """

    def __init__(self, scene: Scene, settings: GripperSettings | None = None,
                 model: mujoco.MjModel | None = None, latency: float = 0.0) -> None:
        if not latency >= 0 or not math.isfinite(latency):
            raise InvalidRequest(f"a gripper latency must be a finite number of seconds >= 0, got {latency}")
        self.scene = scene
        self.latency = float(latency)
        self.model = scene.model if model is None else model
        self.settings = settings or GripperSettings.from_robot_facts(scene.robot.gripper)
        self.grip_setpoint = scene.robot.ball.radius - self.settings.squeeze
        finger_body = scene.model.jnt_bodyid[scene.model.dof_jntid[scene.finger_dof[0]]]
        self.finger_mass = float(scene.model.body_mass[finger_body])
        self.requested_at: float | None = None
        self.opened_at: float | None = None
        self.slipped_at: float | None = None
        self._start = np.zeros(2)

    def __repr__(self) -> str:
        state = ("holding" if self.requested_at is None else
                 f"open requested at {self.requested_at:.4f} s" if self.opened_at is None else
                 f"opened at {self.opened_at:.4f} s")
        return (f"Gripper({self.scene.robot.name}, {self.settings.max_speed:g} m/s, "
                f"{self.settings.max_acceleration:g} m/s², {state})")

    @property
    def can_lock(self) -> bool:
        """Whether this gripper models stiction with the scene's grip lock."""
        return self.scene.grip_lock >= 0 and self.model is not self.scene.model

    def grip(self, data: mujoco.MjData) -> None:
        """Close on the ball (placed by :meth:`Scene.place`) and engage the grip lock if there is one."""
        data.ctrl[self.scene.finger_actuators] = self.grip_setpoint
        if self.can_lock:
            self.scene.set_grip_lock(self.model, data, True)

    def check_stiction(self, t: float, data: mujoco.MjData) -> float:
        """After a step: release the lock if the grip's friction could not have held the ball.

        Returns:
            The share of the available friction the ball needed (:meth:`Scene.grip_friction_use`),
            NaN when the lock is not engaged.
        """
        if not (self.can_lock and self.scene.grip_locked(data)):
            return math.nan
        use = self.scene.grip_friction_use(data, self.model)
        if use > 1.0:
            self.slipped_at = t
            self.scene.set_grip_lock(self.model, data, False)
        return use

    def request_open(self, t: float) -> None:
        """Ask the gripper to open at time ``t`` [s]; it acts on its next clock tick."""
        if self.requested_at is None:
            self.requested_at = t

    @property
    def command_time(self) -> float | None:
        """When the opening actually starts [s] (the clock tick after the request, plus any latency), or ``None``."""
        if self.requested_at is None:
            return None
        return self.settings.next_command_time(self.requested_at) + self.latency

    def update(self, t: float, data: mujoco.MjData) -> None:
        """Write the finger set-points for time ``t`` [s] into ``data.ctrl``."""
        start_time = self.command_time
        if start_time is None or t < start_time - 1e-9:
            data.ctrl[self.scene.finger_actuators] = self.grip_setpoint
            return
        if self.opened_at is None:
            self.opened_at = t
            self._start = np.array(data.qpos[self.scene.finger_qpos])
            # The grip lets go: from here only the contacts hold the ball.
            if self.can_lock:
                self.scene.set_grip_lock(self.model, data, False)
        elapsed = t - self.opened_at
        options = self.scene.options
        for k, actuator in enumerate(self.scene.finger_actuators):
            position, speed, acc = opening_profile(elapsed, self._start[k], self.settings)
            # A MuJoCo position servo damps the joint velocity, not the error's: shift the
            # set-point so the force is kp (r − q) + kv (ṙ − q̇) + m r̈ and the finger keeps to
            # its profile instead of lagging it by kv·ṙ/kp.
            data.ctrl[actuator] = position + (options.finger_kv * speed + self.finger_mass * acc) / options.finger_kp


@dataclass(frozen=True)
class OpeningDelay:
    """What the test rig measured.

    Attributes:
        separation: time from the open command until the ball touches neither finger [s].
        one_centimetre: time from the open command until the fingers have opened 1 cm more [s].
        grip_force: finger servo force while holding, per finger [N].
        held_drift: how far the ball moved relative to the gripper while held [m].
        effective: the effective release delay [s] (see :class:`ReleaseTiming`) under the rig's pull.
    """

    separation: float
    one_centimetre: float
    grip_force: float
    held_drift: float
    effective: float = math.nan

    def __repr__(self) -> str:
        return (f"OpeningDelay(separation {1e3 * self.separation:.2f} ms, effective {1e3 * self.effective:.2f} ms, "
                f"1 cm open after {1e3 * self.one_centimetre:.1f} ms, grip {self.grip_force:.1f} N, "
                f"held drift {1e3 * self.held_drift:.3f} mm)")


@dataclass(frozen=True)
class GraspMotion:
    """How the grasp frame moves at the release instant, in its own axes (x finger normal, y out of the palm).

    Seen from the grasp frame, a body at ``r`` moving at ``u`` relative to it accelerates at
    ``load − α × r − ω × (ω × r) − 2 ω × u`` plus what the contacts do: the release rig applies
    exactly that to the ball and the fingers.

    Attributes:
        load: (3,) gravity less the frame origin's acceleration [m/s²]: the ball's acceleration
            relative to the gripper just after a sharp release.
        angular_velocity: (3,) ω [rad/s]. angular_acceleration: (3,) α [rad/s²].
    """

    load: np.ndarray
    angular_velocity: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3))
    angular_acceleration: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3))

    def __post_init__(self) -> None:
        for name in ("load", "angular_velocity", "angular_acceleration"):
            value = getattr(self, name)
            try:
                array = np.array(value, dtype=float).reshape(3)
            except (TypeError, ValueError) as exc:
                raise InvalidRequest(f"GraspMotion {name} must be 3 numbers, got {value!r}") from exc
            if not np.all(np.isfinite(array)):
                raise InvalidRequest(f"GraspMotion {name} must be finite, got {array.tolist()}")
            array.setflags(write=False)
            object.__setattr__(self, name, array)

    def __repr__(self) -> str:
        return (f"GraspMotion(load={_triple(self.load)} m/s², angular_velocity={_triple(self.angular_velocity)} "
                f"rad/s, angular_acceleration={_triple(self.angular_acceleration)} rad/s²)")

    def relative_acceleration(self, r: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Acceleration [m/s²] relative to the frame of a free point at ``r`` [m] moving at ``u`` [m/s]."""
        w, a = self.angular_velocity, self.angular_acceleration
        return np.asarray(self.load - np.cross(a, r) - np.cross(w, np.cross(w, r)) - 2.0 * np.cross(w, u))

    def key(self) -> tuple[float, ...]:
        """Rounded values (0.01 in SI units), for caching."""
        values = np.concatenate([self.load, self.angular_velocity, self.angular_acceleration])
        return tuple(float(v) for v in np.round(values, 2))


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
                f"sideways push {1e3 * float(np.linalg.norm(self.push)):.1f} mm/s, load {_triple(self.load)} m/s², "
                f"step {1e3 * self.timestep:g} ms)")


@dataclass(frozen=True)
class _RigRun:
    timing: ReleaseTiming
    one_centimetre: float
    grip_force: float
    held_drift: float


def _run_rig(scene: Scene, q: np.ndarray, motion: GraspMotion, settle: float, settings: GripperSettings,
             release_dt: float, max_time: float, pre_window: float = 0.005,
             one_centimetre: bool = False) -> _RigRun:
    """The release rig: the gripper held still at ``q``; the ball and the fingers feel the
    inertial forces of the grasp frame's ``motion`` (see :class:`GraspMotion`)."""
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
    zeros = np.zeros(7)
    finger_open0 = 0.0
    grip_force = math.nan
    drift = 0.0
    offset0 = _ball_in_gripper(scene, data)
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
        offset = _ball_in_gripper(scene, data)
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
            return _RigRun(timing, math.nan if t_cm is None else t_cm, grip_force, drift)
    raise SimulationFailed(f"the gripper did not release the ball within {max_time} s of the open command "
                           f"(load {np.round(load, 2).tolist()} m/s² in the grasp frame): the fingers could not "
                           f"open, or the load holds the ball against a finger; give a longer max_time or check "
                           f"the gripper settings")


def measure_release(
    scene: Scene,
    motion: GraspMotion | np.ndarray,
    *,
    q: np.ndarray | None = None,
    settle: float = 0.1,
    settings: GripperSettings | None = None,
    release_dt: float = 1e-4,
    max_time: float = 0.5,
) -> ReleaseTiming:
    """Measure the effective release delay of the gripper for one release, in a rig.

    The rig is the throw without the throw: the same scene, gripper controller and grip, the
    gripper fixed in space at ``q``, and on the ball and the fingers the inertial forces they
    feel in the grasp frame at release (``motion``: for a throw, :func:`tossopt.sim.grasp_motion`
    of the planned release state). The grip settles for ``settle`` seconds at the scene's step;
    the open command is given on a step boundary and the release runs at ``release_dt``, as in
    :func:`tossopt.sim.simulate`.

    Args:
        scene: the scene to measure in.
        motion: the grasp frame's motion at release, or just its (3,) load [m/s²] (a frame
            that does not turn).
        q: (7,) arm configuration of the fixture [rad]; default the zero configuration.
        settle: grip time before the command [s].
        settings: gripper settings (a ``command_period`` is ignored).
        release_dt: physics step around the open command [s].
        max_time: give up this long after the command [s].

    Returns:
        The :class:`ReleaseTiming`.

    Raises:
        InvalidRequest: arguments of the wrong type, shape or range.
        SimulationFailed: (a ``RuntimeError`` too) if the ball has not left the fingers within
            ``max_time``.
    """
    q = _rig_arguments(scene, q, settle, max_time, release_dt, settings)
    base = settings or GripperSettings.from_robot_facts(scene.robot.gripper)
    if not isinstance(motion, GraspMotion):
        motion = GraspMotion(load=motion)
    return _run_rig(scene, q, motion, settle, base, release_dt, max_time).timing


@functools.lru_cache(maxsize=4096)
def _cached_release(scene: Scene, key: tuple[float, ...], settings: GripperSettings,
                    release_dt: float) -> ReleaseTiming:
    motion = GraspMotion(np.array(key[0:3]), np.array(key[3:6]), np.array(key[6:9]))
    return measure_release(scene, motion, settings=settings, release_dt=release_dt)


def release_timing(scene: Scene, motion: GraspMotion, settings: GripperSettings | None = None,
                   release_dt: float = 1e-4) -> ReleaseTiming:
    """:func:`measure_release`, cached per scene, settings and motion (rounded: :meth:`GraspMotion.key`)."""
    base = settings or GripperSettings.from_robot_facts(scene.robot.gripper)
    return _cached_release(scene, motion.key(), dataclasses.replace(base, command_period=0.0), float(release_dt))


def measure_opening_delay(
    scene: Scene,
    q: np.ndarray | None = None,
    *,
    settle: float = 0.3,
    settings: GripperSettings | None = None,
    max_time: float = 1.0,
    pull: float | None = None,
    release_dt: float | None = None,
) -> OpeningDelay:
    """Measure the gripper's opening delay in a rig: the gripper held still at ``q``, the ball gripped.

    The rig of :func:`measure_release` with a pull of ``pull`` along the grasp frame's +y axis
    (out through the open end of the grasp, the way a planned release sends the ball) in place
    of the ball's weight; ``pull=0`` leaves the world's gravity on it instead.

    Args:
        scene: the scene to measure in (its contact and servo settings are what is measured).
        q: (7,) arm configuration [rad]; default: the zero configuration (arm straight up).
        settle: grip time before the command [s].
        settings: gripper settings (a ``command_period`` is ignored: the command is on a tick).
        max_time: give up this long after the command [s].
        pull: acceleration [m/s²] pulling the ball out along the gripper's +y axis; default
            g (9.81). ``0`` keeps the world's gravity unchanged.
        release_dt: step after the command [s]; default the scene's.

    Returns:
        The measured :class:`OpeningDelay`.

    Raises:
        InvalidRequest: arguments of the wrong type, shape or range.
        SimulationFailed: (a ``RuntimeError`` too) if the ball does not separate or the fingers do
            not open within ``max_time``.
    """
    q = _rig_arguments(scene, q, settle, max_time, release_dt, settings)
    base = settings or GripperSettings.from_robot_facts(scene.robot.gripper)
    pull = GRAVITY if pull is None else finite_number(pull, "pull", expected="a number [m/s²]")
    if not 0 <= pull <= 100 * GRAVITY:
        raise InvalidRequest(f"pull must lie in [0, {100 * GRAVITY:g}] m/s², got {pull:g}")
    if pull > 0:
        load = np.array([0.0, pull, 0.0])
    else:
        data = scene.make_data()
        scene.place(data, q)
        load = data.site_xmat[scene.ball_site].reshape(3, 3).T @ scene.model.opt.gravity
    run = _run_rig(scene, q, GraspMotion(load), settle, base, release_dt or scene.timestep, max_time,
                   one_centimetre=True)
    return OpeningDelay(separation=run.timing.separation, one_centimetre=run.one_centimetre,
                        grip_force=run.grip_force, held_drift=run.held_drift, effective=run.timing.delay)


@functools.lru_cache(maxsize=64)
def _cached_delay(scene: Scene, q_key: tuple[float, ...], settings: GripperSettings | None) -> OpeningDelay:
    return measure_opening_delay(scene, np.array(q_key), settings=settings)


def opening_delay(scene: Scene, q: np.ndarray | None = None,
                  settings: GripperSettings | None = None) -> OpeningDelay:
    """:func:`measure_opening_delay` in the default rig, cached per scene, configuration and settings."""
    key = tuple(np.round(np.zeros(7) if q is None else np.asarray(q, float), 6))
    return _cached_delay(scene, key, settings)


def _ball_in_gripper(scene: Scene, data: mujoco.MjData) -> np.ndarray:
    """The ball centre relative to the grasp site, in the site's frame [m].

    Positions and site frames must be of the same instant: call it before ``mj_step`` (which
    leaves ``qpos`` one step ahead of ``site_xpos``) or after ``mj_forward``.
    """
    rotation = data.site_xmat[scene.ball_site].reshape(3, 3)
    offset = data.qpos[scene.ball_qpos : scene.ball_qpos + 3] - data.site_xpos[scene.ball_site]
    return np.asarray(rotation.T @ offset)
