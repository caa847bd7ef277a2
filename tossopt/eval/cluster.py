"""Evaluations on a Ray cluster: the local pool's per-target jobs as Ray tasks.

Each job is the same tuple, run by the same module-level function, as in the local pool
(:func:`~tossopt.eval.executors.run_pool`); a task's records come back pickled, so a run's records
are the local run's, bit for bit (only their measured times differ). Ray's worker processes are
kept between tasks, so each builds its planner and scene once, as a pool's process does.

Without an address, a local cluster of ``workers`` CPUs is started for the run (once per process,
stopped when it ends), its workers importing tossopt from where this process does and running at
normal priority (Ray's default lowers its workers to niceness 15, so that on a shared machine any
other load took their CPU: the same throws ran 28 % slower than in the local pool's processes). With one
(``"auto"`` for a cluster started on this machine with ``ray start --head``, ``"HOST:6379"``, or
``"ray://HOST:10001"`` for Ray Client), every node needs the same tossopt and its dependencies
installed. If this process is already connected (``ray.init`` called before), that connection is used.
"""

from __future__ import annotations

import contextlib
import itertools
import logging
import os
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from ..errors import ExecutorUnavailable

RAY_INSTALL = "pip install 'tossopt[ray]' (or pip install ray)"


def require_ray() -> Any:
    """The ``ray`` module, or :class:`~tossopt.errors.ExecutorUnavailable` saying how to install it."""
    try:
        import ray
    except ImportError as exc:
        raise ExecutorUnavailable(f"executor='ray' needs Ray, which is not installed: {RAY_INSTALL}, or use "
                                  f"executor='local' (processes on this machine)") from exc
    return ray


def worker_path() -> str:
    """The ``PYTHONPATH`` of a local cluster's workers: where this process imports tossopt from, then its own."""
    import tossopt

    source = str(Path(tossopt.__file__).resolve().parent.parent)
    paths = [source, *(p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p)]
    return os.pathsep.join(dict.fromkeys(paths))


@contextlib.contextmanager
def inherited(python_path: str) -> Iterator[None]:
    """``PYTHONPATH`` set to ``python_path`` while a local cluster starts: its processes inherit it."""
    before = os.environ.get("PYTHONPATH")
    os.environ["PYTHONPATH"] = python_path
    try:
        yield
    finally:
        if before is None:
            del os.environ["PYTHONPATH"]
        else:
            os.environ["PYTHONPATH"] = before


def connect(address: str | None, workers: int) -> Any:
    """The ``ray`` module, connected: to ``address``, or to a local cluster of ``workers`` CPUs started now.

    Raises:
        ExecutorUnavailable: Ray is not installed, or no cluster answers at ``address``.
    """
    ray = require_ray()
    if ray.is_initialized():
        return ray
    try:
        if address is None:
            # "local": a new cluster even where one started with `ray start` runs (ray.init() would join it).
            with inherited(worker_path()):
                ray.init(address="local", num_cpus=workers, include_dashboard=False, logging_level=logging.WARNING,
                         _system_config={"worker_niceness": 0})
        else:
            ray.init(address=address, logging_level=logging.WARNING)
    except ConnectionError as exc:
        raise ExecutorUnavailable(f"no Ray cluster answered at {address!r} ({exc}): start one there "
                                  f"(ray start --head), give its address, or leave the address out for a "
                                  f"local cluster") from exc
    return ray


def run_on_ray(function: Callable[[Any], list[Any]], jobs: list[Any], *, workers: int, address: str | None,
               collect: Callable[[list[Any]], None]) -> None:
    """``function(job)`` for each job as a Ray task, at most ``workers`` at once, ``collect`` called on each result.

    Results arrive in the order tasks finish; ``collect`` files them by index.

    Raises:
        ExecutorUnavailable: Ray is not installed, or no cluster answers at ``address``.
    """
    ray = connect(address, workers)
    task = ray.remote(num_cpus=1)(function)
    waiting = iter(jobs)
    running = [task.remote(job) for job in itertools.islice(waiting, workers)]
    while running:
        finished, running = ray.wait(running, num_returns=1)
        for ref in finished:
            collect(ray.get(ref))
            running += [task.remote(job) for job in itertools.islice(waiting, 1)]
