"""Fixtures of the codec tests: the R1 home frame and real oracle episodes of data/r1_demo."""

from __future__ import annotations

from pathlib import Path

import pytest

from ambit_lab.codec import HomeFrame
from ambit_lab.model import Robot
from ambit_lab.oracle.dataset import read_episode
from ambit_lab.oracle.episode import EpisodeResult

DEMO = Path(__file__).resolve().parents[2] / "data" / "r1_demo"


@pytest.fixture(scope="session")
def r1_home(r1: Robot) -> HomeFrame:
    return HomeFrame.from_robot(r1)


@pytest.fixture(scope="session")
def demo_episode() -> EpisodeResult:
    """Episode 5 of the demo data (a transport arc, 3.6 s, 40 of 41 valid at mild)."""
    return read_episode(DEMO / "episodes" / "ep_000005.npz")
