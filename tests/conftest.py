"""Fixtures shared by the checks' tests: the iiwa 7 and its safety checker, built once."""

import os

import pytest

from tossopt.checks import safety_checker
from tossopt.robot import load_robot

# The planners of the tests (and the commands and notebooks they run) solve only the reach-map
# corners their refusals need, and neither read nor keep a reach map or an atlas in the cache:
# every machine's tests see the planner of a fresh machine, and no background preparation shares
# the CPU with them (tests/test_reach_map.py and tests/test_atlas.py test those).
os.environ.setdefault("TOSSOPT_REACH_MAP", "off")


@pytest.fixture(scope="session")
def robot():
    return load_robot("iiwa7")


@pytest.fixture(scope="session")
def checker(robot):
    return safety_checker(robot)


@pytest.fixture()
def cache(tmp_path, monkeypatch):
    """A compiled-code, reach-map and atlas cache of this test's own."""
    monkeypatch.setenv("TOSSOPT_CACHE", str(tmp_path))
    return tmp_path


@pytest.fixture(scope="module")
def planner():
    """The iiwa 7's planner (datasheet limits, free stroke), built once per test module."""
    from tossopt.planning.planner import Planner

    return Planner(load_robot("iiwa7"))
