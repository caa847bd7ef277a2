"""The README tells the truth: its snippet prints what it shows, its commands parse, its links,
scripts and API names exist, and what it says about set-up holds."""

from __future__ import annotations

import builtins
import dataclasses
import importlib
import inspect
import re
import shlex
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
TEXT = README.read_text(encoding="utf-8")

FENCED = re.compile(r"^```(\w*)\n(.*?)^```", re.S | re.M)
INLINE = re.compile(r"`([^`\n]+)`")


def _prose() -> str:
    """The README without its fenced blocks (so inline spans are not read inside them)."""
    return FENCED.sub("", TEXT)


def _spans() -> list[str]:
    return INLINE.findall(_prose())


def _snippet() -> tuple[str, str]:
    match = re.search(r"<!-- snippet -->\s*```python\n(.*?)```\s*```text\n(.*?)```", TEXT, re.S)
    if match is None:
        pytest.fail("README has no snippet block followed by its output")
    return match.group(1), match.group(2)


def test_readme_snippet_prints_what_the_readme_shows(tmp_path):
    # Run where a user would, outside the checkout: the snippet imports the installed package.
    code, shown = _snippet()
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=600, check=False, cwd=tmp_path
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == shown.strip()


# --- the command line -------------------------------------------------------------------------


def _command_lines() -> list[list[str]]:
    """Every ``tossopt ...`` invocation the README shows, in shell blocks or inline, as argv."""
    pieces = [body for kind, body in FENCED.findall(TEXT) if kind in ("bash", "sh", "shell", "console")]
    pieces += _spans()
    found = []
    for piece in pieces:
        for line in piece.splitlines():
            line = line.split("#", 1)[0] if line.lstrip().startswith("#") else line
            for part in re.split(r"&&|\|\||;", line):
                words = shlex.split(part)
                if words[:1] == ["tossopt"]:
                    found.append(words[1:])
    return found


def _parse(argv: list[str]) -> Any:
    from tossopt.cli import build_parser

    try:
        return build_parser().parse_args(argv)
    except SystemExit as exc:  # argparse's way of refusing
        pytest.fail(f"`tossopt {shlex.join(argv)}` in the README does not parse (exit {exc.code})")


def test_every_tossopt_command_line_in_the_readme_parses_with_the_cli_parser():
    lines = _command_lines()
    assert lines, "the README shows no tossopt command"
    for argv in lines:
        _parse(argv)


def test_the_readme_shows_every_command_of_the_cli_and_no_other():
    from tossopt.cli import COMMANDS

    shown = {argv[0] for argv in _command_lines()}
    assert shown == set(COMMANDS)


def test_every_option_the_readme_names_is_an_option_of_a_command_with_those_choices():
    # Each inline span of options, e.g. `--robot iiwa7|iiwa14`, must parse for some command, with each
    # of its alternatives; the commands' positional arguments come from the README's own lines.
    positionals: dict[str, list[str]] = {}
    for argv in _command_lines():
        positionals.setdefault(argv[0], [argv[0], *[w for w in argv[1:] if re.fullmatch(r"-?[\d.]+", w)][:3]])
    spans = [span for span in _spans() if span.startswith("--")]
    assert spans, "the README names no option"
    for span in spans:
        words = shlex.split(span)
        choices = [alt for w in words if "|" in w for alt in w.split("|")]
        variants = [[alt if "|" in w and alt in w.split("|") else w for w in words] for alt in choices] or [words]
        for variant in variants:
            assert any(_parses(base + variant) for base in positionals.values()), (
                f"no tossopt command accepts `{shlex.join(variant)}` (from `{span}` in the README)"
            )


def _parses(argv: list[str]) -> bool:
    from tossopt.cli import build_parser

    try:
        build_parser().parse_args(argv)
    except SystemExit as exc:
        return exc.code == 0  # --help exits 0 after printing the help
    return True


def test_continuous_integration_runs_the_test_command_the_readme_gives():
    assert "bash scripts/test.sh" in TEXT
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert re.search(r"^\s*(exec\s+)?bash scripts/test\.sh", ci, re.M), ".ci/run does not run scripts/test.sh"


def test_pip_install_ships_the_tossopt_command_and_every_package_it_imports():
    tomllib = pytest.importorskip("tomllib")
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    assert project["project"]["scripts"]["tossopt"] == "tossopt.cli:main"
    shipped = set(project["tool"]["setuptools"]["packages"])
    packages = {".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "tossopt").rglob("__init__.py")}
    assert packages <= shipped, f"`pip install .` would leave out {sorted(packages - shipped)}"


# --- files and names --------------------------------------------------------------------------


def test_every_relative_link_in_the_readme_points_to_a_file_that_exists():
    links = re.findall(r"!?\[[^\]]*\]\(([^)\s]+)\)", TEXT, re.S)
    assert links, "the README links to nothing"
    for link in links:
        if re.match(r"[a-z]+:", link) or link.startswith("#"):
            continue
        assert (ROOT / link.split("#", 1)[0]).exists(), f"README links to {link}, which does not exist"


def test_every_script_the_readme_tells_you_to_run_exists():
    scripts = re.findall(r"(?:python|bash)\s+((?:scripts|benchmarks|examples)/[\w./-]+)", TEXT)
    assert scripts
    for script in scripts:
        assert (ROOT / script).is_file(), f"the README runs {script}, which does not exist"


def test_the_readme_keeps_one_headline_block_for_the_results_script():
    assert TEXT.count("<!-- headline -->") == 1 and TEXT.count("<!-- /headline -->") == 1
    assert TEXT.index("<!-- headline -->") < TEXT.index("<!-- /headline -->")


def _resolve(dotted: str) -> Any:
    """The object a dotted name such as ``tossopt.viz.save_html`` or ``tossopt.Plan.load`` names."""
    parts = dotted.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        for name in parts[cut:]:
            obj = getattr(obj, name)
        return obj
    raise ImportError(dotted)


CALL = re.compile(r"^([A-Za-z_][\w.]*)(?:\((.*)\))?$")


def _check_call(obj: Any, arguments: str | None, shown: str) -> None:
    """The parameter names shown in ``name(a, b, *, c)`` are the callable's own."""
    if not arguments or arguments.strip() in ("", "..."):
        return
    parameters = inspect.signature(obj).parameters
    for name in (a.strip() for a in arguments.split(",")):
        if name not in ("*", "...") and name.isidentifier():
            assert name in parameters, f"`{shown}` in the README: {obj.__qualname__} has no parameter {name!r}"


def _has_attribute(owner: Any, name: str) -> bool:
    if isinstance(owner, type) and issubclass(owner, BaseException):
        return hasattr(owner("message"), name)
    if dataclasses.is_dataclass(owner) and name in {f.name for f in dataclasses.fields(owner)}:
        return True
    return hasattr(owner, name)


def test_every_public_name_and_parameter_the_readme_shows_exists():
    for span in _spans():
        match = CALL.match(span)
        if match is None or not match.group(1).startswith("tossopt."):
            continue
        obj = _resolve(match.group(1))
        _check_call(obj, match.group(2), span)


def test_every_attribute_in_the_api_table_belongs_to_its_name():
    import tossopt
    import tossopt.sim

    section = TEXT.split("## Python API", 1)[1].split("\n## ", 1)[0]
    rows = [line.split("|")[1:3] for line in section.splitlines() if line.startswith("| `")]
    assert rows, "the README has no API table"
    for name_cell, what_cell in rows:
        owner = _resolve(CALL.match(INLINE.findall(name_cell)[0]).group(1))
        for span in INLINE.findall(what_cell):
            match = CALL.match(span)
            if match is None:
                continue
            name = match.group(1)
            if name.startswith("tossopt.") or "." in name:
                target = _resolve(name if name.startswith("tossopt.") else f"tossopt.{name}")
            elif hasattr(tossopt, name) or hasattr(tossopt.sim, name):
                continue  # a public type the row returns, e.g. `Plan`
            elif isinstance(getattr(builtins, name, None), type):
                assert issubclass(owner, getattr(builtins, name)), f"{owner.__name__} is not a {name}"
                continue
            elif name == "None":
                continue
            else:
                assert _has_attribute(owner, name), f"README: {owner.__name__} has no {name!r}"
                target = getattr(owner, name, None)
            if callable(target):
                _check_call(target, match.group(2), span)


# --- the design document the README links to --------------------------------------------------

DESIGN = ROOT / "docs" / "design.md"


def test_every_tuning_constant_the_design_document_quotes_has_that_value():
    import ast

    text = DESIGN.read_text(encoding="utf-8")
    quoted = re.findall(r"`(\w+)\.([A-Z][A-Z_]+)` = (\([^)]*\)|[\d.]+)", text)
    assert quoted, "docs/design.md quotes no constant"
    for module, name, value in quoted:
        actual = getattr(importlib.import_module(f"tossopt.planning.{module}"), name)
        assert actual == ast.literal_eval(value), f"docs/design.md says {module}.{name} = {value}; it is {actual!r}"


def test_every_module_the_design_document_names_exists():
    text = DESIGN.read_text(encoding="utf-8")
    modules = set(re.findall(r"`(tossopt(?:\.\w+)+)`", text))
    assert modules
    for dotted in modules:
        _resolve(dotted)
