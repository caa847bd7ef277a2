"""Fixtures shared by the checks' tests: the iiwa 7 and its safety checker, built once."""

import os

import pytest

from tossopt.checks import safety_checker
from tossopt.robot import load_robot

# The planners of the tests (and the commands and notebooks they run) solve only the reach-map
# corners their refusals need: completing whole maps in background threads would share the CPU
# with every test after the first refusal (tests/test_reach_map.py tests the completion).
os.environ.setdefault("TOSSOPT_REACH_MAP", "lazy")


@pytest.fixture(scope="session")
def robot():
    return load_robot("iiwa7")


@pytest.fixture(scope="session")
def checker(robot):
    return safety_checker(robot)
