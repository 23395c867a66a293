"""Shared fixtures: robots are compiled once per test session (about 1-2 s each)."""

from __future__ import annotations

import pytest

from ambit_lab.model import Robot, load_robot


@pytest.fixture(scope="session")
def r1() -> Robot:
    return load_robot("r1")


@pytest.fixture(scope="session")
def g1() -> Robot:
    return load_robot("g1")


@pytest.fixture(scope="session", params=["r1", "g1"])
def robot(request: pytest.FixtureRequest) -> Robot:
    return request.getfixturevalue(request.param)
