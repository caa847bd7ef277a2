"""When to command the gripper open: the compensated release's command, ahead of the planned release.

A gripper does not let go the instant it is told: the ball leaves the opening fingers a little
later. The simulation's compensated release (:class:`tossopt.sim.release.CompensatedRelease`)
therefore commands the fingers open at ``release_time − delay``, with ``delay`` the effective
release delay measured for this plan's release in MuJoCo's release rig. :func:`open_command`
gives the same instant, by asking the simulation's own set-up for it
(:func:`tossopt.sim.rollout.set_up` under :func:`tossopt.simulate`'s defaults), or from a delay
the caller measured on a real gripper.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass
from typing import Any

from ..errors import InvalidRequest
from ..validation import finite_number

MEASURED = "the effective release delay of the simulated gripper, measured in MuJoCo's release rig for this release"
"""Where the delay comes from when none is given."""
GIVEN = "given by the caller"


@dataclass(frozen=True)
class OpenCommand:
    """The gripper's open command.

    Attributes:
        time: when to command the gripper open [s] from the start of the trajectory:
            ``release_time − delay``.
        release_time: when the plan releases the ball [s].
        delay: how long before the release the command goes out [s].
        source: where ``delay`` comes from, in words.
    """

    time: float
    release_time: float
    delay: float
    source: str


def simulated_delay(plan: Any) -> float:
    """The delay [s] :func:`tossopt.simulate` (compensated release, its default settings) subtracts
    for ``plan``: measured once per release in MuJoCo's release rig and cached (tens of ms).

    Raises:
        SimulationFailed: the ball never left the fingers in the rig.
    """
    from ..sim import simulate
    from ..sim.rollout import set_up
    from ..sim.settings import check_settings

    settings = inspect.signature(check_settings).parameters  # simulate's own defaults of its settings
    defaults = {name: parameter.default for name, parameter in inspect.signature(simulate).parameters.items()
                if parameter.kind is inspect.Parameter.KEYWORD_ONLY and name in settings}
    return float(set_up(plan, check_settings(plan, **defaults), None).delay)


def open_command(plan: Any, opening_delay: float | None = None) -> OpenCommand:
    """The gripper's open command for ``plan``.

    Args:
        plan: a :class:`tossopt.Plan`.
        opening_delay: how long before the planned release to command the gripper open [s]
            (a real gripper's own, measured on the cell); default: :func:`simulated_delay`, the
            simulated WSG 50-like gripper's (the command :func:`tossopt.simulate` gives).

    Raises:
        InvalidRequest: a delay that is not a number, or that puts the command before the
            start or after the end of the motion.
        SimulationFailed: measuring the default delay, the ball never left the fingers.
    """
    release_time = float(plan.release.time)
    if opening_delay is None:
        delay, source = simulated_delay(plan), MEASURED
    else:
        delay, source = finite_number(opening_delay, "opening_delay", expected="a delay [s]"), GIVEN
    duration = float(plan.trajectory.duration)
    if not release_time - duration <= delay <= release_time:
        raise InvalidRequest(
            f"opening_delay {delay:g} s would command the gripper open at {release_time - delay:.4f} s, outside "
            f"the {duration:.3f} s motion (release at {release_time:.4f} s): give a delay between "
            f"{release_time - duration:.3f} and {release_time:.3f} s")
    return OpenCommand(time=release_time - delay, release_time=release_time, delay=delay, source=source)
