"""The seed cell's swappable parts: the WSG's own finger boxes, and tossopt's gripper as a Drake system.

:class:`tossopt.drake.seed_cell.SeedCellOptions` names them: ``finger_geometry="wsg_sdf"`` puts the
boxes of Drake's ``schunk_wsg_50_no_tip.sdf`` (the station's default WSG) on the planner's URDF
in place of its own; ``gripper="profile"`` drives the fingers with tossopt's opening profile
instead of Drake's ``SchunkWsgPositionController``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import InvalidRequest
from ..robot import Robot
from ..sim.gripper import GripperSettings, opening_profile
from .cell import urdf_for_drake

GRIPPER_CLOSED = 0.0
"""The seed's closed width command [m] (the ball stops the fingers at its diameter)."""
GRIPPER_OPEN = 0.5
"""The seed's open width command [m] (beyond the WSG's stroke, so the force limit saturates)."""
GRIPPERS = ("wsg", "profile")
"""``"wsg"``: Drake's WSG position controller (the seed's). ``"profile"``: tossopt's gripper, whose
fingers follow the WSG 50's datasheet opening (0.42 m/s, 5 m/s²) under a 40 N servo."""
FINGER_GEOMETRIES = ("urdf", "wsg_sdf")
"""``"urdf"``: the planner's URDF's finger boxes (15 × 114 × 30 mm, to 150 mm from the palm's centre).
``"wsg_sdf"``: the boxes of Drake's ``schunk_wsg_50_no_tip.sdf``, the station's default WSG
(``SchunkCollisionModel::kBox``): 12 × 82 × 20 mm, to 118 mm, so the ball's centre (110 mm out)
is held 8 mm from the fingertips."""
WSG_SDF_FINGER_SIZE = (0.012, 0.082, 0.02)
"""The SDF's finger box [m] (across, along, thickness)."""
WSG_SDF_FINGER_CENTRE_Y = 0.028 + 0.049133
"""The SDF finger box's centre along the gripper's y from its body frame [m] (finger link at 0.028,
body link at −0.049133 in the model's frame)."""


def wsg_finger_urdf(robot: Robot) -> str:
    """The robot's URDF for Drake (:func:`~tossopt.drake.cell.urdf_for_drake`) with the finger boxes of
    Drake's ``schunk_wsg_50_no_tip.sdf`` (:data:`WSG_SDF_FINGER_SIZE`), their inner faces where the
    URDF's are."""
    import xml.etree.ElementTree as ElementTree

    root = ElementTree.fromstring(urdf_for_drake(robot))
    joints = {j.get("name"): j for j in root.iter("joint")}
    across, along, thickness = WSG_SDF_FINGER_SIZE
    for name in robot.gripper["finger_joints"]:
        joint = joints[name]
        child = joint.find("child")
        axis = joint.find("axis")
        if child is None or axis is None:
            raise InvalidRequest(f"finger joint {name!r} of {robot.name} names no child link or axis")
        opens = float(str(axis.get("xyz")).split()[0])  # the finger's inner face moves along ±x
        link = next(link for link in root.iter("link") if link.get("name") == child.get("link"))
        for collision in link.findall("collision"):
            origin, box = collision.find("origin"), collision.find("geometry/box")
            if origin is None or box is None:
                continue
            origin.set("xyz", f"{opens * across / 2} {WSG_SDF_FINGER_CENTRE_Y} 0")
            box.set("size", f"{across} {along} {thickness}")
    return ElementTree.tostring(root, encoding="unicode")


class ProfileGripperSystem:
    """Factory of tossopt's gripper as a LeafSystem: a 40 N PD servo per finger, opening on the datasheet profile."""

    @staticmethod
    def build(settings: GripperSettings, grip: float, finger_mass: float, finger_q: list[int],
              finger_v: list[int], n_state: int, kp: float = 2000.0, kd: float = 20.0) -> Any:
        """Inputs: the width command (1,) and the robot state; output: the two finger forces (2,) [N]."""
        from pydrake.systems.framework import BasicVector, LeafSystem

        class _Profile(LeafSystem):  # type: ignore[misc]
            def __init__(self) -> None:
                super().__init__()
                self.command_port = self.DeclareVectorInputPort("wsg_position", BasicVector(1))
                self.state_port = self.DeclareVectorInputPort("robot_state", BasicVector(n_state))
                self.DeclareVectorOutputPort("finger_force", BasicVector(2), self._calc)
                self.opened_at: float | None = None
                self.start = np.zeros(2)

            def _calc(self, context: Any, output: Any) -> None:
                t = context.get_time()
                x: Any = self.state_port.Eval(context)
                q, v = x[finger_q], x[finger_v]
                command: Any = self.command_port.Eval(context)
                if self.opened_at is None and command[0] > GRIPPER_CLOSED:
                    self.opened_at, self.start = t, np.array(q, dtype=float)
                if self.opened_at is None:
                    target, speed, acc = np.full(2, grip), np.zeros(2), np.zeros(2)
                else:
                    profile = [opening_profile(t - self.opened_at, float(s), settings) for s in self.start]
                    target, speed, acc = (np.array(values) for values in zip(*profile))
                force = kp * (target - q) + kd * (speed - v) + finger_mass * acc
                output.SetFromVector(np.clip(force, -40.0, 40.0))

        return _Profile()
