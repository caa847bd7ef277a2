"""The issue-3 evaluations, written to benchmarks/results/eval_*: the numbers the README quotes.

    python benchmarks/eval_grids.py            # full grids (about 8 minutes on 2 cores)
    python benchmarks/eval_grids.py --small    # the CI subsets, written as eval_*_small.*

Runs ``tossopt eval`` (``tossopt.eval.main``) on:

* ``reach``: the reachable grid, datasheet limits, tossopt (contact gripper, compensated release);
* ``seed``: the seed's 175 targets, seed limits, tossopt and the seed's own method side by side
  (its planner, velocity-step stroke and launch-angle release at −3, 0, +3, +6°).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from tossopt.eval import main as eval_main

RESULTS = Path(__file__).parent / "results"
RUNS = (("reach", "datasheet", "tossopt"), ("seed", "seed", "both"))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--small", action="store_true", help="the small CI grids")
    parser.add_argument("--workers", type=int, default=2)
    options = parser.parse_args()
    RESULTS.mkdir(exist_ok=True)
    for grid, limits, method in RUNS:
        stem = RESULTS / f"eval_{grid}_{limits}{'_small' if options.small else ''}"
        args = argparse.Namespace(grid=grid, robot="iiwa7", limits=limits, method=method,
                                  json=f"{stem}.json", markdown=f"{stem}.md", png=f"{stem}.png",
                                  small=options.small, workers=options.workers)
        eval_main(args)


if __name__ == "__main__":
    main()
