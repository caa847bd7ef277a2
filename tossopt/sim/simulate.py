"""``simulate(plan)``: settle, throw and fly a plan in MuJoCo, and measure it the seed's way.

Phases, on one clock whose zero is the start of the throw (so ``plan.release.time`` reads
directly on it):

1. settle (``t < 0``): the arm holds ``q_pre``, the fingers grip the ball (grip lock engaged,
   see :mod:`tossopt.sim.scene`);
2. throw (``0 <= t <= duration``): the arm tracks the plan at every physics step; the release
   controller commands the gripper open; ``separation_time`` is the first sample at which the
   ball touches neither finger after the command;
3. hold: the arm holds ``q_post`` until the ball has been clear of the robot for ``hold``
   seconds (at most ``max_hold``);
4. flight: from the ball's state just after its last contact with the robot, the path is the
   closed-form projectile (nothing but gravity acts on a free ball without drag; this is also
   what MuJoCo would integrate, less its first-order integration error), sampled on the same clock.

**Release window.** The step is ``dt`` except around the release, where it is ``release_dt``
(0.1 ms by default) from ``release_window[0]`` before the open command to ``release_window[1]``
after it. Two first-order errors of the 1 ms step matter at the release: a held ball's
velocity in semi-implicit Euler lags the grasp frame's by half a step of its acceleration
(~15 mm/s for the throw's ~30 m/s²), and the open command can only fall on a step. In the
window the step lands exactly on the compensated open instant and both errors shrink tenfold.
The arm and gripper controllers run at every step.

The landing is the seed's: the last sample at which the ball is still above the target height,
here interpolated linearly to the crossing; the approach angle is that of the ball's velocity
there. The heading error is measured from the robot's base, as the seed did.

The steps, each its own module: :func:`~tossopt.sim.settings.check_settings` (every setting
checked at once), :func:`~tossopt.sim.rollout.set_up` (the cell),
:class:`~tossopt.sim.schedule.StepClock` (the steps and the arm's reference),
:func:`~tossopt.sim.rollout.step_through` (settle, throw, hold) and
:func:`~tossopt.sim.measure.measure` (flight, landing, errors).
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any

from ..errors import InvalidRequest
from .control import ArmGains
from .gripper import GripperSettings
from .measure import measure
from .perturb import Perturbation
from .result import SimResult
from .rollout import set_up, step_through
from .scene import SceneOptions
from .schedule import StepClock
from .settings import RELEASE_MODES, PlanLike, SimSettings, check_settings

__all__ = ["ENGINES", "RELEASE_MODES", "run_throw", "simulate"]

ENGINES = ("mujoco", "drake")


def simulate(
    plan: PlanLike,
    *,
    release: str = "compensated",
    threshold_deg: float = 0.0,
    dt: float = 1e-3,
    settle: float = 0.3,
    hold: float = 0.05,
    max_hold: float = 1.0,
    gains: ArmGains | None = None,
    scene_options: SceneOptions | None = None,
    gripper_period: float | None = None,
    gripper_settings: GripperSettings | None = None,
    opening_delay_s: float | None = None,
    release_dt: float | None = 1e-4,
    release_window: tuple[float, float] = (0.005, 0.02),
    perturbation: Perturbation | None = None,
    engine: str = "mujoco",
    engine_options: Any = None,
) -> SimResult:
    """Simulate a plan in MuJoCo (or Drake) with a contact gripper and report where the ball lands.

    Args:
        plan: a :class:`tossopt.Plan` (or anything with its ``target``, ``approach_angle``,
            ``release``, ``trajectory`` and ``robot``).
        release: ``"compensated"`` (open early by the measured effective release delay so the
            ball leaves at the planned instant) or ``"seed"`` (the seed's launch-angle
            threshold controller).
        threshold_deg: the seed controller's threshold [deg] (the seed tried −3, 0, +3, +6).
        dt: physics and control step [s] outside the release window.
        settle: grip-and-hold time at ``q_pre`` before the throw [s].
        hold: how long the ball must be clear of the robot after the motion ends before the
            flight is taken over by the closed-form projectile [s].
        max_hold: stop simulating this long after the motion ends even if the ball is still in
            contact (then ``released`` is False) [s].
        gains: arm feedback gains; default :class:`ArmGains()`.
        scene_options: contact and servo settings; its ``timestep`` and ``fine_timestep`` are
            replaced by ``dt`` and ``release_dt``.
        gripper_period: gripper command clock [s]; default 0.05 s (the seed's 20 Hz) for
            ``release="seed"`` and 0 (every step) for ``"compensated"``.
        gripper_settings: finger motion limits and grip; default: the robot's gripper facts
            (0.42 m/s, 5 m/s²). Its ``command_period`` is replaced by ``gripper_period``.
        opening_delay_s: the delay the compensated controller subtracts [s]; default: measured
            by :func:`tossopt.sim.measure_release` on this scene, under this plan's
            release load (:func:`tossopt.sim.release_load`).
        release_dt: physics and control step in the release window [s]; ``None`` keeps ``dt``.
        release_window: how long before and after the open command the window lasts [s]
            (the ball normally leaves 1–4 ms after the command).
        perturbation: what the simulated cell does that the planner and controllers do not
            know (:class:`tossopt.sim.perturb.Perturbation`): a slower or faster gripper, another
            ball mass, an off-centre grasp, other friction, noisy joint sensors. The controllers
            keep their beliefs (the compensated delay is measured in the nominal rig). A gripper
            faster than the controller believes (negative delay) opens that long before the
            command; for the seed controller, whose command time is not known in advance, the
            throw is first run unperturbed in timing to find it. Default: none.
        engine: ``"mujoco"`` or ``"drake"`` (:mod:`tossopt.drake`, ``pip install 'tossopt[drake]'``:
            the same URDF, controllers and measurement in a Drake plant, whose single step is its
            ``DrakeSettings.time_step``, so ``dt`` and ``release_dt`` set only the flight's samples).
        engine_options: Drake's physics options, a :class:`tossopt.drake.DrakeSettings`; None for its default.

    Returns:
        A :class:`SimResult`.

    Raises:
        EngineUnavailable: ``engine="drake"`` without pydrake installed.
        InvalidRequest: (a ``ValueError`` too) for something that is not a plan, an unknown engine or release
            mode, settings of the wrong type, or times and thresholds that are not finite numbers
            (NumPy scalars are numbers) or lie outside their ranges: ``0 < dt <= 0.01`` s,
            ``1e-6 <= release_dt <= dt``, ``settle`` and ``max_hold`` at most 10 s,
            ``hold <= max_hold``, each side of ``release_window`` at most 0.1 s,
            ``0 <= gripper_period <= 1`` s, ``|threshold_deg| <= 45``, an ``opening_delay_s``
            that puts the open command within the motion (compensated release only), and at
            most :data:`~tossopt.sim.settings.MAX_STEPS` steps in all.
    """
    started = time.perf_counter()
    if not isinstance(engine, str) or engine not in ENGINES:
        raise InvalidRequest(f"engine must be one of {', '.join(map(repr, ENGINES))}, got {engine!r}")
    if engine == "mujoco" and engine_options is not None:
        raise InvalidRequest("engine_options are the Drake engine's: leave them out for engine='mujoco'")
    settings = check_settings(plan, release=release, threshold_deg=threshold_deg, dt=dt, settle=settle, hold=hold,
                              max_hold=max_hold, gains=gains, scene_options=scene_options,
                              gripper_period=gripper_period, gripper_settings=gripper_settings,
                              opening_delay_s=opening_delay_s, release_dt=release_dt, release_window=release_window,
                              perturbation=perturbation)
    open_at = None
    if settings.release == "seed" and settings.perturbation.opening_delay < 0:
        # A gripper faster than the controller believes acts before the command: find when the
        # controller commands (the arm's motion up to then does not depend on the gripper).
        dry_run = dataclasses.replace(settings,
                                      perturbation=dataclasses.replace(settings.perturbation, opening_delay=0.0))
        dry = run_throw(plan, dry_run, started, open_at=None, engine=engine, engine_options=engine_options)
        if not math.isfinite(dry.open_command_time):
            return dry
        open_at = max(dry.open_command_time + settings.perturbation.opening_delay, 0.0)
    return run_throw(plan, settings, started, open_at=open_at, engine=engine, engine_options=engine_options)


def run_throw(plan: PlanLike, settings: SimSettings, started: float, *, open_at: float | None,
              engine: str = "mujoco", engine_options: Any = None) -> SimResult:
    """:func:`simulate` after its settings are checked; ``open_at`` [s]: open then, whatever the controller says.

    ``started`` is the ``time.perf_counter()`` of the call, for the result's ``wall_time``.
    """
    if engine == "drake":
        from ..drake.engine import run_drake_throw
        return run_drake_throw(plan, settings, started, open_at=open_at, options=engine_options)
    setup = set_up(plan, settings, open_at)
    clock = StepClock(plan.trajectory, settings, setup.open_time)
    recording = step_through(plan, settings, setup, clock)
    return measure(plan, settings, setup, recording, started)
