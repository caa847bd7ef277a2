"""The executors of an evaluation: per-target jobs run here, in a local pool of processes, or on Ray.

A job is a tuple whose first item is its index; the function it runs returns a list of records
whose first has that ``index``. Workers build their own planner and scene: the local pool's are
spawned (each imports tossopt afresh), so a run starts at most four per CPU and no more than it
has jobs. ``executor="ray"`` runs the same jobs as Ray tasks (:mod:`~tossopt.eval.cluster`), so
its records are the local run's, bit for bit.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable
from typing import Any

import numpy as np

from ..errors import InvalidRequest
from ..progress import progress_bar

EXECUTORS = ("local", "ray")
"""``local``: processes on this machine (the default; needs nothing more). ``ray``: tasks on a Ray
cluster, a local one started for the run or an existing one at an address (``pip install 'tossopt[ray]'``)."""


def max_workers() -> int:
    """The most worker processes a run here may start: four per CPU (each loads its own planner and scene)."""
    return 4 * (os.cpu_count() or 1)


def check_executor(executor: Any, address: Any = None) -> str:
    """``executor`` if it is one of :data:`EXECUTORS` and ``address`` fits it, or :class:`InvalidRequest`.

    ``address``: a Ray cluster's address (``"auto"``, ``"HOST:PORT"`` or ``"ray://HOST:PORT"``), or
    None to start a local cluster; only with ``executor="ray"``.
    """
    if not isinstance(executor, str) or executor not in EXECUTORS:
        raise InvalidRequest(f"executor must be one of {', '.join(repr(e) for e in EXECUTORS)}, got {executor!r}")
    if address is not None and (not isinstance(address, str) or not address.strip()):
        raise InvalidRequest(f"the Ray address must be a non-empty string such as 'auto' or 'HOST:6379', "
                             f"got {address!r}")
    if address is not None and executor != "ray":
        raise InvalidRequest(f"a Ray address ({address!r}) needs executor='ray', not {executor!r}")
    return executor


def check_workers(workers: Any, executor: str = "local", address: str | None = None) -> int:
    """``workers`` as an int >= 1, or :class:`InvalidRequest`.

    On this machine (the local pool, or a Ray cluster started here) at most :func:`max_workers`;
    on an existing Ray cluster (``address`` given) as many as it has room for.
    """
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
        raise InvalidRequest(f"workers must be a whole number of processes >= 1, got {workers!r}")
    if workers > max_workers() and (executor != "ray" or address is None):
        raise InvalidRequest(f"workers must be at most {max_workers()} (four per CPU here: each worker loads its own "
                             f"planner and scene), got {workers}; give a Ray cluster's address for more")
    return int(workers)


def run_pool(function: Callable[[Any], list[Any]], jobs: list[Any], *, workers: int = 2, label: str = "eval",
             progress: bool = True, unit: str = "target", executor: str = "local",
             address: str | None = None) -> list[Any]:
    """``function(job)`` (a list of records whose first has ``index``) over ``jobs`` on ``workers`` workers.

    Args:
        function: a module-level function (the workers import it by name).
        jobs: tuples whose first item is the job's index.
        workers: jobs run at once: processes here, or Ray tasks.
        label: the progress bar's name; ``unit``: what one job is, for its rate.
        progress: a bar with the rate and time left on stderr, when it is a terminal.
        executor: ``"local"`` (one process with ``workers=1``, else a spawned pool) or ``"ray"``.
        address: with ``"ray"``, an existing cluster's address; None starts a local cluster of
            ``workers`` CPUs (once per process; it stops when the process ends).

    Returns:
        The records, in job order.

    Raises:
        InvalidRequest: fewer than one worker, or an unknown executor.
        ExecutorUnavailable: ``executor="ray"`` without Ray installed, or no cluster at ``address``.
    """
    executor = check_executor(executor, address)
    workers = check_workers(workers, executor, address)
    results: dict[int, list[Any]] = {}
    with progress_bar(len(jobs), label, enabled=progress, unit=unit) as bar:
        def collect(records: list[Any]) -> None:
            results[records[0].index] = records
            bar.update()

        if executor == "ray":
            from .cluster import run_on_ray

            run_on_ray(function, jobs, workers=workers, address=address, collect=collect)
        elif workers <= 1:
            for job in jobs:
                collect(function(job))
        else:
            # Spawned workers: each imports tossopt afresh and builds its own planner and scene.
            with multiprocessing.get_context("spawn").Pool(min(workers, len(jobs))) as pool:
                for records in pool.imap_unordered(function, jobs):
                    collect(records)
    return [r for i in sorted(results) for r in results[i]]
