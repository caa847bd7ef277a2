"""What the search budget costs in the long property run: of the budget-spent refusals that
``properties_long.py`` planned again with ``budget=None``, how many had a throw, per robot,
limits profile and height. With ``--before FILE`` (an earlier run's ``properties_long.json``,
e.g. from the git history), also the plans on the requests both runs made, per profile.
Reads the results files only (no planning); writes ``benchmarks/results/properties_budget_cost.md``.
Usage: ``python benchmarks/properties_budget_cost.py [--before FILE]``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from properties_long import request  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--before", default=None, help="an earlier run's properties_long.json to compare with")
    args = parser.parse_args()
    data = json.loads((HERE / "results" / "properties_long.json").read_text())
    seed = data.get("seed", 5)  # the run's request seed (5, the default, before it was recorded)
    groups: dict[tuple[str, str, str], list[dict]] = {}
    for r in data.get("unbounded", []):
        req = request(r["k"], seed)
        band = "beyond ±1 m" if abs(req["target"][2]) > 1.0 else "within ±1 m"
        groups.setdefault((req["robot"], req["limits"], band), []).append(r)
    rows = sorted(groups.items())
    total = sum(len(v) for _, v in rows)
    found = sum(r["found"] for _, v in rows for r in v)
    lines = [
        "# What the search budget costs (issue 5)",
        "",
        f"`python benchmarks/properties_budget_cost.py` — from the long run of commit `{data['commit']}` "
        f"({data['n']} requests, {data['time']}): the first {total} refusals whose search spent its "
        f"budget, planned again with `budget=None`; {found} had a throw.",
        "",
        "| robot | limits | height | re-planned | throw found | median time with `budget=None` [s] |",
        "|---|---|---|---|---|---|",
    ]
    for (robot, limits, band), members in rows:
        lines.append(f"| {robot} | {limits} | {band} | {len(members)} | {sum(r['found'] for r in members)} | "
                     f"{np.median([r['seconds'] for r in members]):.2f} |")
    if args.before:
        lines += _compare(json.loads(Path(args.before).read_text()), data, seed)
    text = "\n".join(lines) + "\n"
    print(text)
    (HERE / "results" / "properties_budget_cost.md").write_text(text)


def _compare(before: dict, now: dict, seed: int) -> list[str]:
    """Plans per profile on the requests both runs made (the same request generator and seed)."""
    old = {r["k"]: r["outcome"] == "plan" for r in before["results"]}
    new = {r["k"]: r["outcome"] == "plan" for r in now["results"]}
    shared = sorted(old.keys() & new.keys())
    counts: dict[tuple[str, str], list[int]] = {}
    for k in shared:
        req = request(k, seed)
        row = counts.setdefault((req["robot"], req["limits"]), [0, 0, 0, 0])
        row[0] += old[k]
        row[1] += new[k]
        row[2] += old[k] and not new[k]
        row[3] += new[k] and not old[k]
    out = ["", f"Plans on the {len(shared)} requests both runs made: commit `{before['commit']}` "
           f"({before['time']}) and this one.", "",
           "| robot | limits | plans before | plans now | lost | gained |", "|---|---|---|---|---|---|"]
    for (robot, limits), (a, b, c, d) in sorted(counts.items()):
        out.append(f"| {robot} | {limits} | {a} | {b} | {c} | {d} |")
    return out


if __name__ == "__main__":
    main()
