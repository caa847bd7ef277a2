"""The torques the throw problem bounds: the arm's inverse dynamics at seven loads of the stroke.

The checks sample the torques along the whole trajectory (:mod:`tossopt.checks.limits`); the
problem cannot, but it can hold them where they are largest. A stroke is a straight line in
joint space, ``q_pre = q − wind·q̇`` to ``q_post = q + follow·q̇``, run at the release speed
around the release and ramped from and to rest at its ends. Off the ramps' accelerations a
joint's torque at a point of it is ``g(q) + σ² h(q, q̇)`` at the path speed ``σ`` (a share of the
release speed): largest at rest or at full speed. So the loads are: the release (its own
acceleration, the push of a robust throw); halfway through the ramp and the stop, at rest and at
the release speed; both ends, at rest. The ramps' own share (``M q̈``) is left to the checks and
to slower ramps (:data:`tossopt.planning.search.TORQUE_SHARES`). On the xArm 7 throws of the
table asked more of A2 (50 N·m) than it has at and before the release, at every ramp speed.
"""

from __future__ import annotations

import casadi as ca
import pinocchio as pin

from ..checks.dynamics import rnea_expression

LOADS = 7
"""How many loads :func:`stroke_loads` gives."""
TORQUE_SHARE = 0.95
"""The share of the effort limits the torques of :func:`stroke_loads` may use (the checks
sample the whole stroke, whose ramps also accelerate: the rest is theirs)."""


def torque_function(model: pin.Model) -> ca.Function:
    """``(q, dq, ddq) -> τ`` [N·m]: the model's inverse dynamics (the ball included, as a
    :class:`~tossopt.robot.Robot`'s model carries it) as a CasADi function."""
    q, dq, ddq = (ca.SX.sym(name, model.nq) for name in ("q", "dq", "ddq"))
    return ca.Function("torques", [q, dq, ddq], [rnea_expression(model, q, dq, ddq)])


def stroke_loads(torques: ca.Function, q: ca.SX, dq: ca.SX, release_ddq: ca.SX, wind: ca.SX,
                 follow: ca.SX) -> ca.SX:
    """The torques [N·m] of the stroke's :data:`LOADS` loads (see the module's docstring),
    stacked (``LOADS · n``): the release; halfway through the ramp, at speed and at rest; the
    same halfway through the stop; ``q_pre`` and ``q_post`` at rest."""
    rest = ca.SX.zeros(q.numel())
    ramp, stop = q - 0.5 * wind * dq, q + 0.5 * follow * dq
    return ca.vertcat(torques(q, dq, release_ddq), torques(ramp, dq, rest), torques(ramp, rest, rest),
                      torques(stop, dq, rest), torques(stop, rest, rest), torques(q - wind * dq, rest, rest),
                      torques(q + follow * dq, rest, rest))
