"""The Drake engine: ``tossopt.simulate(plan, engine="drake")`` in a Drake ``MultibodyPlant``.

The same URDF, arm control, contact gripper, release controllers and measurement as the MuJoCo
engine (:mod:`tossopt.sim`), on Drake's discrete contact mechanics (SAP), its physics options
explicit in :class:`DrakeSettings`. Optional: ``pip install 'tossopt[drake]'``; without pydrake
the engine raises :class:`tossopt.errors.EngineUnavailable`.

The parts: ``settings`` (the physics options), ``cell`` (the plant), ``stepper`` (one discrete
step at a time), ``gripper`` (the finger servos' set-points), ``rig`` (the release rig in
Drake), ``engine`` (one throw, into a :class:`tossopt.sim.SimResult`) and ``exit`` (a thrown
ball's way out of the hand, replayed in the cell's geometry). pydrake is imported
only inside functions, so ``import tossopt.drake`` works without it.
"""

from __future__ import annotations

from .cell import DrakeCell, build_cell, require_drake
from .engine import run_drake_throw
from .rig import measure_release_drake
from .settings import CONTACT_MODELS, CONTACT_SOLVERS, OPENING_STARTS, DrakeSettings

__all__ = [
    "CONTACT_MODELS",
    "CONTACT_SOLVERS",
    "DrakeCell",
    "DrakeSettings",
    "OPENING_STARTS",
    "build_cell",
    "measure_release_drake",
    "require_drake",
    "run_drake_throw",
]
