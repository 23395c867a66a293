"""The workbench's closed-loop worker process: it runs below the server's priority (niced, and
under SCHED_IDLE) and answers as the calling thread would."""

from __future__ import annotations

import os

import pytest

from ambit_lab.model import load_robot
from ambit_lab.viz.workbench.loop_process import WORKER_NICE, InThread, LoopProcesses, LoopWorker
from tests.planner.conftest import reach_task


def _pid(w: LoopWorker) -> int:
    """A started worker's process id."""
    pid = w.proc.pid
    assert pid is not None
    return int(pid)


@pytest.mark.slow
def test_worker_is_niced_and_answers_as_in_thread() -> None:
    task = reach_task(dx_m=0.08, dz_m=0.0)
    loops = LoopProcesses("r1")
    try:
        with loops.worker() as w:
            mine = os.getpriority(os.PRIO_PROCESS, 0)
            assert os.getpriority(os.PRIO_PROCESS, _pid(w)) == min(19, mine + WORKER_NICE)
            if hasattr(os, "SCHED_IDLE"):  # (Linux) a waking server thread takes its core
                assert os.sched_getscheduler(_pid(w)) == os.SCHED_IDLE
            t_sat = w.t_sat_s(task)
        assert t_sat == pytest.approx(InThread(load_robot("r1")).t_sat_s(task), abs=1e-9)
    finally:
        loops.close()


@pytest.mark.slow
def test_worker_at_server_priority_when_nice_is_zero_and_not_idle() -> None:
    loops = LoopProcesses("r1", nice=0, idle=False)
    try:
        loops.ready()  # spawned, left idle: the next closed loop takes it
        with loops.worker() as w:
            assert os.getpriority(os.PRIO_PROCESS, _pid(w)) == os.getpriority(os.PRIO_PROCESS, 0)
            assert os.sched_getscheduler(_pid(w)) == os.sched_getscheduler(0)
            first = _pid(w)
        loops.ready()  # an idle worker is there: none is spawned
        with loops.worker() as w:
            assert _pid(w) == first
        assert "workers=1," in repr(loops)
    finally:
        loops.close()
