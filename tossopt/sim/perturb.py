"""Perturbations of a simulated throw: what the real cell does that the controller does not know.

A :class:`Perturbation` changes the physics of :func:`tossopt.sim.simulate` while the planner and
the controllers keep their beliefs (the planner's ball at the grasp point with its nominal mass,
the compensated controller's delay measured in the nominal release rig, exact joint sensors):

* ``opening_delay``: the real gripper starts opening this long after the controller's command
  [s]; negative, it is that much faster than the controller believes;
* ``mass_factor``: the ball's mass (and inertia) is this many times the planner's;
* ``ball_offset``: the ball is grasped off the expected grasp point, in the grasp frame [m];
* ``friction``: the ball–pad sliding friction coefficient (the scene's is 1.0);
* ``position_noise``, ``velocity_noise``: standard deviations of white Gaussian noise on the
  joint positions [rad] and velocities [rad/s] the arm and release controllers measure.

The default sensor figures, 1e-4 rad and 0.01 rad/s, are encoder-level: the iiwa's joint
positions are read to about 0.1 mrad (0.1 mm at a metre's reach), and a velocity from 1 ms
position differences, low-pass filtered, is good to about a hundredth of a rad/s.

A parallel gripper centres the ball between its fingers (they are coupled, see
:mod:`tossopt.sim.scene`), so an offset has no component along the finger normal (the grasp
frame's x): it lies in the plane of the pads (y out of the palm, z along the pad's width).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import mujoco
import numpy as np

from ..arrays import readonly
from ..errors import InvalidRequest
from ..validation import finite_number
from .scene import Scene

MAX_DELAY = 0.1
"""Largest extra opening delay, either way, a perturbation may have [s]."""
MASS_FACTORS = (0.1, 10.0)
MAX_OFFSET = 0.015
"""Largest ball offset [m]: the pads are 3 cm wide, so the ball still sits on them."""
FRICTIONS = (0.05, 2.0)
MAX_POSITION_NOISE = 0.01
MAX_VELOCITY_NOISE = 1.0
POSITION_NOISE = 1e-4
"""Default joint position noise [rad] (encoder-level)."""
VELOCITY_NOISE = 1e-2
"""Default joint velocity noise [rad/s] (filtered 1 ms position differences)."""

STUDIED_DELAY = 0.02
"""The studied range's extra opening delay, either way [s]."""
STUDIED_MASS = (0.5, 2.0)
"""The studied range of ball mass factors."""
STUDIED_OFFSET = 0.01
"""The studied grasp offset [m]."""
STUDIED_FRICTION = (0.3, 1.0)
"""The studied range of ball–pad friction coefficients."""


@dataclass(frozen=True, eq=False)
class Perturbation:
    """What the simulated cell does differently from what the planner and controllers believe.

    Attributes:
        opening_delay: extra gripper opening delay [s], in ``[−0.1, 0.1]``.
        mass_factor: ball mass over the planner's, in ``[0.1, 10]``.
        ball_offset: (3,) ball centre minus the expected grasp point, grasp frame [m]; its x
            (finger normal) component must be 0 and its length at most 1.5 cm.
        friction: ball–pad sliding friction coefficient in ``[0.05, 2]``; ``None`` keeps the scene's.
        position_noise: joint position sensor noise, standard deviation [rad], ``[0, 0.01]``.
        velocity_noise: joint velocity sensor noise, standard deviation [rad/s], ``[0, 1]``.
        seed: seed of the sensor noise (one stream per throw).

    Compared by identity (it holds an array); compare ``repr`` (which names every value that
    differs from the default) for equal values. :meth:`describe` says it in ms, ×, cm.

    Raises:
        InvalidRequest: a value that is not a finite number or lies out of its range.
    """

    opening_delay: float = 0.0
    mass_factor: float = 1.0
    ball_offset: np.ndarray = field(default_factory=lambda: readonly(np.zeros(3)))
    friction: float | None = None
    position_noise: float = 0.0
    velocity_noise: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        checks = [("opening_delay", -MAX_DELAY, MAX_DELAY), ("mass_factor", *MASS_FACTORS),
                  ("position_noise", 0.0, MAX_POSITION_NOISE), ("velocity_noise", 0.0, MAX_VELOCITY_NOISE)]
        if self.friction is not None:
            checks.append(("friction", *FRICTIONS))
        for name, low, high in checks:
            value = finite_number(getattr(self, name), f"perturbation {name}")
            if not low <= value <= high:
                raise InvalidRequest(f"perturbation {name} must lie in [{low:g}, {high:g}], got {value:g}")
            object.__setattr__(self, name, value)
        try:
            offset = readonly(self.ball_offset).reshape(3)
        except (TypeError, ValueError) as exc:
            raise InvalidRequest(f"ball_offset must be 3 numbers [m], got {self.ball_offset!r}") from exc
        if not np.all(np.isfinite(offset)):
            raise InvalidRequest(f"ball_offset must be finite, got {offset.tolist()}")
        if abs(offset[0]) > 1e-12:
            raise InvalidRequest(f"ball_offset has {offset[0]:g} m along the finger normal (x); a parallel "
                                 "gripper centres the ball there: put the offset in y (out of the palm) or z")
        if np.linalg.norm(offset) > MAX_OFFSET + 1e-12:
            raise InvalidRequest(f"ball_offset must be at most {MAX_OFFSET * 100:g} cm long (the pads are 3 cm "
                                 f"wide), got {np.linalg.norm(offset) * 100:.2f} cm")
        object.__setattr__(self, "ball_offset", offset)
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise InvalidRequest(f"perturbation seed must be a non-negative integer, got {self.seed!r}")
        object.__setattr__(self, "seed", int(self.seed))

    def __repr__(self) -> str:
        # Every value that differs from the default, so that equal reprs mean equal perturbations.
        parts = []
        for name, default in (("opening_delay", 0.0), ("mass_factor", 1.0), ("friction", None),
                              ("position_noise", 0.0), ("velocity_noise", 0.0)):
            value = getattr(self, name)
            if value != default:
                parts.append(f"{name}={value!r}")
        if np.any(self.ball_offset):
            parts.insert(2, f"ball_offset=({', '.join(repr(float(v)) for v in self.ball_offset)})")
        if self.seed:
            parts.append(f"seed={self.seed}")
        return f"Perturbation({', '.join(parts)})"

    @property
    def noisy(self) -> bool:
        """Whether the joint sensors are noisy."""
        return self.position_noise > 0 or self.velocity_noise > 0

    @property
    def is_zero(self) -> bool:
        """Whether the perturbation changes nothing."""
        return (self.opening_delay == 0 and self.mass_factor == 1 and not np.any(self.ball_offset)
                and self.friction is None and not self.noisy)

    def with_seed(self, seed: int) -> Perturbation:
        """The same perturbation with another noise stream (a second throw of the same cell)."""
        return replace(self, seed=seed)

    @classmethod
    def random(cls, rng: np.random.Generator) -> Perturbation:
        """A random perturbation within the studied ranges, drawn from ``rng``.

        Delay uniform in ±20 ms; mass ×0.5–×2 log-uniform; a 1 cm offset in a random direction of
        the pads' plane; friction uniform in 0.3–1.0; sensor noise on at the default figures.
        """
        angle = rng.uniform(0.0, 2 * math.pi)
        return cls(opening_delay=float(rng.uniform(-STUDIED_DELAY, STUDIED_DELAY)),
                   mass_factor=float(math.exp(rng.uniform(math.log(STUDIED_MASS[0]), math.log(STUDIED_MASS[1])))),
                   ball_offset=offset_towards(angle),
                   friction=float(rng.uniform(*STUDIED_FRICTION)),
                   position_noise=POSITION_NOISE, velocity_noise=VELOCITY_NOISE,
                   seed=int(rng.integers(2**31)))

    def describe(self) -> str:
        """One line in the units people read: ms, ×, cm, μ, mrad."""
        parts = []
        if self.opening_delay:
            parts.append(f"delay {self.opening_delay * 1e3:+.1f} ms")
        if self.mass_factor != 1:
            parts.append(f"mass ×{self.mass_factor:.2f}")
        if np.any(self.ball_offset):
            parts.append(f"offset ({', '.join(f'{100 * v:+.2f}' for v in self.ball_offset)}) cm")
        if self.friction is not None:
            parts.append(f"μ {self.friction:.2f}")
        if self.noisy:
            parts.append(f"noise {self.position_noise * 1e3:g} mrad, {self.velocity_noise:g} rad/s")
        return ", ".join(parts) or "none"

    def apply(self, scene: Scene, model: mujoco.MjModel) -> None:
        """Change a simulation's private model: the ball's mass and inertia, its friction, the grip point.

        Args:
            model: the simulation's own copy (:meth:`Scene.private_model`), never ``scene.model``.
        """
        if model is scene.model:
            raise ValueError("Perturbation.apply edits the model: pass a private_model() copy")
        body = int(model.geom_bodyid[scene.ball_geom])
        if self.mass_factor != 1:
            model.body_mass[body] *= self.mass_factor
            model.body_inertia[body] *= self.mass_factor
            # The constraint solver scales its impedances by quantities derived from the masses.
            mujoco.mj_setConst(model, mujoco.MjData(model))
        if self.friction is not None:
            model.geom_friction[scene.ball_geom, 0] = self.friction  # the ball's contact settings win
        if np.any(self.ball_offset) and scene.grip_lock >= 0:
            # The weld's relative pose is the grasp frame's in the ball's (same orientation).
            model.eq_data[scene.grip_lock, 3:6] = -self.ball_offset

    def place_ball(self, scene: Scene, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Move the ball, placed by :meth:`Scene.place` at the grasp point, by ``ball_offset``."""
        if not np.any(self.ball_offset):
            return
        rotation = data.site_xmat[scene.ball_site].reshape(3, 3)
        data.qpos[scene.ball_qpos : scene.ball_qpos + 3] = data.site_xpos[scene.ball_site] + rotation @ self.ball_offset
        mujoco.mj_forward(model, data)


def offset_towards(angle: float, length: float = STUDIED_OFFSET) -> np.ndarray:
    """A ball offset of ``length`` [m] in the pads' plane, ``angle`` [rad] from the palm's normal (y)."""
    return readonly([0.0, length * math.cos(angle), length * math.sin(angle)])


class JointSensor:
    """What the controllers read: the true joint state plus the perturbation's white noise.

    Args:
        perturbation: gives the noise figures and the seed of the stream.
    """

    def __init__(self, perturbation: Perturbation | None) -> None:
        p = perturbation or Perturbation()
        self.position_noise, self.velocity_noise = p.position_noise, p.velocity_noise
        self._rng = np.random.default_rng(p.seed) if p.noisy else None

    def __repr__(self) -> str:
        if self._rng is None:
            return "JointSensor(exact)"
        return f"JointSensor(noise {self.position_noise * 1e3:g} mrad, {self.velocity_noise:g} rad/s)"

    def read(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Measured ``q`` [rad] and ``dq`` [rad/s] (nq,) for the true ones (returned as they are without noise)."""
        if self._rng is None:
            return q, dq
        return (q + self._rng.normal(0.0, self.position_noise, q.shape),
                dq + self._rng.normal(0.0, self.velocity_noise, dq.shape))


PERTURBATION_KINDS = ("delay -20 ms", "delay +20 ms", "mass x0.5", "mass x2", "offset 1 cm",
                      "friction 0.3", "friction 1.0", "sensor noise")


def extreme(kind: str, rng: np.random.Generator) -> Perturbation:
    """One perturbation kind alone at an end of the studied range (:data:`PERTURBATION_KINDS`).

    ``rng`` draws the offset's direction and the noise seed.

    Raises:
        InvalidRequest: an unknown kind.
    """
    angle, seed = rng.uniform(0.0, 2 * math.pi), int(rng.integers(2**31))
    kinds = {
        "delay -20 ms": Perturbation(opening_delay=-STUDIED_DELAY),
        "delay +20 ms": Perturbation(opening_delay=STUDIED_DELAY),
        "mass x0.5": Perturbation(mass_factor=STUDIED_MASS[0]),
        "mass x2": Perturbation(mass_factor=STUDIED_MASS[1]),
        "offset 1 cm": Perturbation(ball_offset=offset_towards(angle)),
        "friction 0.3": Perturbation(friction=STUDIED_FRICTION[0]),
        "friction 1.0": Perturbation(friction=STUDIED_FRICTION[1]),
        "sensor noise": Perturbation(position_noise=POSITION_NOISE, velocity_noise=VELOCITY_NOISE, seed=seed),
    }
    if kind not in kinds:
        raise InvalidRequest(f"perturbation kind must be one of {PERTURBATION_KINDS} or 'random', got {kind!r}")
    return kinds[kind]
