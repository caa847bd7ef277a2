"""The Drake engine's physics options, every one explicit: step, contact model, stiffness, dissipation.

What the MuJoCo scene and the Drake cell share is not here: the URDF, the arm's control law and
gains, the finger servo (stiffness, damping, force limit: :class:`tossopt.sim.SceneOptions`), the
gripper's opening speed and acceleration (:class:`tossopt.sim.GripperSettings`) and the release
controllers. Only what Drake's own contact mechanics needs is set here, once for every plan, with
where the fingers' opening starts on its compliant pads: no figure is fitted to make a throw land.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import InvalidRequest
from ..validation import finite_number

CONTACT_MODELS = ("point", "hydroelastic_with_fallback")
"""Drake's contact models offered: point contact, or hydroelastic where both geometries have it."""
CONTACT_SOLVERS = ("sap", "lagged", "similar")
"""Drake's discrete contact approximations (SAP, and the two convex approximations that use it)."""
OPENING_STARTS = ("surface", "fingers")
"""Where the fingers' opening profile starts: the ball's surface, or the fingers' measured position."""


@dataclass(frozen=True)
class DrakeSettings:
    """Physics options of the Drake cell (a discrete ``MultibodyPlant``).

    Attributes:
        time_step: the plant's step [s], fixed for the whole throw (a discrete plant has one
            step): 0.1 mm, the MuJoCo scene's step in its release window. A 1 ms step lets the
            held ball creep 1–3 mm in the grip of Drake's regularised friction.
        contact_model: ``"point"`` (compliant point contact) or ``"hydroelastic_with_fallback"``
            (a compliant-hydroelastic ball against rigid-hydroelastic pads, point contact
            elsewhere).
        contact_solver: Drake's discrete contact approximation: ``"sap"`` (the default).
        point_stiffness: point contact stiffness of every geometry [N/m] (two geometries in
            contact combine in series): 1e5, a typical Drake figure; a 40 N grip then sinks
            0.8 mm into the ball.
        relaxation_time: SAP's linear dissipation time scale [s]: a contact pushes with
            ``k (x + τ ẋ)``; 1 ms is about critical damping for the 28 g ball on 1e5 N/m.
        hydroelastic_modulus: the ball's hydroelastic modulus [Pa], used only by the
            hydroelastic model.
        friction: ball–pad Coulomb friction (static and dynamic), the MuJoCo scene's 1.0.
        opening_start: where the gripper's opening profile starts. ``"surface"``: at the ball's
            surface, or at the fingers if they are further out, so the set-points run the path
            they run in MuJoCo, whose stiff pads hold the fingers within 1 µm of the surface.
            ``"fingers"``: at the fingers' measured position, which the grip presses 0.8 mm
            into the compliant ball here: the set-point then stays inside the ball for the first
            18 ms of the opening (0.8 mm at 5 m/s²) and pulls the fingers, which the ball's own
            spring has pushed out to its surface, back onto it as it leaves.
    """

    time_step: float = 1e-4
    contact_model: str = "point"
    contact_solver: str = "sap"
    point_stiffness: float = 1e5
    relaxation_time: float = 1e-3
    hydroelastic_modulus: float = 1e7
    friction: float = 1.0
    opening_start: str = "surface"

    def __post_init__(self) -> None:
        bounds = {"time_step": (1e-6, 1e-2, "[s]"), "point_stiffness": (1.0, 1e10, "[N/m]"),
                  "relaxation_time": (0.0, 1.0, "[s]"), "hydroelastic_modulus": (1e3, 1e12, "[Pa]"),
                  "friction": (0.0, 10.0, "")}
        for name, (low, high, unit) in bounds.items():
            value = finite_number(getattr(self, name), name, expected=f"a number {unit}".strip())
            if not low <= value <= high:
                raise InvalidRequest(f"DrakeSettings {name} must lie in [{low:g}, {high:g}] {unit}, got {value:g}")
            object.__setattr__(self, name, value)
        for name, allowed in (("contact_model", CONTACT_MODELS), ("contact_solver", CONTACT_SOLVERS),
                              ("opening_start", OPENING_STARTS)):
            value = getattr(self, name)
            if not isinstance(value, str) or value not in allowed:
                raise InvalidRequest(f"DrakeSettings {name} must be one of {', '.join(map(repr, allowed))}, "
                                     f"got {value!r}")

    def describe(self) -> str:
        """One line of the options, for tables and results."""
        model = "point" if self.contact_model == "point" else f"hydroelastic (E {self.hydroelastic_modulus:g} Pa)"
        opening = "" if self.opening_start == "surface" else ", opening from the pressed fingers"
        return (f"Drake {self.contact_solver.upper()}, {model} contact, k {self.point_stiffness:g} N/m, "
                f"τ {1e3 * self.relaxation_time:g} ms, μ {self.friction:g}, step {1e3 * self.time_step:g} ms"
                f"{opening}")
