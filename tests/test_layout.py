"""Tests of the package's layout: one-way imports, no private names across modules, short modules.

Every module under ``tossopt/`` is parsed with :mod:`ast` (nothing is imported), and the imports
of tossopt's own modules are collected wherever they stand: at module level and inside functions
(a deferred import is still a dependency, and so is one made only for type checking), relative
ones resolved against the importing module.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "tossopt"
MAX_LINES = 400
"""No module may be longer than this (the house style aims at 100–300 lines)."""

# Known offenders in modules that other changes are still moving, each named exactly so that the
# test still fails on anything new. Remove an entry as soon as its module is fixed.
KNOWN_CYCLES: set[frozenset[str]] = set()
"""Import cycles, each as the set of its modules."""
KNOWN_PRIVATE_IMPORTS: set[tuple[str, str, str]] = set()
"""Private names imported across modules, as (importer, module, name)."""
KNOWN_LONG_MODULES: set[str] = set()
"""Modules over :data:`MAX_LINES` lines."""


def module_name(path: Path) -> str:
    """The dotted name of a module file under :data:`PACKAGE` (a package's ``__init__`` is the package)."""
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def modules() -> dict[str, Path]:
    """Every module of the package by dotted name."""
    return {module_name(path): path for path in sorted(PACKAGE.rglob("*.py"))}


def absolute(importer: str, is_package: bool, level: int, module: str | None) -> str:
    """The absolute name of ``from <level dots><module> import ...`` written in ``importer``."""
    if level == 0:
        return module or ""
    base = importer.split(".")
    base = base if is_package else base[:-1]  # a module's "." is its package; a package's is itself
    if level > 1:
        base = base[: len(base) - (level - 1)]
    return ".".join([*base, module] if module else base)


def imports(name: str, path: Path, known: set[str]) -> Iterator[tuple[str, str | None, int]]:
    """``(module, imported name or None, line)`` for each import of a tossopt module in one file.

    ``from package import x`` runs ``package`` and takes its ``x``: it yields ``(package, "x")``,
    and ``(package.x, None)`` too when there is such a submodule (``from tossopt.sim import
    simulate`` takes the function, but the submodule is imported all the same).
    """
    tree = ast.parse(path.read_text(), filename=str(path))
    is_package = path.name == "__init__.py"
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name in known:
                    yield alias.name, None, node.lineno
        elif isinstance(node, ast.ImportFrom):
            source = absolute(name, is_package, node.level, node.module)
            if source not in known:
                continue
            for alias in node.names:
                yield source, alias.name, node.lineno
                if f"{source}.{alias.name}" in known:
                    yield f"{source}.{alias.name}", None, node.lineno


def import_graph() -> dict[str, set[str]]:
    """Module → the tossopt modules it imports (self-imports left out)."""
    found = modules()
    known = set(found)
    return {name: {target for target, _, _ in imports(name, path, known) if target != name}
            for name, path in found.items()}


def cycles(graph: dict[str, set[str]]) -> list[frozenset[str]]:
    """The strongly connected components with more than one module (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[frozenset[str]] = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for target in sorted(graph.get(node, ())):
            if target not in index:
                visit(target)
                low[node] = min(low[node], low[target])
            elif target in on_stack:
                low[node] = min(low[node], index[target])
        if low[node] == index[node]:
            component = set()
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.add(member)
                if member == node:
                    break
            if len(component) > 1:
                found.append(frozenset(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return found


def test_the_import_graph_is_read_from_relative_and_deferred_imports():
    graph = import_graph()
    assert "tossopt.errors" in graph["tossopt"]  # from .errors import ... in the package itself
    assert "tossopt.sim" in graph["tossopt.eval.run"]  # inside a function, two dots up
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [frozenset("abc")]


def test_tossopt_imports_flow_one_way_without_cycles():
    found = set(cycles(import_graph()))
    new = sorted(sorted(c) for c in found - KNOWN_CYCLES)
    assert not new, f"import cycles: {new}"
    fixed = sorted(sorted(c) for c in KNOWN_CYCLES - found)
    assert not fixed, f"cycles gone: take them off KNOWN_CYCLES: {fixed}"


def test_no_module_imports_a_private_name_from_another():
    found = modules()
    known = set(found)
    private = {(name, source, imported) for name, path in found.items()
               for source, imported, _ in imports(name, path, known)
               if imported is not None and imported.startswith("_") and not imported.startswith("__")
               and source != name}
    new = sorted(private - KNOWN_PRIVATE_IMPORTS)
    assert not new, f"private names imported across modules (make them public in one): {new}"
    fixed = sorted(KNOWN_PRIVATE_IMPORTS - private)
    assert not fixed, f"no longer imported: take them off KNOWN_PRIVATE_IMPORTS: {fixed}"


def test_no_module_is_over_400_lines():
    lengths = {name: len(path.read_text().splitlines()) for name, path in modules().items()}
    long = {name for name, n in lengths.items() if n > MAX_LINES}
    new = sorted(f"{name} ({lengths[name]} lines)" for name in long - KNOWN_LONG_MODULES)
    assert not new, f"modules over {MAX_LINES} lines: {new}"
    fixed = sorted(KNOWN_LONG_MODULES - long)
    assert not fixed, f"now short enough: take them off KNOWN_LONG_MODULES: {fixed}"


@pytest.mark.parametrize("name", sorted(modules()))
def test_no_module_calls_the_builtin_eval_or_exec(name):
    # ``tossopt.eval`` is a subpackage: in the package's namespace the name ``eval`` is that module.
    tree = ast.parse(modules()[name].read_text())
    calls = [node.lineno for node in ast.walk(tree) if isinstance(node, ast.Call)
             and isinstance(node.func, ast.Name) and node.func.id in ("eval", "exec")]
    assert not calls, f"{name} calls eval/exec on lines {calls}"
