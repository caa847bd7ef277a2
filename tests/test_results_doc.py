"""docs/results.md is what scripts/update_results.py writes from benchmarks/results/ now."""

import importlib.util
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _script():
    spec = importlib.util.spec_from_file_location("update_results", ROOT / "scripts" / "update_results.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_results_doc_is_what_the_script_writes_from_the_results_files_now():
    doc = ROOT / "docs" / "results.md"
    assert doc.is_file(), "docs/results.md is missing: run python scripts/update_results.py"
    assert doc.read_text() == _script().render(), "docs/results.md is stale: run python scripts/update_results.py"


def test_every_full_run_has_a_section_with_its_command_and_no_smoke_run_has_one():
    script = _script()
    text = script.render()
    titles = re.findall(r"^## (.+)$", text, re.M)
    for path in script.full_runs():
        first = path.read_text().strip().splitlines()[0]
        assert first.lstrip("#").strip() in titles, path.name
        command, _, _ = script.run_of(path, path.read_text())
        assert command.startswith("python "), f"{path.name} names no command"
    assert not [p for p in script.full_runs() if p.stem.endswith(("_quick", "_small"))]


def test_a_section_opens_with_the_command_and_commit_its_file_names(tmp_path, monkeypatch):
    script = _script()
    (tmp_path / "demo.md").write_text("# Demo\n\n`python benchmarks/demo.py -n 3` — commit `0123456789`, "
                                      "today.\n\n## Part\n\n![map](demo.png)\n")
    (tmp_path / "old.md").write_text("# Old (python examples/old.py --seed, at abcdef1)\n\n| a |\n|---|\n| 1 |\n")
    (tmp_path / "demo_quick.md").write_text("# Demo, quick\n")
    monkeypatch.setattr(script, "RESULTS", tmp_path)
    monkeypatch.setattr(script, "SECTIONS", (("demo", "python benchmarks/demo.py"),
                                             ("gone", "python benchmarks/gone.py")))
    text = script.render()
    assert [p.stem for p in script.full_runs()] == ["demo", "old"]
    assert "## Demo\n\n`python benchmarks/demo.py -n 3` — commit `0123456789`" in text
    assert "### Part" in text and "](../benchmarks/results/demo.png)" in text
    assert "`python examples/old.py --seed` — commit `abcdef1`." in text
    assert "Demo, quick" not in text
    assert "- `gone`: `python benchmarks/gone.py`" in text


def test_links_of_the_results_doc_point_at_files_that_exist():
    doc = ROOT / "docs" / "results.md"
    for target in re.findall(r"\]\((\.\./[^)\s]+)\)", doc.read_text()):
        assert (doc.parent / target).resolve().is_file(), target


def test_the_readme_headline_block_is_what_the_script_writes_from_the_results_files_now():
    readme = (ROOT / "README.md").read_text()
    assert "<!-- headline -->" in readme and "<!-- /headline -->" in readme
    assert _script().readme_with_headline(readme) == readme, "README headline is stale: run scripts/update_results.py"
