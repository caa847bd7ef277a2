"""The release rig in the Drake cell: how the ball leaves the opening fingers, measured as in MuJoCo.

The compensated release controller opens early by the gripper's *effective release delay*,
measured for each plan in a rig built from the cell that throws (:mod:`tossopt.sim.rig`): the
gripper held still, the ball and fingers loaded with the inertial forces of the planned release,
the open command given and the delay read from the velocity the ball leaves with
(:class:`tossopt.sim.ReleaseTiming`). Here the same rig runs in the Drake cell: the arm's joints
locked, the same loads applied as external forces, the same gripper controller and the same
formula. The rig is part of the controller, not a fit: it measures the gripper it is given, as a
real cell would time its own gripper, and the throw's landing never enters it. Drake's compliant
pads let go of the ball later than MuJoCo's stiff ones, so its delay is its own.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import Any

import numpy as np

from ..errors import SimulationFailed
from ..sim.grasp import GraspMotion
from ..sim.gripper import GripperSettings
from ..sim.rig import ReleaseTiming
from .cell import DrakeCell
from .gripper import DrakeGripper
from .stepper import Stepper


def measure_release_drake(cell: DrakeCell, motion: GraspMotion, settings: GripperSettings, *,
                          q: np.ndarray | None = None, settle: float = 0.1, max_time: float = 0.5) -> ReleaseTiming:
    """The effective release delay of the Drake cell's gripper under ``motion``'s load.

    Args:
        cell: the Drake cell.
        motion: the grasp frame's motion at release (:func:`tossopt.sim.grasp_motion`).
        settings: the gripper's settings (a ``command_period`` is ignored).
        q: (n,) the fixture's arm configuration [rad]; default zero.
        settle: grip time before the open command [s].
        max_time: give up this long after the command [s].

    Raises:
        SimulationFailed: the ball has not left the fingers within ``max_time`` of the command.
    """
    from pydrake.multibody.math import SpatialForce
    from pydrake.multibody.plant import ExternallyAppliedSpatialForce

    n = len(cell.arm_joints)
    q = np.zeros(n) if q is None else np.asarray(q, dtype=float)
    stepper = Stepper(cell)
    plant, context = cell.plant, stepper.plant_context
    cell.place(context, q)
    for joint in cell.arm_joints:
        joint.Lock(context)  # the fixture: the arm does not move at all
    gripper = DrakeGripper(cell, dataclasses.replace(settings, command_period=0.0))
    rotation, origin = cell.grasp_pose(context)
    gravity = np.array(plant.gravity_field().gravity_vector())
    bodies = [cell.ball_body] + [plant.get_body(index) for index in cell.finger_bodies]
    masses = [body.default_mass() for body in bodies]
    load = np.asarray(motion.load)
    forces = []
    for body in bodies:
        force = ExternallyAppliedSpatialForce()
        force.body_index = body.index()
        force.p_BoBq_B = body.default_com()
        forces.append(force)

    def apply_load() -> None:
        # The inertial forces of the moving grasp frame, net of the world's gravity (Drake adds it).
        for body, mass, force in zip(bodies, masses, forces):
            pose = plant.EvalBodyPoseInWorld(context, body)
            com = pose.multiply(body.default_com())
            r = rotation.T @ (np.asarray(com) - origin)
            u = rotation.T @ cell.ball_state(context)[1] if body is cell.ball_body else np.zeros(3)
            push = mass * (rotation @ motion.relative_acceleration(r, u) - gravity)
            torque: Any = np.zeros(3)  # pydrake's stubs ask for an array type numpy does not spell
            force.F_Bq_W = SpatialForce(torque, push)
        stepper.apply_forces(forces)

    h = cell.settings.time_step
    n_settle = max(1, math.ceil(settle / h - 1e-9))
    n_release = round(max_time / h)
    zeros = np.zeros(n)
    t_cmd = n_settle * h
    for k in range(n_settle + n_release):
        t = k * h
        if k == n_settle:
            gripper.request_open(t)
        position, speed, feed = gripper.update(t, cell.finger_positions(context))
        stepper.set_inputs(zeros, position, speed, feed)
        apply_load()
        ball_v = cell.ball_state(context)[1]
        on_finger, other = cell.ball_touches(context)
        if k > n_settle and not (on_finger or other):
            # No contact at this state: it is the exit state.
            separation = t - t_cmd
            u = rotation.T @ ball_v
            offset = rotation.T @ (cell.ball_state(context)[0] - origin)
            norm = float(np.linalg.norm(load))
            if norm >= 1.0:
                along = float(u @ load) / norm
                delay, push = separation - along / norm, u - along * load / norm
            else:
                delay, push = separation, u
            return ReleaseTiming(delay=delay, separation=separation, exit_velocity=u, push=push,
                                 exit_offset=offset, load=load, timestep=h)
        stepper.step()
    raise SimulationFailed(f"the Drake cell's gripper did not release the ball within {max_time} s of the open "
                           f"command (load {np.round(load, 2).tolist()} m/s² in the grasp frame): the fingers "
                           f"could not open, or the load holds the ball against a finger")


@functools.lru_cache(maxsize=4096)
def _cached(cell: DrakeCell, key: tuple[float, ...], settings: GripperSettings) -> ReleaseTiming:
    motion = GraspMotion(np.array(key[0:3]), np.array(key[3:6]), np.array(key[6:9]))
    return measure_release_drake(cell, motion, settings)


def release_timing_drake(cell: DrakeCell, motion: GraspMotion, settings: GripperSettings) -> ReleaseTiming:
    """:func:`measure_release_drake`, cached per cell, settings and motion (rounded: ``GraspMotion.key``)."""
    return _cached(cell, motion.key(), dataclasses.replace(settings, command_period=0.0))


def rig_summary(timing: ReleaseTiming) -> dict[str, Any]:
    """The rig's figures in ms and mm/s, for reports."""
    return {"delay_ms": 1e3 * timing.delay, "separation_ms": 1e3 * timing.separation,
            "push_mm_s": 1e3 * float(np.linalg.norm(timing.push))}
