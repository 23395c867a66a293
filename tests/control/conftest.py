"""Fixtures of the control tests: a few tasks of each family and their kinematic B1 runs."""

from __future__ import annotations

import numpy as np
import pytest

from ambit_lab.control import KinematicRun, track
from ambit_lab.model import Robot
from ambit_lab.tasks import FAMILY_NAMES, Task, TaskSuiteCfg, sample_task


@pytest.fixture(scope="session")
def family_tasks() -> list[Task]:
    """Two tasks of each family (seeded)."""
    rng = np.random.default_rng(11)
    return [sample_task(TaskSuiteCfg(), f, rng) for f in FAMILY_NAMES for _ in range(2)]


@pytest.fixture(scope="session")
def b1_runs(r1: Robot, family_tasks: list[Task]) -> list[KinematicRun]:
    return [track(r1, task, "b1") for task in family_tasks]
