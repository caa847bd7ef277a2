"""Fixtures shared by the checks' tests: the iiwa 7 and its safety checker, built once."""

import pytest

from tossopt.checks import safety_checker
from tossopt.robot import load_robot


@pytest.fixture(scope="session")
def robot():
    return load_robot("iiwa7")


@pytest.fixture(scope="session")
def checker(robot):
    return safety_checker(robot)
