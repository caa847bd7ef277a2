"""The seed paper's scenarios, planned by tossopt under the seed's limits and under the real ones.

    python examples/paper_scenarios.py            # tossopt only
    python examples/paper_scenarios.py --seed     # and the seed's own method, simulated alongside

Under ``limits="seed"`` (the seed's relaxed, non-physical limits) each throw tossopt plans is
simulated in MuJoCo. Under ``limits="datasheet"`` (the real iiwa 7) most requests are out of
reach, and the planner says why: how far the arm can throw there and which limits bind.
"""

from __future__ import annotations

import argparse

from tossopt.eval import outcome_table, run_scenarios


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", action="store_true", help="also simulate the seed's own method")
    args = parser.parse_args()
    outcomes = []
    for limits in ("seed", "datasheet"):
        outcomes += run_scenarios(limits, seed_baseline=args.seed)
    print(outcome_table(outcomes))
    print()
    for outcome in outcomes:
        print(f"{outcome.scenario.name} ({outcome.limits} limits): {outcome.describe()}")


if __name__ == "__main__":
    main()
