"""The gripper's delays, measured in the release rig (:mod:`tossopt.sim.rig`) and cached.

:func:`measure_release` measures, in a rig built from the same scene, the *effective* release
delay for one release: the gripper held still, the ball and fingers loaded with the inertial
forces of the planned release (:class:`~tossopt.sim.grasp.GraspMotion`), the open command given,
and the delay read from the velocity the ball leaves with (:class:`~tossopt.sim.rig.ReleaseTiming`).
It is what the compensated release controller subtracts. :func:`measure_opening_delay` is the
same rig with a plain pull, and also times how long the fingers take to open by 1 cm.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass

import numpy as np

from ..ballistics import GRAVITY
from ..errors import InvalidRequest
from ..validation import finite_number
from .grasp import GraspMotion
from .gripper import GripperSettings
from .rig import ReleaseTiming, check_rig_arguments, run_rig
from .scene import Scene, rest_configuration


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
        q: (nq,) arm configuration of the fixture [rad]; default :func:`~tossopt.sim.scene.rest_configuration`.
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
    q = check_rig_arguments(scene, q, settle, max_time, release_dt, settings)
    base = settings or GripperSettings.from_robot_facts(scene.robot.gripper)
    if not isinstance(motion, GraspMotion):
        motion = GraspMotion(load=motion)
    return run_rig(scene, q, motion, settle, base, release_dt, max_time).timing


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
        q: (nq,) arm configuration [rad]; default :func:`~tossopt.sim.scene.rest_configuration`.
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
    q = check_rig_arguments(scene, q, settle, max_time, release_dt, settings)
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
    run = run_rig(scene, q, GraspMotion(load), settle, base, release_dt or scene.timestep, max_time,
                   one_centimetre=True)
    return OpeningDelay(separation=run.timing.separation, one_centimetre=run.one_centimetre,
                        grip_force=run.grip_force, held_drift=run.held_drift, effective=run.timing.delay)


@functools.lru_cache(maxsize=64)
def _cached_delay(scene: Scene, q_key: tuple[float, ...], settings: GripperSettings | None) -> OpeningDelay:
    return measure_opening_delay(scene, np.array(q_key), settings=settings)


def opening_delay(scene: Scene, q: np.ndarray | None = None,
                  settings: GripperSettings | None = None) -> OpeningDelay:
    """:func:`measure_opening_delay` in the default rig, cached per scene, configuration and settings."""
    key = tuple(np.round(rest_configuration(scene.robot) if q is None else np.asarray(q, float), 6))
    return _cached_delay(scene, key, settings)
