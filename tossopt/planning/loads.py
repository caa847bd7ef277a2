"""The torques the throw problem bounds: the arm's inverse dynamics at loads along the stroke.

The checks sample the torques along the whole trajectory (:mod:`tossopt.checks.limits`); the
problem cannot, but it can hold them at points of the stroke. A stroke is a straight line in
joint space, ``q_pre = q − wind·q̇`` to ``q_post = q + follow·q̇``, run at the release speed
around the release and ramped from and to rest at its ends. At a point of it a joint's torque
is ``g(q) + σ² h(q, q̇) + σ̈ M(q) q̇`` at the path speed ``σ`` (a share of the release speed)
and acceleration ``σ̈``: affine in ``σ²`` and ``σ̈``, so largest at a corner of their box
(``σ²`` 0 or 1; ``σ̈`` 0 or the ramp's largest, ``A``, forward in the ramp and backward in the
stop). So the loads are: the release (its own acceleration, the push of a robust throw); at
:data:`SHARES` of the ramp and of the stop, each corner of that box; both ends at rest. ``A``
is Ruckig's path acceleration at the true limits, which is at most ``n^(1/p)`` times the
problem's smooth one (:data:`tossopt.planning.problem.SMOOTH_NORM`). On the xArm 7 throws of
the table asked more of A2 (50 N·m) than it has at and before the release, at every ramp speed;
with the ramps' acceleration left out of the loads, the throws solved within them still
exceeded it by 1–12 % in the checks.
"""

from __future__ import annotations

import casadi as ca
import pinocchio as pin

from ..checks.dynamics import rnea_expression

SHARES = (0.1, 0.25, 0.5, 0.75)
"""Where along the ramp and the stop (shares of their length from the release) the loads lie.
Without 0.1, an xArm 7 throw to (1.39, −1.94, 0.35) m (any angle) held A2's torque within
:data:`TORQUE_SHARE` at the release and at 0.25 and exceeded the limit between them, in the
checks, from every start (``tests/test_planner.py`` plans it now)."""
LOADS = 3 + 8 * len(SHARES)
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
                 follow: ca.SX, acceleration: ca.SX | float = 0.0) -> ca.SX:
    """The torques [N·m] of the stroke's :data:`LOADS` loads (see the module's docstring),
    stacked (``LOADS · n``): the release; at each of :data:`SHARES` of the ramp, then of the
    stop, at speed and at rest, each without and with the path acceleration ``acceleration``
    (backward in the stop); ``q_pre`` and ``q_post`` at rest."""
    rest = ca.SX.zeros(q.numel())
    loads = [torques(q, dq, release_ddq)]
    for share in SHARES:
        for point, ddq in ((q - share * wind * dq, acceleration * dq), (q + share * follow * dq, -acceleration * dq)):
            loads += [torques(point, speed, pushed) for speed in (dq, rest) for pushed in (rest, ddq)]
    return ca.vertcat(*loads, torques(q - wind * dq, rest, rest), torques(q + follow * dq, rest, rest))
