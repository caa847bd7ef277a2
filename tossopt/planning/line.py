"""Verdicts on a fixed stroke line, in closed form: its throws to a target are a one-dimensional family.

On a fixed line (``stroke="seed"``) a throw is set by its release point along the line, the
fraction ``f`` of the way from its start to its end: the base joint turns the line so that the
ball's horizontal path passes the target (crossing the target's circle about the base axis
outward or inward, the far and the near crossing), and the path speed ``u`` (joint velocity
``u`` times the line's direction) is what carries the ball there. Every bound of the plain
throw problem (:mod:`.problem`) but the base joint's range is then a closed-form function of
``f`` alone: the landing gives ``u`` and the flight, and with them the approach angle, the
joint speeds, the ramps (the stroke runs the whole line: its wind is ``f / u``), the clean
release and the ball's heights along the stroke.

:class:`LineFamily` keeps the line's kinematics at :data:`POINTS` release points from end to
end. :func:`excludes` decides that no release point meets those bounds: between two
neighbouring points a bound that is violated at both by more than twice its largest change
over the interval and its neighbours stays violated; where every interval has such a bound,
no throw exists (the base joint's range, left out, could only exclude more). A refusal so
decided needs no IPOPT solve, and its evidence comes from the same family (:mod:`.line_evidence`):
the farthest throws at the target's height and the approach angles of the throws to the
target, each a point of the family verified as a solution of the problem (its largest
violation at most :data:`VERIFIED`) and, for the angles, by the checks. A request it does not
refuse starts from the family's throws (:func:`starts`; both read one :class:`Throws`): for a
range, throws as they stand; for an exact angle, the points next to the angle's roots along the
line, for IPOPT to finish.

``benchmarks/line_verdicts.py`` measures the verdicts against the search without them and
against the exhaustive multi-start reference.
"""

from __future__ import annotations

import math
import threading
import weakref
from dataclasses import dataclass
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from ..ballistics import GRAVITY
from ..validation import AngleRequest
from .problem import SMOOTH_NORM, Stroke, parameters

if TYPE_CHECKING:
    from ..kinematics import FrameKinematics
    from .problem import ThrowProblem
    from .starts import PlannerParts

POINTS = 4096
"""Release points of the family, end to end (a fraction step of 2.4e-4: an interval's bounds
change by far less than their values wherever the verdict decides)."""
TRIES = 4
"""Points of the family verified, best first, for each figure of a refusal's evidence."""
VERIFIED = 1e-9
"""Largest violation of the problem's constraints a point of the family may have to count as a
throw (:data:`.search.AS_IS_VIOLATION`: the closed form is exact, up to rounding)."""

_FAMILIES: dict[int, tuple[weakref.ref[ThrowProblem], LineFamily]] = {}
"""Each problem's family, by the problem's identity (a problem is not hashable)."""
_LOCK = threading.Lock()


@dataclass(frozen=True)
class LineFamily:
    """A fixed stroke line's kinematics at :data:`POINTS` release points, the base joint at 0,
    as the plain problem's bounds need them.

    Attributes:
        fraction: (P,) each point's place along the line, 0 (start) to 1 (end).
        position, velocity: (P, 3) the ball's position [m] and its velocity per unit of path
            speed ``u`` (``J · direction``; the joint velocity is ``u · direction``).
        horizontal, slope: (P,) the velocity's horizontal part and its launch slope ``tan γ``.
        normal_g, normal_c, palm_g, palm_c, g_c, c_c: (P,) for the ball's acceleration relative
            to the hand, ``g − u² c`` (``c``: the centripetal term at unit path speed): its
            finger-normal and palm components are ``normal_g − u² normal_c`` and ``palm_g −
            u² palm_c``, its squared size ``g² − 2 u² g_c + u⁴ c_c``.
        fixed: (P,) the bounds that do not depend on the target (the release velocity's cone
            and palm, the ball's heights along the stroke), the largest, in the problem's units.
        direction: (n,) the line's joint direction (``post − pre``; 0 for the base joint).
        by_acceleration, by_jerk: ``Σ (direction / limit)^p`` of the problem's smooth maxima.
    """

    stroke: Stroke
    fraction: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    horizontal: np.ndarray
    slope: np.ndarray
    normal_g: np.ndarray
    normal_c: np.ndarray
    palm_g: np.ndarray
    palm_c: np.ndarray
    g_c: np.ndarray
    c_c: np.ndarray
    fixed: np.ndarray
    direction: np.ndarray
    by_acceleration: float
    by_jerk: float

    @classmethod
    def of(cls, problem: ThrowProblem, kinematics: FrameKinematics) -> LineFamily:
        stroke, st, lim = problem.stroke, problem.settings, problem.limits
        assert stroke.pre is not None and stroke.post is not None
        direction = np.array(stroke.post - stroke.pre, float)
        direction[0] = 0.0
        fraction = np.linspace(0.0, 1.0, POINTS)
        q = stroke.pre + fraction[:, None] * direction
        q[:, 0] = 0.0
        qs = ca.SX.sym("q", kinematics.nq)
        rotation = kinematics.rotation(qs)
        rows = ca.vertcat(kinematics.position(qs), kinematics.jacobian(qs) @ direction,
                          kinematics.centripetal(qs, direction), rotation[:, 0], rotation[:, 1])
        out = np.array(ca.Function("line", [qs], [rows]).map(POINTS)(q.T)).T
        position, velocity, curvature, normal, palm = (out[:, 3 * k:3 * k + 3] for k in range(5))
        speed = np.linalg.norm(velocity, axis=1) + 1e-12
        heights = np.minimum.reduce([np.interp(point, fraction, position[:, 2]) for point in
                                     (0.0 * fraction, 0.5 * fraction, fraction, 0.5 * (1.0 + fraction),
                                      1.0 + 0.0 * fraction)])  # the five points the problem bounds
        fixed = np.maximum.reduce([
            np.abs(np.sum(normal * velocity, axis=1)) / speed - math.sin(st.clean_release_angle),
            -math.sin(st.palm_angle) - np.sum(palm * velocity, axis=1) / speed,
            st.min_height - heights])
        horizontal = np.hypot(velocity[:, 0], velocity[:, 1]) + 1e-12
        return cls(stroke, fraction, position.copy(), velocity.copy(), horizontal, velocity[:, 2] / horizontal,
                   -GRAVITY * normal[:, 2], np.sum(normal * curvature, axis=1),
                   -GRAVITY * palm[:, 2], np.sum(palm * curvature, axis=1),
                   -GRAVITY * curvature[:, 2], np.sum(curvature**2, axis=1), fixed, direction,
                   float(np.sum((direction / lim.acceleration) ** SMOOTH_NORM)),
                   float(np.sum((direction / lim.jerk) ** SMOOTH_NORM)))


def family(planner: PlannerParts) -> LineFamily | None:
    """The family of the planner's fixed line (built once per problem), or ``None`` where the
    verdict does not apply: a free stroke, or a throw robust to the release instant (whose path
    accelerates through the release: its ramps are not the plain problem's)."""
    problem = planner.problem
    if problem.stroke.kind == "free" or problem.robust:
        return None
    with _LOCK:
        kept = _FAMILIES.get(id(problem))
        if kept is None or kept[0]() is not problem:
            for key in [key for key, (ref, _) in _FAMILIES.items() if ref() is None]:
                del _FAMILIES[key]
            kept = _FAMILIES[id(problem)] = (weakref.ref(problem), LineFamily.of(problem, planner.kinematics))
        return kept[1]


# -- the bounds along the line ---------------------------------------------------------------------
def bounds(problem: ThrowProblem, line: LineFamily, d: np.ndarray, height: float, tan_low: np.ndarray | float,
           tan_high: np.ndarray | float) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """The plain problem's bounds (each ``<= 0`` where met; some scaled by positive factors) of
    the throws from each point of the family that travel ``d`` [m] (P, B) horizontally to a
    target at ``height`` [m] and arrive at approach-angle tangents within ``[tan_low,
    tan_high]``; and the path speed ``u`` of each. Exact where ``d > 0`` (``behind`` holds) and
    finite everywhere."""
    lim, st = problem.limits, problem.settings
    h, tan_g = line.horizontal[:, None], line.slope[:, None]
    drop = line.position[:, 2:3] - height
    rise = d * tan_g + drop  # the ball's height gain over its straight launch line, at the target
    u = np.sqrt(GRAVITY * d * d / (2.0 * np.maximum(rise, 1e-12))) / h
    u2 = u * u
    steepest = np.max(np.abs(line.direction) / lim.velocity)
    f = line.fraction[:, None]
    by_acceleration = (u2**4 * line.by_acceleration + 1e-30) ** (1.0 / SMOOTH_NORM)  # the problem's smooth maxima
    by_jerk = (u2**4 * line.by_jerk + 1e-30) ** (1.0 / SMOOTH_NORM)
    ramp = (0.5 * by_acceleration + 0.5 * by_jerk / by_acceleration) * u  # times u, like the wind f / u
    sin_cone, sin_palm = math.sin(st.clean_release_angle), math.sin(st.palm_angle)
    side = np.abs(line.normal_g[:, None] - u2 * line.normal_c[:, None])
    size = np.sqrt(np.maximum(GRAVITY**2 - 2.0 * u2 * line.g_c[:, None] + u2 * u2 * line.c_c[:, None], 0.0)) + 1e-12
    out = {
        "behind": -d,
        "speed": GRAVITY * d * d * steepest**2 - 2.0 * rise * h * h,  # u · max|direction / limit| <= 1
        "flight": GRAVITY * st.min_flight_time**2 - 2.0 * rise,  # flight² = 2 rise / g
        "approach_low": d * (tan_low + tan_g) + 2.0 * drop,  # tan(arrival) = −tan γ − 2 drop / d
        "approach_high": -(d * (tan_high + tan_g) + 2.0 * drop),
        "ramp": ramp + st.stroke_margin - f,  # (ramp + spare − wind) · u
        "stop": ramp + st.stroke_margin - (1.0 - f),
        "long_wind": f - u * st.max_stroke_time,
        "long_follow": (1.0 - f) - u * st.max_stroke_time,
        "release_acceleration_fingers": side / size - sin_cone,
        "release_acceleration_palm": -sin_palm - (line.palm_g[:, None] - u2 * line.palm_c[:, None]) / size,
        "release_finger_drift": side - st.max_finger_drift,
        "fixed": line.fixed[:, None],
    }
    return {name: np.broadcast_to(value, d.shape) for name, value in out.items()}, u


def crossings(line: LineFamily, distance: float) -> tuple[np.ndarray, np.ndarray]:
    """The horizontal throw lengths (P, 2) from each point to the target's circle of radius
    ``distance`` about the base axis, far crossing then near (from the discriminant clipped at 0),
    and the discriminant (P,) (negative: the ball's path misses the circle)."""
    p, v = line.position, line.velocity
    e = v[:, :2] / line.horizontal[:, None]
    pe = np.sum(p[:, :2] * e, axis=1)
    disc = pe**2 - np.sum(p[:, :2] ** 2, axis=1) + distance**2
    root = np.sqrt(np.maximum(disc, 0.0))
    d = np.stack([root - pe, -root - pe], axis=1)
    # Where the ball's horizontal velocity turns through zero, its heading flips and the
    # crossings swap (the far one becomes the near one, signed): keep each column continuous.
    flips = np.r_[False, np.sum(v[1:, :2] * v[:-1, :2], axis=1) < 0.0]
    swapped = np.cumsum(flips) % 2 == 1
    d[swapped] = d[swapped, ::-1]
    return d, disc


def _stays_violated(values: np.ndarray) -> np.ndarray:
    """(P − 1, B): whether a bound violated at both ends of an interval by more than twice its
    largest change over the interval and its two neighbours (so it stays violated between)."""
    change = np.abs(np.diff(values, axis=0))
    padded = np.pad(change, ((1, 1), (0, 0)))
    near = np.maximum(np.maximum(padded[:-2], padded[1:-1]), padded[2:])
    return (values[:-1] > 2.0 * near) & (values[1:] > 2.0 * near)


@dataclass(frozen=True)
class Throws:
    """The family's throws to one target at one request's angles: each point's throw lengths
    ``d`` (P, 2) to the target's circle and its discriminant (:func:`crossings`), their
    :func:`bounds` and path speeds ``u``. Made once per search (:func:`throws_to`), read by
    :func:`excludes` and :func:`starts`."""

    line: LineFamily
    target: np.ndarray
    request: AngleRequest
    d: np.ndarray
    disc: np.ndarray
    values: dict[str, np.ndarray]
    u: np.ndarray


def throws_to(planner: PlannerParts, target: np.ndarray, request: AngleRequest) -> Throws | None:
    """The :class:`Throws` of the planner's fixed line to ``target`` at ``request`` (``None`` where
    :func:`family` does not apply)."""
    line = family(planner)
    if line is None:
        return None
    d, disc = crossings(line, math.hypot(target[0], target[1]))
    values, u = bounds(planner.problem, line, d, float(target[2]), request.tan_low, request.tan_high)
    return Throws(line, np.asarray(target, float), request, d, disc, values, u)


def excludes(throws: Throws | None) -> bool:
    """Whether no release point of the line throws to the target at the request under the plain
    problem's bounds (see the module's docstring; ``False`` for ``None``, a free stroke)."""
    if throws is None:
        return False
    clear = _stays_violated(np.broadcast_to(-throws.disc[:, None], throws.d.shape))
    for value in throws.values.values():
        clear |= _stays_violated(value)
    return bool(np.all(clear))


def solution_vector(planner: PlannerParts, line: LineFamily, k: int, d: float, u: float,
              target: np.ndarray) -> np.ndarray | None:
    """The problem's variable vector of the family's ``k``-th point thrown ``d`` [m] horizontally
    at path speed ``u`` to ``target`` (the base joint turned so that the throw lands there), if
    the base joint's range allows that turn; else ``None``."""
    problem, layout = planner.problem, planner.problem.layout
    p, v = line.position[k], line.velocity[k]
    landing = p[:2] + d * v[:2] / line.horizontal[k]  # where the throw lands with the base at 0
    turn = math.atan2(target[1], target[0]) - math.atan2(landing[1], landing[0])
    turn = (turn + math.pi) % (2 * math.pi) - math.pi
    low, high = problem.lbx[layout["q"].start], problem.ubx[layout["q"].start]
    base = next((b for b in (turn, turn + 2 * math.pi, turn - 2 * math.pi) if low <= b <= high), None)
    if base is None:
        return None
    x = np.zeros(problem.size)
    q = line.stroke.pre + line.fraction[k] * line.direction
    q[0] = base
    x[layout["q"]], x[layout["dq"]] = q, u * line.direction
    x[layout["wind"]], x[layout["follow"]] = line.fraction[k] / u, (1.0 - line.fraction[k]) / u
    x[layout["flight"]] = d / (u * line.horizontal[k])
    return x


def verified(planner: PlannerParts, x: np.ndarray | None, target: np.ndarray, request: AngleRequest) -> bool:
    """Whether ``x`` is a solution of the problem for ``target`` and ``request``."""
    if x is None:
        return False
    params = parameters(target, request.tan_low, request.tan_high, settings=planner.problem.settings)
    return planner.problem.violation(x, params, exact_angle=request.exact) <= VERIFIED


def runs_of(ok: np.ndarray) -> list[tuple[int, np.ndarray]]:
    """The runs of neighbouring points where ``ok`` (P, 2) holds: (crossing, their indices)."""
    runs = []
    for b in range(ok.shape[1]):
        edges = np.flatnonzero(np.diff(np.r_[0, ok[:, b].astype(int), 0]))
        runs += [(b, np.arange(start, stop)) for start, stop in zip(edges[::2], edges[1::2], strict=True)]
    return runs


def met(values: dict[str, np.ndarray], ignore: tuple[str, ...] = ()) -> np.ndarray:
    """Where every bound of :func:`bounds` but those in ``ignore`` holds."""
    return np.all([value <= 0.0 for name, value in values.items() if name not in ignore], axis=0)


# -- starts from the family ----------------------------------------------------------------------------
def starts(planner: PlannerParts, throws: Throws | None, count: int) -> list[np.ndarray]:
    """Up to ``count`` start vectors from the family's throws, gentlest first (lowest path speed):
    for an exact angle, the points next to each root of the approach angle along the line where
    the other bounds hold (IPOPT moves them onto the root); for a range, points meeting every
    bound (throws as they stand), one per run of neighbouring ones. Empty for ``None``."""
    if throws is None:
        return []
    values, u, d = throws.values, throws.u, throws.d
    rest = met(values, ("approach_low", "approach_high")) & (throws.disc >= 0.0)[:, None]
    if throws.request.exact:
        angle = values["approach_low"]  # = −approach_high: its sign changes at the angle
        crossing = (np.sign(angle[:-1]) != np.sign(angle[1:])) & rest[:-1] & rest[1:]
        nearest = np.where(np.abs(angle[:-1]) <= np.abs(angle[1:]), 0, 1)
        picked = [(int(k + nearest[k, b]), int(b)) for k, b in np.argwhere(crossing)]
    else:
        ok = rest & met({name: values[name] for name in ("approach_low", "approach_high")})
        picked = [(int(points[np.argmin(u[points, b])]), b) for b, points in runs_of(ok)]  # each run's gentlest
    out = []
    for k, b in sorted(picked, key=lambda kb: float(u[kb])):
        x = solution_vector(planner, throws.line, k, float(d[k, b]), float(u[k, b]), throws.target)
        if x is not None:
            out.append(x)
        if len(out) == count:
            break
    return out
