"""The notebooks run top to bottom, agree with their percent-format sources, and carry no outputs.

Each notebook is executed with nbclient in a fresh kernel, in small mode
(``TOSSOPT_NOTEBOOK_SMALL=1`` shrinks their grids), from a temporary directory so the files they
write (``_out/``) stay out of the checkout. Issue 4 asks that all of them run in CI within five
minutes together; each notebook has its share of that budget.
"""

from __future__ import annotations

import importlib.util
import time
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = ROOT / "notebooks"
CELL_TIMEOUT = 180  # s per cell; the slowest cells (reach maps, diagnoses) take well under a minute
BUDGET = {  # s per notebook in small mode; they sum to the 5 minutes
    "01_projectile_motion.ipynb": 40,
    "02_plan_one_throw.ipynb": 70,
    "03_seed_comparison.ipynb": 70,
    "04_goals_and_limits.ipynb": 120,
}


def _make_notebooks():
    spec = importlib.util.spec_from_file_location("make_notebooks", ROOT / "scripts" / "make_notebooks.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


NOTEBOOK_FILES = sorted(NOTEBOOKS.glob("[0-9][0-9]_*.ipynb"))


def test_there_are_at_least_four_notebooks_each_with_its_source_and_budget():
    names = [path.name for path in NOTEBOOK_FILES]
    assert len(names) >= 4
    assert sorted(BUDGET) == names
    assert sum(BUDGET.values()) <= 300
    assert sorted(p.with_suffix(".ipynb").name for p in _make_notebooks().sources()) == names


def test_every_notebook_is_what_its_percent_source_generates():
    make = _make_notebooks()
    for source in make.sources():
        committed = source.with_suffix(".ipynb").read_text()
        assert committed == make.render(source), (
            f"{source.with_suffix('.ipynb').name} differs from {source.name}: run python scripts/make_notebooks.py"
        )


def test_the_percent_reader_splits_cells_and_restores_magics():
    text = "# header\n\n# %% [markdown]\n# # Title\n#\n# text\n\n# %%\n# %matplotlib inline\nx = 1\n\n# %%\ny = 2\n"
    notebook = _make_notebooks().read_percent(text)
    assert [c.cell_type for c in notebook.cells] == ["markdown", "code", "code"]
    assert notebook.cells[0].source == "# Title\n\ntext"
    assert notebook.cells[1].source == "%matplotlib inline\nx = 1"
    assert notebook.cells[2].source == "y = 2"
    with pytest.raises(ValueError, match="before the first"):
        _make_notebooks().read_percent("x = 1\n# %%\n")


@pytest.mark.parametrize("path", NOTEBOOK_FILES, ids=lambda p: p.stem)
def test_notebook_is_committed_without_outputs(path):
    notebook = nbformat.read(path, as_version=4)
    for cell in notebook.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None, f"{path.name} has outputs: clear them"


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOK_FILES, ids=lambda p: p.stem)
def test_notebook_runs_top_to_bottom_in_small_mode_within_its_budget(path, tmp_path, monkeypatch):
    monkeypatch.setenv("TOSSOPT_NOTEBOOK_SMALL", "1")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    notebook = nbformat.read(path, as_version=4)
    client = NotebookClient(
        notebook, timeout=CELL_TIMEOUT, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    )
    started = time.perf_counter()
    client.execute()  # raises CellExecutionError, naming the cell, if any cell fails
    elapsed = time.perf_counter() - started
    print(f"{path.name}: {elapsed:.1f} s")
    outputs = [o for c in notebook.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    # every notebook shows figures; without "%matplotlib inline" they would print as bare reprs
    assert any("image/png" in o.get("data", {}) for o in outputs), f"{path.name} rendered no figure"
    assert elapsed <= BUDGET[path.name], f"{path.name} took {elapsed:.0f} s, over its {BUDGET[path.name]} s budget"
