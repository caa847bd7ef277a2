"""Tests of the package's public face: what ``import tossopt`` loads, names and lists."""

from __future__ import annotations

import subprocess
import sys

import pytest

import tossopt

HEAVY = ("casadi", "mujoco", "meshcat", "matplotlib")


def test_dir_lists_the_public_names_the_lazy_ones_included():
    names = dir(tossopt)
    for name in ("plan", "simulate", "Plan", "Planner", "InfeasibleThrow", "InvalidRequest", "load_robot",
                 "__version__"):
        assert name in names
    for name in ("Any", "annotations", "arrays", "importlib", "errors", "robot"):
        assert name not in names, f"dir(tossopt) shows {name!r}, which is no public name"
    assert set(tossopt.__all__) <= set(names)


def test_every_public_name_resolves():
    for name in tossopt.__all__:
        assert getattr(tossopt, name) is not None
    with pytest.raises(AttributeError, match="no attribute 'plan_throw'"):
        tossopt.plan_throw  # noqa: B018


def test_import_tossopt_loads_neither_the_solver_nor_the_simulator_nor_the_viewers():
    code = f"import sys, tossopt; print([m for m in {HEAVY!r} if m in sys.modules]); print(len(dir(tossopt)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    loaded, count = out.split("\n")[:2]
    assert loaded == "[]" and int(count) == len(set(tossopt.__all__) | {"__doc__", "__file__", "__name__",
                                                                          "__path__"})


def test_the_command_line_checks_its_arguments_without_the_heavy_libraries():
    code = ("import sys, tossopt.cli as cli; p = cli.build_parser(); p.parse_args(['reach', '--png', 'x.png']); "
            f"print([m for m in {HEAVY!r} if m in sys.modules])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
