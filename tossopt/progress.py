"""Progress bars on long work (evaluations, reach maps, benchmarks): tqdm's, in one place.

A bar shows the jobs done of all, their rate and the time left on stderr, and only on a
terminal: tqdm's ``disable=None`` turns it off when stderr is a file or a pipe, so logs and CI
output stay clean.
"""

from __future__ import annotations

from typing import Any


def progress_bar(total: int, label: str, *, enabled: bool = True, unit: str = "job", every: float = 0.5) -> Any:
    """A tqdm bar over ``total`` steps named ``label``; step it with ``bar.update()``, end it with ``bar.close()``.

    Args:
        total: the number of steps.
        label: what runs, shown before the bar.
        enabled: False for no bar at all; True for a bar when stderr is a terminal.
        unit: what one step is, for the rate (``job/s``).
        every: the least time [s] between two redraws.

    Returns:
        A ``tqdm.tqdm`` (also a context manager).
    """
    from tqdm import tqdm

    return tqdm(total=total, desc=f"  {label}", unit=unit, disable=None if enabled else True, mininterval=every,
                dynamic_ncols=True)
