"""Write ``docs/results.md`` from the benchmarks' results files, ``benchmarks/results/*.md``.

One section per full run's results file (the ``*_quick`` and ``*_small`` files are the smoke
runs' and stay out), in the order of :data:`SECTIONS` and then any other file by name. Each
section is the file as its script wrote it, under its own title, opening with the command that
produced it and the commit it ran at (read from the file; the section says so where the file
names no commit). Headings inside a file move one level down and its relative links are pointed at
``benchmarks/results/``. A benchmark of :data:`SECTIONS` with no full run yet is listed with its
command. ``tests/test_results_doc.py`` fails when ``docs/results.md`` differs from what this
script writes, so the page cannot go stale.

    python scripts/update_results.py            # rewrite docs/results.md and the README's headline block
    python scripts/update_results.py --check    # exit 1 if docs/results.md is not what it would write
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"
DOC = ROOT / "docs" / "results.md"

SECTIONS = (
    ("planner_domain", "python benchmarks/planner_domain.py"),
    ("line_verdicts", "python benchmarks/line_verdicts.py"),
    ("planner_accuracy", "python benchmarks/planner_accuracy.py"),
    ("planner_reach", "python benchmarks/planner_reach.py"),
    ("planner_threads", "python benchmarks/planner_threads.py"),
    ("properties_long", "python benchmarks/properties_long.py"),
    ("collision_survey", "python benchmarks/collision_survey.py"),
    ("sim_throws", "python benchmarks/sim_throws.py"),
    ("eval_reach_datasheet", "python benchmarks/eval_grids.py"),
    ("eval_seed_seed", "python benchmarks/eval_grids.py"),
    ("seed_drake", "python benchmarks/seed_drake.py"),
    ("seed_drake_variants", "python benchmarks/seed_drake.py --variants-only"),
    ("robustness", "python benchmarks/robustness.py"),
    ("ray_scale_full", "python benchmarks/ray_scale.py --full"),
    ("ray_scale", "python benchmarks/ray_scale.py"),
    ("robust_plans", "python benchmarks/robust_plans.py"),
    ("viz_export", "python benchmarks/viz_export.py"),
    ("export_speed", "python benchmarks/export_speed.py"),
)
"""The results files in the page's order, each with the command that writes it."""

_HEADER = re.compile(r"^`(?P<command>python [^`]+)` — commit `(?P<commit>[0-9a-f]{7,40})`", re.M)
"""The header line of :func:`benchmarks.planner_common.header` and of the scripts that follow it."""
_TITLE_RUN = re.compile(r"\((?P<command>python [^,()]+), at (?P<commit>[0-9a-f]{7,40})\)")
"""A run named in a title instead: ``# Title (python script.py --flag, at abc1234)``."""
_COMMAND = re.compile(r"^`(?P<command>python [^`]+)`", re.M)
"""A header line that names the command but no commit."""
_LINK = re.compile(r"(!?\[[^\]]*\])\((?!https?:|#|/|mailto:)([^)\s]+)\)")


def full_runs() -> list[Path]:
    """The full runs' results files, in the page's order."""
    files = {p.stem: p for p in RESULTS.glob("*.md") if not p.stem.endswith(("_quick", "_small"))}
    known = [files.pop(stem) for stem, _ in SECTIONS if stem in files]
    return known + [files[stem] for stem in sorted(files)]


def run_of(path: Path, text: str) -> tuple[str, str, bool]:
    """The command and commit a results file names (``""`` for what it does not name), and
    whether the file's own text opens with them (then the section adds no line of its own)."""
    match = _HEADER.search(text)
    if match is not None:
        return match["command"], match["commit"], True
    lines = text.splitlines()
    match = _TITLE_RUN.search(lines[0] if lines else "")
    if match is not None:
        return match["command"].strip(), match["commit"], False
    match = _COMMAND.search(text)
    if match is not None:
        return match["command"], "", True
    return dict(SECTIONS).get(path.stem, ""), "", False


def opening(command: str, commit: str, in_header: bool) -> str:
    """The section's first line, where the file's own text does not open with its command and commit."""
    if in_header and commit:
        return ""
    if commit:
        return f"`{command}` — commit `{commit}`.\n\n"
    if command:
        return (f"**This file names no commit** (it was written before its script recorded one): rerun `{command}` "
                "to measure a known commit.\n\n")
    return "**This file names neither the command nor the commit that wrote it.**\n\n"


def section(path: Path) -> str:
    """One results file as a section of the page."""
    text = path.read_text().strip()
    command, commit, in_header = run_of(path, text)
    lines = text.splitlines()
    titled = bool(lines) and lines[0].startswith("#")
    title = lines[0].lstrip("#").strip() if titled else path.stem
    body = "\n".join(lines[1:] if titled else lines).strip()
    body = re.sub(r"^(#+) ", r"#\1 ", body, flags=re.M)
    body = _LINK.sub(lambda m: f"{m[1]}(../benchmarks/results/{m[2]})", body)
    source = f"[`benchmarks/results/{path.name}`](../benchmarks/results/{path.name})"
    return f"## {title}\n\n{opening(command, commit, in_header)}{body}\n\nFrom {source}.\n"


def render() -> str:
    """The whole of ``docs/results.md``."""
    runs = full_runs()
    present = {p.stem for p in runs}
    missing = [(stem, command) for stem, command in SECTIONS if stem not in present]
    parts = [
        "# Results\n\n"
        "Every table on this page is written by a script in `benchmarks/` (or `examples/`) into "
        "`benchmarks/results/`, and copied here by `python scripts/update_results.py`; "
        "`tests/test_results_doc.py` fails when this page differs from what that script writes. Each "
        "section opens with the command that produced it and the commit it ran at: rerun the command to "
        "check its figures. Times are wall clock on the machine named there, which is shared, so only "
        "figures measured side by side in one run compare.\n",
        "\n".join(f"- [{_title(p)}](#{_anchor(_title(p))})" for p in runs) + "\n",
    ]
    parts += [section(p) for p in runs]
    if missing:
        parts.append("## Not run yet at full size\n\n" + "\n".join(
            f"- `{stem}`: `{command}`" for stem, command in missing) + "\n")
    return "\n".join(parts)


def _title(path: Path) -> str:
    first = path.read_text().strip().splitlines()[0]
    return first.lstrip("#").strip() if first.startswith("#") else path.stem


def _anchor(title: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    kept = re.sub(r"[^\w\- ]", "", title.lower())
    return kept.replace(" ", "-")


README = ROOT / "README.md"
_HEADLINE = re.compile(r"(<!-- headline -->\n)(.*?)(<!-- /headline -->)", re.S)


def _load(stem: str) -> tuple[dict, str] | None:
    """A benchmark's JSON results (the full run's, else the quick one's) and which it was."""
    import json

    for suffix, kind in (("", "full run"), ("_quick", "quick run")):
        path = RESULTS / f"{stem}{suffix}.json"
        if path.is_file():
            return json.loads(path.read_text()), kind
    return None


def headline() -> str:
    """The README's table of headline results, from the results files (the rows they hold)."""
    rows, sources = [], []
    domain = _load("planner_domain")
    if domain is not None:
        data, kind = domain
        commit = data.get("environment", {}).get("commit", "")[:7]
        sources.append(f"the planner's rows: the {kind} of `benchmarks/planner_domain.py` at `{commit}`")
        for quantity, value, target, met in data["targets"]:
            if target:
                rows.append((quantity, value, f"{target}: {met}"))
    verdicts = _load("line_verdicts")
    if verdicts is not None:
        data, kind = verdicts
        excluded = [r for r in data["rows"] if r["excluded"]]
        wrong = sum(r["reference"]["planned"] for r in excluded)
        rows.append(("the seed's line: requests refused in closed form that the exhaustive reference plans",
                     f"{wrong} of {len(excluded)} (of {len(data['rows'])} requests)",
                     "0: " + ("met" if not wrong else "NOT met")))
        sources.append(f"the line: the {kind} of `benchmarks/line_verdicts.py`")
    reach = _load("planner_reach")
    if reach is not None:
        data, kind = reach
        for row in data["results"]:
            if (row["robot"], row["limits"], row["stroke"], row["height"], row["angle"]) == (
                    "iiwa7", "datasheet", "free", 0.0, -45.0) and row.get("cold") is not None:
                rows.append((f"verified reach of iiwa 7 at z = 0, −45° (heading {row['heading']:.0f}°)",
                             f"{row['cold']:.2f} m", "≥ 3.1 m: " + ("met" if row["cold"] >= 3.1 else "NOT met")))
                sources.append(f"the reach: the {kind} of `benchmarks/planner_reach.py`")
                break
    arms = _load("arm_reach_coverage")
    if arms is not None:
        data, kind = arms
        for name, arm in data["arms"].items():
            level = [r for r in arm["reach"]
                     if r["height"] == 0.0 and r["angle"] == -45.0 and r.get("cold") is not None]
            if level:
                least = min(r["cold"] for r in level)
                headings = ", ".join(f"{r['heading']:.0f}°" for r in level)
                rows.append((f"verified reach of {name} at z = 0, −45° (least over headings {headings})",
                             f"{least:.2f} m", ""))
            cov = arm["coverage"]
            rows.append((f"{name}: reference hits that plan() hits too", f"{cov['both']}/{cov['reference_hits']} = "
                         f"{100 * cov['share']:.1f} %", "≥ 99 %: " + ("met" if cov["share"] >= 0.99 else "NOT met")))
        sources.append(f"the arms: the {kind} of `benchmarks/arm_reach_coverage.py`")
    sim = _load("sim_throws")
    if sim is not None:
        summary = sim[0]["summary"]
        rows.append(("simulated throws that land in MuJoCo",
                     f"{summary['landed']}/{summary['targets']}, RMS {summary['rms_xy_error_cm']:.2f} cm", ""))
        sources.append("the simulated throws: `benchmarks/sim_throws.py`")
    robust = _load("robust_plans")
    if robust is not None:
        data, kind = robust
        summary, jitter = data["summary"], data["jitter"] * 1e3
        paired = summary["robust"]["paired_rms_cm"]
        plain = summary["plain"]["paired_rms_cm"]
        worst20 = max(paired["delay -20 ms"], paired["delay +20 ms"])
        rows.append((f"plans robust to {jitter:g} ms of release error: RMS XY in MuJoCo with the gripper 20 ms early "
                     "or late, open loop (plain plans of the same targets)",
                     f"{worst20:.2f} cm ({max(plain['delay -20 ms'], plain['delay +20 ms']):.2f} cm)",
                     "≤ 3 cm: " + ("met" if worst20 <= 3 else "NOT met")))
        reach_row = summary["reach"]
        rows.append(("reach robust plans keep at z = 0, −45°",
                     f"{reach_row['robust']:.2f} of {reach_row['plain']:.2f} m = {reach_row['share']:.0%}",
                     "≥ 80 %: " + ("met" if reach_row["met"] else "NOT met")))
        if "plan_time_ratio" in summary:
            times, ratio = summary["plan_time_median"], summary["plan_time_ratio"]
            rows.append(("plan time of robust plans over plain ones (medians over the targets both planned)",
                         f"{ratio:.2f}× ({times['robust'] * 1e3:.0f} / {times['plain'] * 1e3:.0f} ms)",
                         "≤ 2×: " + ("met" if ratio <= 2 else "NOT met")))
        sources.append(f"the robust plans: the {kind} of `benchmarks/robust_plans.py`")
    threads = _load("planner_threads")
    if threads is not None:
        data, kind = threads
        wrong = len(data["differ"]) + len(data["crashes"])
        rows.append(("8 threads through one planner: answers that differ from one thread's, crashes",
                     f"{len(data['differ'])}, {len(data['crashes'])}", "0: " + ("met" if not wrong else "NOT met")))
        sources.append(f"the threads: the {kind} of `benchmarks/planner_threads.py`")
    export = _load("export_speed")
    if export is not None:
        data, kind = export
        wall, cpu = (max(r[key] for r in data["rows"]) for key in ("median_ms", "cpu_median_ms"))
        exact = sum(r["exact"] for r in data["rows"])
        rows.append(("export to a robot: `plan.export` of the slowest format, median CPU / wall time [ms]",
                     f"{cpu:.1f} / {wall:.1f} (round trips exact: {exact}/{len(data['rows'])})",
                     "≤ 50 ms: " + "; ".join(f"{what} {'met' if value <= 50 else 'NOT met'}"
                                              for what, value in (("CPU", cpu), ("wall", wall)))))
        sources.append(f"the export: the {kind} of `benchmarks/export_speed.py`")
    scale = _load("ray_scale_full") or _load("ray_scale")  # the whole robustness benchmark's, else the 6 targets
    if scale is not None:
        data = scale[0]
        summary = data["summary"]
        rows.append((f"the robustness benchmark on a local Ray cluster of {data['workers']} workers: wall time, "
                     "its start included, over the local pool's; throws/s per Ray worker; records identical",
                     f"{summary['ratio']:.2f}×; {summary['throws_per_second_per_worker_ray']:.2f}; "
                     f"{'yes' if data['identical'] else 'NO'}",
                     f"≤ {data['bound']:g}×: " + ("met" if summary["ratio"] <= data["bound"] else "NOT met")))
        sources.append(f"Ray: `benchmarks/ray_scale.py` ({data['targets']} targets)")
    lines = ["| result | value | target |", "|---|---|---|"]
    lines += [f"| {a} | {b} | {c} |" for a, b, c in rows]
    lines += ["", "From " + "; ".join(sources) + "."] if sources else []
    return "\n".join(lines) + "\n"


def readme_with_headline(text: str) -> str:
    """The README's text with its headline block rewritten."""
    return _HEADLINE.sub(lambda m: m[1] + headline() + m[3], text)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="exit 1 if docs/results.md is not what it would write")
    args = parser.parse_args()
    text = render()
    readme = README.read_text()
    if args.check:
        stale = [path for path, now, wanted in ((DOC, DOC.read_text() if DOC.is_file() else "", text),
                                                 (README, readme, readme_with_headline(readme))) if now != wanted]
        for path in stale:
            print(f"{path.relative_to(ROOT)} is stale: run python scripts/update_results.py", file=sys.stderr)
        return 1 if stale else 0
    DOC.parent.mkdir(exist_ok=True)
    DOC.write_text(text)
    README.write_text(readme_with_headline(readme))
    print(f"wrote {DOC.relative_to(ROOT)} ({len(text.splitlines())} lines) and the README's headline results")
    return 0


if __name__ == "__main__":
    sys.exit(main())
