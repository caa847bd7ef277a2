"""Stepping a Drake cell one discrete step at a time, its inputs written by the caller's controllers.

The plant's inputs (arm torques and finger feed-forward, the finger servos' set-points, applied
forces in the release rig) are fixed on its context before each step, and a Drake ``Simulator``
advances to the next multiple of ``DrakeSettings.time_step``: exactly one of the plant's
discrete (SAP) updates, as MuJoCo's ``mj_step`` is one step of its scene.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .cell import DrakeCell


class Stepper:
    """One simulation in a cell: its context, its fixed inputs and its clock.

    Args:
        cell: the built cell.
        t0: the time of the initial state on the caller's clock [s] (the context's clock starts
            at 0 there).
    """

    def __init__(self, cell: DrakeCell, t0: float = 0.0) -> None:
        self.cell = cell
        self.t0 = float(t0)
        from pydrake.systems.analysis import Simulator

        self.context, self.plant_context = cell.new_context()
        self.simulator = Simulator(cell.diagram, self.context)
        plant = cell.plant
        nu = plant.num_actuators()
        self._actuation = plant.get_actuation_input_port().FixValue(self.plant_context, np.zeros(nu))
        self._desired = plant.get_desired_state_input_port(cell.robot_instance).FixValue(
            self.plant_context, np.zeros(2 * nu))
        self._forces: Any = None
        self.steps = 0

    @property
    def time(self) -> float:
        """The current state's time on the caller's clock [s]."""
        return self.t0 + self.steps * self.cell.settings.time_step

    def set_inputs(self, arm_torque: np.ndarray, finger_position: np.ndarray, finger_velocity: np.ndarray,
                   finger_force: np.ndarray) -> None:
        """Arm torques (7,) [N·m]; finger servo set-points (2,) [m], [m/s] and feed-forward (2,) [N]."""
        self._actuation.GetMutableData().get_mutable_value().SetFromVector(
            np.concatenate([arm_torque, finger_force]))
        zeros = np.zeros(len(arm_torque))
        self._desired.GetMutableData().get_mutable_value().SetFromVector(
            np.concatenate([zeros, finger_position, zeros, finger_velocity]))

    def apply_forces(self, forces: list[Any]) -> None:
        """External spatial forces (``ExternallyAppliedSpatialForce``) for the next step."""
        port = self.cell.plant.get_applied_spatial_force_input_port()
        if self._forces is None:
            self._forces = port.FixValue(self.plant_context, forces)
        else:
            self._forces.GetMutableData().set_value(forces)

    def step(self) -> None:
        """Advance by one discrete step of the plant."""
        if self.steps == 0:
            self.simulator.Initialize()
        self.steps += 1
        self.simulator.AdvanceTo(self.steps * self.cell.settings.time_step)
