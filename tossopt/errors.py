"""The errors tossopt raises. Every one of them is a :class:`TossoptError`."""

from __future__ import annotations


class TossoptError(Exception):
    """Base class of every error tossopt raises on purpose."""


class InvalidRequest(TossoptError, ValueError):
    """The request itself is malformed: NaN, a wrong shape, an angle out of range, an unknown name."""


class UnknownRobot(InvalidRequest):
    """No robot or limits profile of that name ships with tossopt."""


class RobotFilesMissing(TossoptError, FileNotFoundError):
    """A robot's description file or mesh is not where it should be (it names the file and the fix)."""


class InfeasibleThrow(TossoptError):
    """No throw within the robot's limits reaches the request.

    Attributes:
        reason: which limit binds, in words.
        max_distance: the horizontal distance [m] from the base of the farthest throw found at
            this heading and height with the requested approach angle (a throw that exists; the
            search is local, so the true reach may be a little longer), if one was found.
        feasible_angles: ``(steepest, shallowest)`` approach angles [rad] of checked throws found
            to this target (angles outside may work too), or ``None`` if none was found.
        budget_spent: whether the search's iteration budget was spent and the evidence does not
            explain the refusal (then a throw may still exist: ``plan(..., budget=None)``
            searches without a bound).
    """

    def __init__(
        self,
        message: str,
        *,
        reason: str = "",
        max_distance: float | None = None,
        feasible_angles: tuple[float, float] | None = None,
        budget_spent: bool = False,
    ) -> None:
        super().__init__(message)
        self.reason = reason
        self.budget_spent = budget_spent
        self.max_distance = max_distance
        self.feasible_angles = feasible_angles


class PlanCheckFailed(TossoptError):
    """A solved plan failed an independent check; it is never returned to the caller."""


class UnsafeTrajectory(TossoptError):
    """A trajectory about to be exported for a robot is not safe to run; nothing was written.

    Safe means: it starts at rest at ``q_pre``, ends at rest, and keeps every joint limit of the
    arm's physical profile (range, speed, acceleration, jerk, torque) at the export rate.

    Attributes:
        violations: each broken condition in words, with the value and the limit.
    """

    def __init__(self, message: str, *, violations: tuple[str, ...] = ()) -> None:
        super().__init__(message)
        self.violations = violations


class SimulationFailed(TossoptError, RuntimeError):
    """A simulation did not do what it measures: in a release rig, the ball never left the fingers."""


class UnknownScenario(InvalidRequest, KeyError):
    """No scenario of that name (a ``KeyError`` too, as a lookup by name)."""

    def __str__(self) -> str:
        # KeyError would quote the message; this is a sentence.
        return str(self.args[0]) if self.args else ""


class EngineUnavailable(TossoptError, ImportError):
    """A simulation engine was asked for whose Python package is not installed (an ``ImportError`` too)."""


class ExecutorUnavailable(TossoptError, ImportError):
    """An executor was asked for whose Python package is not installed (``executor="ray"`` without
    Ray; an ``ImportError`` too), or its cluster could not be reached."""
