"""Write notebooks/*.ipynb from their jupytext "percent" sources notebooks/*.py (without outputs).

The ``.py`` files are the sources: they diff well and open in any editor (and in Jupyter with
jupytext). The ``.ipynb`` files are what a newcomer opens and what CI executes; both are
committed, and ``tests/test_notebooks.py`` checks that they agree.

    python scripts/make_notebooks.py            # rewrite every notebook from its source
    python scripts/make_notebooks.py --check    # exit 1 if a notebook differs from its source

The format is the subset of jupytext's percent format the sources use: a cell starts at a
line ``# %%`` (code) or ``# %% [markdown]``; markdown lines carry a ``# `` prefix; a commented
magic in a code cell (``# %matplotlib inline``) becomes the magic. No jupytext is needed.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

import nbformat

NOTEBOOKS = Path(__file__).resolve().parent.parent / "notebooks"
_CELL = re.compile(r"^# %%(?: \[(markdown)\])?\s*$")
_MAGIC = re.compile(r"^# (%[a-zA-Z].*)$")
KERNELSPEC = {"display_name": "Python 3", "language": "python", "name": "python3"}


def sources() -> list[Path]:
    """The notebook sources, in order."""
    return sorted(NOTEBOOKS.glob("[0-9][0-9]_*.py"))


def _strip_blank(lines: list[str]) -> str:
    while lines and not lines[0].strip():
        lines.pop(0)
    while lines and not lines[-1].strip():
        lines.pop()
    return "\n".join(lines)


def read_percent(text: str) -> nbformat.NotebookNode:
    """A notebook (nbformat 4, no outputs) from percent-format source text.

    Raises:
        ValueError: if there is code before the first cell marker, or a markdown line lacks
            its ``#`` prefix.
    """
    cells: list[tuple[str, list[str]]] = []
    for number, line in enumerate(text.splitlines(), start=1):
        match = _CELL.match(line)
        if match:
            cells.append(("markdown" if match.group(1) else "code", []))
            continue
        if not cells:
            if line.strip() and not line.startswith("#"):
                raise ValueError(f"line {number}: code before the first '# %%' cell marker")
            continue  # a header comment above the first cell (e.g. jupytext metadata) is not a cell
        kind, body = cells[-1]
        if kind == "markdown":
            if line.strip() and not line.startswith("#"):
                raise ValueError(f"line {number}: markdown lines must start with '#': {line!r}")
            body.append(line[2:] if line.startswith("# ") else line.lstrip("#"))
        else:
            magic = _MAGIC.match(line)
            body.append(magic.group(1) if magic else line)
    notebook = nbformat.v4.new_notebook()
    notebook.metadata = {"kernelspec": dict(KERNELSPEC), "language_info": {"name": "python"}}
    for kind, body in cells:
        source = _strip_blank(body)
        if kind == "markdown":
            notebook.cells.append(nbformat.v4.new_markdown_cell(source))
        else:
            notebook.cells.append(nbformat.v4.new_code_cell(source))
    for i, cell in enumerate(notebook.cells):
        cell.id = f"cell-{i:02d}"  # stable ids, so regenerating gives the same file
    return notebook


def render(source: Path) -> str:
    """The ``.ipynb`` text for one source file."""
    return nbformat.writes(read_percent(source.read_text()), version=4) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only check; exit 1 if a notebook is stale")
    args = parser.parse_args(argv)
    stale = []
    for source in sources():
        target = source.with_suffix(".ipynb")
        text = render(source)
        if target.exists() and target.read_text() == text:
            continue
        stale.append(target.name)
        if not args.check:
            target.write_text(text)
    if args.check and stale:
        print("stale notebooks (run python scripts/make_notebooks.py): " + ", ".join(stale), file=sys.stderr)
        return 1
    if not args.check:
        print(f"wrote {len(stale)} of {len(sources())} notebooks" + (f": {', '.join(stale)}" if stale else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
