"""Shared helpers of the benchmarks: the environment measured, targets, tables, result files.

Not a public module: the scripts in ``benchmarks/`` import it from their own folder.
"""

from __future__ import annotations

import json
import math
import os
import platform
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results"
REPO = HERE.parent


def git_state() -> dict[str, Any]:
    """Which tossopt is measured: its folder, commit, and whether it differs from the commit.

    Normally the repository's working tree as it is on disk (``tossopt_dirty`` says whether it has
    uncommitted changes). To measure a fixed commit while others edit the tree, export it
    (``git archive HEAD | tar -x -C SNAP``, ``git rev-parse HEAD > SNAP/.commit``) and run with
    ``PYTHONPATH=SNAP``; the commit is then read from ``SNAP/.commit``.
    """
    import tossopt
    source = Path(tossopt.__file__).resolve().parent.parent
    if source != REPO:
        stamp = source / ".commit"
        commit = stamp.read_text().strip() if stamp.is_file() else ""
        return {"tossopt_source": _where(source), "commit": commit, "tossopt_dirty": False,
                "dirty_files": [], "snapshot": True}
    def run(*args: str) -> str:
        try:
            return subprocess.run(["git", *args], cwd=REPO, capture_output=True, text=True,
                                  check=True).stdout.strip()
        except (OSError, subprocess.CalledProcessError):
            return ""
    commit = run("rev-parse", "HEAD")
    if not commit and (REPO / ".commit").is_file():  # an exported snapshot run with its own scripts
        return {"tossopt_source": _where(source), "commit": (REPO / ".commit").read_text().strip(),
                "tossopt_dirty": False, "dirty_files": [], "snapshot": True}
    dirty = run("status", "--porcelain", "--untracked-files=no", "--", "tossopt")
    return {"tossopt_source": _where(source), "commit": commit, "tossopt_dirty": bool(dirty),
            "dirty_files": dirty.splitlines(), "snapshot": False}


def environment() -> dict[str, Any]:
    import casadi
    import pinocchio
    import scipy
    try:
        load = os.getloadavg()
    except OSError:
        load = (math.nan,) * 3
    return {
        "python": sys.version.split()[0], "platform": platform.platform(),
        "cpu_count": os.cpu_count(), "load_average_at_start": list(load),
        "numpy": np.__version__, "scipy": scipy.__version__, "casadi": casadi.__version__,
        "pinocchio": pinocchio.__version__, **git_state(),
        "date_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }


def random_targets(rng: np.random.Generator, n: int, distance: tuple[float, float],
                   height: tuple[float, float], heading: tuple[float, float] = (-math.pi, math.pi)
                   ) -> np.ndarray:
    """``n`` targets [m] with uniform horizontal distance, heading and height: shape (n, 3)."""
    d = rng.uniform(*distance, n)
    h = rng.uniform(*heading, n)
    z = rng.uniform(*height, n)
    return np.column_stack([d * np.cos(h), d * np.sin(h), z])


def markdown_table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    def cell(v: Any) -> str:
        if isinstance(v, float):
            if math.isnan(v):
                return "–"
            return f"{v:.4g}"
        return str(v)
    lines = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in rows]
    return "\n".join(lines)


def percentile(values: Sequence[float], q: float) -> float:
    return float(np.percentile(np.asarray(values, float), q)) if len(values) else math.nan


def jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return v if math.isfinite(v) else None
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def write_results(name: str, quick: bool, data: dict[str, Any], markdown: str) -> tuple[Path, Path]:
    """Write ``results/<name>[_quick].json`` and ``.md``; return their paths."""
    RESULTS.mkdir(parents=True, exist_ok=True)
    stem = name + ("_quick" if quick else "")
    json_path, md_path = RESULTS / f"{stem}.json", RESULTS / f"{stem}.md"
    json_path.write_text(json.dumps(jsonable(data), indent=1) + "\n")
    md_path.write_text(markdown.rstrip() + "\n")
    return json_path, md_path


def header(title: str, command: str, env: dict[str, Any]) -> str:
    dirty = " (tossopt/ had uncommitted changes)" if env.get("tossopt_dirty") else ""
    if env.get("snapshot"):
        dirty = " (exported snapshot of that commit)"
    return (f"# {title}\n\n`{command}` — commit `{env.get('commit', '')[:10]}`{dirty}, "
            f"{env['date_utc']}, Python {env['python']}, CasADi {env['casadi']}, "
            f"Pinocchio {env['pinocchio']}, {env['cpu_count']} CPUs, load average at start "
            f"{env['load_average_at_start'][0]:.2f}.\n")


class Progress:
    """A progress bar over ``total`` steps with their rate and the time left (tqdm's; only on a terminal).

    ``step(note)`` counts one done; the bar closes itself at the last. ``every``: the least time
    [s] between two redraws.
    """

    def __init__(self, total: int, label: str, every: float = 1.0) -> None:
        from tossopt.progress import progress_bar

        self.total, self.done = total, 0
        self.bar = progress_bar(total, label, every=every)

    def step(self, note: str = "") -> None:
        self.done += 1
        if note:
            self.bar.set_postfix_str(note, refresh=False)
        self.bar.update()
        if self.done >= self.total:
            self.bar.close()


def _where(source: Path) -> str:
    """Which tossopt was measured, without naming this machine's folders."""
    return "this checkout" if source == REPO else "an exported snapshot"


def run_jobs(function: Any, jobs: list[Any], workers: int, progress: Progress) -> list[Any]:
    """``function`` over ``jobs`` on ``workers`` processes (in order of completion), stepping ``progress``."""
    from multiprocessing import Pool

    results = []
    if workers > 1:
        with Pool(workers) as pool:
            for result in pool.imap_unordered(function, jobs):
                results.append(result)
                progress.step()
    else:
        for job in jobs:
            results.append(function(job))
            progress.step()
    return results

