"""Live oracle generation for a new task reports real progress (after each candidate)."""

from __future__ import annotations

import itertools

from ambit_lab.model import Robot
from ambit_lab.viz.workbench_data import WorkbenchData


def test_generate_reports_progress_per_candidate(r1: Robot) -> None:
    """Generating a quick (5-candidate) episode calls the progress hook once after generation
    (0.1) and after each of the 5 rollouts, increasing to 1.0; the episode has 5 candidates."""
    data = WorkbenchData(r1)
    task = data.new_task("forward_reach", seed=3)
    seen: list[float] = []
    episode = data.generate(task, seed=3, quick=True, progress=seen.append)
    assert episode.n_candidates == 5
    assert len(seen) == 6 and seen[0] == 0.1 and seen[-1] == 1.0
    assert all(a < b for a, b in itertools.pairwise(seen))
