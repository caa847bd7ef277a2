"""Gripper: the facts of a robot's parallel gripper that the checks and the simulation read.

The grasp convention, which every gripper shares: the ball frame (the robot's object frame) sits
at the centre of the grasped ball, its x axis is the fingers' closing axis (each finger's pad
moves along it, its inner face at x = ±(finger joint value)), its y axis the approach axis
pointing out of the palm (the way the ball leaves), z the third axis. The palm and finger boxes
below are given in that frame.

A :class:`Gripper` reads like the mapping it is loaded from (``gripper["max_speed"]``), so the
facts in ``robots/limits.json`` and a user's own gripper are handled alike.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, fields
from typing import Any

from .errors import InvalidRequest


@dataclass(frozen=True)
class Gripper(Mapping[str, Any]):
    """A two-finger parallel gripper.

    Attributes:
        finger_joints: the two prismatic finger joints of the URDF (value: the pad's distance
            from the ball frame's x = 0 plane [m]; it holds a ball of radius r at r).
        links: the URDF links of the palm and fingers (the flying ball is checked against
            them only once it is clear of the opening grasp).
        max_force: grip force limit [N]. max_speed: finger opening speed [m/s], each finger.
        max_acceleration: finger acceleration [m/s²]. stroke_per_finger: fully open [m].
        palm_box: ``{"center": (3,), "half_size": (3,)}`` the palm's box in the ball frame [m].
        finger_box: ``{"center_y": float, "half_size": (3,)}`` each finger pad's box [m]; its
            inner face sits at x = ±opening.
        note: where the figures come from.

    Raises:
        InvalidRequest: a figure that is not a positive number, not two finger joints, or boxes
            that are not three half sizes.
    """

    finger_joints: tuple[str, str]
    links: tuple[str, ...]
    max_force: float
    max_speed: float
    max_acceleration: float
    stroke_per_finger: float
    palm_box: Mapping[str, Any]
    finger_box: Mapping[str, Any]
    note: str = ""
    sources: Mapping[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        joints = tuple(str(j) for j in self.finger_joints)
        if len(joints) != 2:
            raise InvalidRequest(f"a gripper has two finger joints, got {list(self.finger_joints)}")
        object.__setattr__(self, "finger_joints", joints)
        object.__setattr__(self, "links", tuple(str(n) for n in self.links))
        for key in ("max_force", "max_speed", "max_acceleration", "stroke_per_finger"):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
                raise InvalidRequest(f"gripper {key} must be a positive number, got {value!r}")
            object.__setattr__(self, key, float(value))
        try:
            palm = {"center": tuple(float(v) for v in self.palm_box["center"]),
                    "half_size": tuple(float(v) for v in self.palm_box["half_size"])}
            finger = {"center_y": float(self.finger_box["center_y"]),
                      "half_size": tuple(float(v) for v in self.finger_box["half_size"])}
        except (KeyError, TypeError, ValueError) as exc:
            raise InvalidRequest("palm_box needs 'center' and 'half_size' (three numbers each) and finger_box "
                                 f"'center_y' and 'half_size', in the ball frame [m] ({exc})") from None
        sizes: list[tuple[float, ...]] = [palm["center"], palm["half_size"], finger["half_size"]]  # type: ignore[list-item]
        if any(len(v) != 3 for v in sizes):
            raise InvalidRequest("palm and finger boxes need three numbers per centre and half size")
        object.__setattr__(self, "palm_box", palm)
        object.__setattr__(self, "finger_box", finger)
        object.__setattr__(self, "sources", dict(self.sources))

    @classmethod
    def from_facts(cls, facts: Mapping[str, Any]) -> Gripper:
        """A gripper from a mapping of its fields (an entry of ``robots/limits.json``); other keys are ignored."""
        names = {f.name for f in fields(cls)}
        missing = sorted(n for n in names - {"note", "sources"} if n not in facts)
        if missing:
            raise InvalidRequest(f"gripper facts lack {', '.join(missing)}")
        return cls(**{k: v for k, v in facts.items() if k in names})

    def __getitem__(self, key: str) -> Any:
        if key not in self._keys():
            raise KeyError(key)
        return getattr(self, key)

    def __iter__(self) -> Iterator[str]:
        return iter(self._keys())

    def __len__(self) -> int:
        return len(self._keys())

    @staticmethod
    def _keys() -> tuple[str, ...]:
        return tuple(f.name for f in fields(Gripper))

    def opening(self, radius: float, elapsed: float) -> float:
        """Each finger's position [m] ``elapsed`` [s] after it starts to open from a ball of ``radius`` [m]:
        at the acceleration limit, then the speed limit, up to the full stroke."""
        t = max(float(elapsed), 0.0)
        t_ramp = self.max_speed / self.max_acceleration
        travel = 0.5 * self.max_acceleration * min(t, t_ramp) ** 2 + self.max_speed * max(t - t_ramp, 0.0)
        return min(radius + travel, self.stroke_per_finger)
