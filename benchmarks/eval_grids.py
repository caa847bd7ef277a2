"""The evaluations in simulation, written to benchmarks/results/eval_*: the seed's error table.

    python benchmarks/eval_grids.py            # full grids (about 8 minutes on 2 cores)
    python benchmarks/eval_grids.py --small    # the CI subsets, written as eval_*_small.*

Runs ``tossopt eval`` (``tossopt.eval.main``) on:

* ``reach``: the reachable grid, datasheet limits, tossopt (contact gripper, compensated release);
* ``seed``: the seed's 175 targets, seed limits, tossopt and the seed's own method side by side
  (its planner, velocity-step stroke and launch-angle release at −3, 0, +3, +6°).

Each Markdown file gets a line under its title naming this command, the ``tossopt eval`` run
and the commit measured.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from planner_common import RESULTS, environment, header  # noqa: E402

from tossopt.eval import main as eval_main  # noqa: E402

RUNS = (("reach", "datasheet", "tossopt"), ("seed", "seed", "both"))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--small", action="store_true", help="the small CI grids")
    parser.add_argument("--workers", type=int, default=2)
    options = parser.parse_args()
    RESULTS.mkdir(exist_ok=True)
    command = "python benchmarks/eval_grids.py" + (" --small" if options.small else "") + (
        f" --workers {options.workers}" if options.workers != 2 else "")
    for grid, limits, method in RUNS:
        env = environment()
        stem = RESULTS / f"eval_{grid}_{limits}{'_small' if options.small else ''}"
        args = argparse.Namespace(grid=grid, robot="iiwa7", limits=limits, method=method,
                                  json=f"{stem}.json", markdown=f"{stem}.md", png=f"{stem}.png",
                                  small=options.small, workers=options.workers)
        eval_main(args)
        markdown = Path(f"{stem}.md")
        title, _, rest = markdown.read_text().partition("\n")
        run = (f"tossopt eval --grid {grid} --robot iiwa7 --limits {limits} --method {method}"
               f"{' --small' if options.small else ''} --workers {options.workers}")
        stamp = header(title.lstrip("# ").strip(), command, env).rstrip("\n")
        markdown.write_text(f"{stamp} The run: `{run}`.\n{rest}")


if __name__ == "__main__":
    main()
