"""The workbench's closed-loop worker process: it runs below the server's priority and answers
as the calling thread would."""

from __future__ import annotations

import os

import pytest

from ambit_lab.model import load_robot
from ambit_lab.tasks import Task
from ambit_lab.tasks.trajectory import HandTrajectory, Waypoint
from ambit_lab.viz.workbench.loop_process import WORKER_NICE, InThread, LoopProcesses


def _reach() -> Task:
    """Both hands 8 cm forward in 1.5 s, held for 1.5 s (T = 3 s)."""

    def hand() -> HandTrajectory:
        return HandTrajectory.from_waypoints(
            [Waypoint(t_s=0.0), Waypoint(t_s=1.5, p_rel_m=(0.08, 0.0, 0.0), hold_s=1.5)]
        )

    return Task(family="forward_reach", duration_s=3.0, left=hand(), right=hand(), task_id="r")


@pytest.mark.slow
def test_worker_is_niced_and_answers_as_in_thread() -> None:
    task = _reach()
    loops = LoopProcesses("r1")
    try:
        with loops.worker() as w:
            mine = os.getpriority(os.PRIO_PROCESS, 0)
            assert os.getpriority(os.PRIO_PROCESS, w.proc.pid) == min(19, mine + WORKER_NICE)
            t_sat = w.t_sat_s(task)
        assert t_sat == pytest.approx(InThread(load_robot("r1")).t_sat_s(task), abs=1e-9)
    finally:
        loops.close()


@pytest.mark.slow
def test_worker_at_server_priority_when_nice_is_zero() -> None:
    loops = LoopProcesses("r1", nice=0)
    try:
        with loops.worker() as w:
            assert os.getpriority(os.PRIO_PROCESS, w.proc.pid) == os.getpriority(os.PRIO_PROCESS, 0)
    finally:
        loops.close()
