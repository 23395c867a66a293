"""The workbench's closed-loop worker process: it runs below the server's priority, answers
as the calling thread would, and pauses while the server answers a tab."""

from __future__ import annotations

import os
import threading
import time

import numpy as np
import pytest

from ambit_lab.model import load_robot
from ambit_lab.planner.methods import MethodCfg
from ambit_lab.viz.workbench.foreground import Foreground, SharedGate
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
            t_sat = w.t_sat_s(task)
        assert t_sat == pytest.approx(InThread(load_robot("r1")).t_sat_s(task), abs=1e-9)
    finally:
        loops.close()


@pytest.mark.slow
def test_worker_at_server_priority_when_nice_is_zero() -> None:
    loops = LoopProcesses("r1", nice=0)
    try:
        loops.ready()  # spawned, left idle: the next closed loop takes it
        with loops.worker() as w:
            assert os.getpriority(os.PRIO_PROCESS, _pid(w)) == os.getpriority(os.PRIO_PROCESS, 0)
            first = _pid(w)
        loops.ready()  # an idle worker is there: none is spawned
        with loops.worker() as w:
            assert _pid(w) == first
        assert "workers=1," in repr(loops)
    finally:
        loops.close()


@pytest.mark.slow
def test_worker_pauses_while_a_tab_answers_and_runs_the_same_loop() -> None:
    """A worker given the server's shared gate makes no control step while an answer runs
    (nor in its grace), then runs on to the same closed loop as without the pause."""
    task = reach_task(dx_m=0.08, dz_m=0.0)
    shared = SharedGate(max_wait_s=5.0)
    gate = Foreground(grace_s=0.05, shared=shared)
    loops = LoopProcesses("r1", gate=shared)
    cfg = MethodCfg(method="b1")
    try:
        with loops.worker() as w:
            t_sat = w.t_sat_s(task)
            free, _ = w.run(task, cfg, t_sat)
            steps: list[tuple[float, int]] = []
            released: list[float] = []

            def answer() -> None:
                with gate.answering():
                    time.sleep(0.5)
                released.append(time.monotonic())

            answering = threading.Thread(target=answer)
            answering.start()
            while not shared.busy():
                time.sleep(0.001)
            held, _ = w.run(task, cfg, t_sat, lambda d, n: steps.append((time.monotonic(), d)))
            answering.join()
    finally:
        loops.close()
    assert steps and steps[0][0] >= released[0] + 0.04  # no step before the answer and grace
    assert np.array_equal(held.q, free.q)
