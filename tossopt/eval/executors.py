"""The executors of an evaluation: per-target jobs run here or in a local pool of processes.

A job is a tuple whose first item is its index; the function it runs returns a list of records
whose first has that ``index``. Workers are spawned: each imports tossopt afresh and builds its
own planner and scene, so a run starts at most four per CPU and no more than it has jobs.
"""

from __future__ import annotations

import multiprocessing
import os
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from ..errors import InvalidRequest


def max_workers() -> int:
    """The most worker processes a run may start: four per CPU here (each loads its own planner and scene)."""
    return 4 * (os.cpu_count() or 1)


def check_workers(workers: Any) -> int:
    """``workers`` as an int in ``[1, max_workers()]``, or :class:`InvalidRequest`."""
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
        raise InvalidRequest(f"workers must be a whole number of processes >= 1, got {workers!r}")
    if workers > max_workers():
        raise InvalidRequest(f"workers must be at most {max_workers()} (four per CPU here: each worker loads its own "
                             f"planner and scene), got {workers}")
    return int(workers)


def show_progress(done: int, total: int, started: float, label: str) -> None:
    """A one-line progress bar on stderr: ``done`` of ``total`` jobs, time since ``started`` and to go."""
    width = 30
    filled = int(width * done / max(total, 1))
    elapsed = time.perf_counter() - started
    eta = f"{elapsed / done * (total - done):4.0f} s" if done else "   ? s"
    print(f"\r  {label} [{'#' * filled}{'.' * (width - filled)}] {done}/{total}  {elapsed:5.0f} s"
          f"  eta {eta}", end="", file=sys.stderr, flush=True)


def run_pool(function: Callable[[Any], list[Any]], jobs: list[Any], *, workers: int = 2, label: str = "eval",
             progress: bool = True) -> list[Any]:
    """``function(job)`` (a list of records whose first has ``index``) over ``jobs`` in ``workers`` processes.

    Returns:
        The records, in job order.

    Raises:
        InvalidRequest: fewer than one worker.
    """
    workers = check_workers(workers)
    started = time.perf_counter()
    results: dict[int, list[Any]] = {}
    if progress:
        show_progress(0, len(jobs), started, label)
    if workers <= 1:
        for job in jobs:
            results[job[0]] = function(job)
            if progress:
                show_progress(len(results), len(jobs), started, label)
    else:
        # Spawned workers: each imports tossopt afresh and builds its own planner and scene.
        with multiprocessing.get_context("spawn").Pool(min(workers, len(jobs))) as pool:
            for records in pool.imap_unordered(function, jobs):
                results[records[0].index] = records
                if progress:
                    show_progress(len(results), len(jobs), started, label)
    if progress:
        print(file=sys.stderr)
    return [r for i in sorted(results) for r in results[i]]
