"""Closed loops in worker processes, so that one tab's run does not slow the other tabs' edits.

A closed loop (ours and B1 in full dynamics, about 2-20 s of CPU) run on a tab's job thread
holds the server's GIL most of the time: every other tab's answer then waits for the
interpreter's thread switches. :class:`LoopProcesses` runs each closed loop in a worker process
of its own (spawned once, then reused: importing the stack and loading the robot takes 5-10 s),
streaming the progress back and taking a Cancel to the child. The workers run at a lower
priority than the server (``nice``), and by default under ``SCHED_IDLE`` (``idle``): a closed
loop is batch work, and on a machine with fewer cores than busy processes the scheduler then
gives the tabs' answers the core first. Under ``SCHED_IDLE`` a thread that wakes takes the
worker's core at once, where a niced worker keeps it to the end of its slice: in two A/B runs
of the load check (session 21) the server's heartbeats waited 33-38% of their lateness for a
core against 46-58% at nice 10, the answers' p95 was 5-10% shorter and their worst 6-35%; a
closed loop beside five editing tabs took 1.16-1.33 s against 1.16-1.23 s.

:class:`InThread` runs the same two calls on the calling thread (a workbench without workers,
and the worker's own loop).

A worker serves requests on a pipe: ``("t_sat", task)`` and ``("run", task, cfg, t_sat_s)``;
it answers ``("step", done, total)`` (at most every :data:`STEP_EVERY_S`), then ``("ok",
result)``, ``("cancelled",)`` or ``("error", text)``. The parent answers a step with
``"cancel"`` to stop the run at its next control step.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from typing import Any

from ambit_lab.control.simulation import StepHook
from ambit_lab.control.track import frozen_body_t_sat_s
from ambit_lab.model import Robot
from ambit_lab.planner.methods import MethodCfg, run_method
from ambit_lab.tasks import Task

STEP_EVERY_S = 0.1  # a worker reports progress at most this often [s]
START_TIMEOUT_S = 120.0  # a new worker must be ready within this [s]
#: A worker's niceness above the server's (``os.nice`` increment; 0: the same priority).
WORKER_NICE = 10
#: Whether a worker runs under ``SCHED_IDLE`` (where the platform has it: Linux).
WORKER_IDLE = True


class _CancelledError(Exception):
    """Raised in a worker's step hook when the parent sent "cancel"."""


class InThread:
    """The closed-loop calls of :class:`LoopWorker`, run on the calling thread for ``robot``."""

    def __init__(self, robot: Robot) -> None:
        self.robot = robot

    def __repr__(self) -> str:
        return f"InThread({self.robot.name!r})"

    def t_sat_s(self, task: Task) -> float:
        """The task's frozen-body t_sat [s]
        (:func:`~ambit_lab.control.track.frozen_body_t_sat_s`)."""
        return float(frozen_body_t_sat_s(self.robot, task)[0])

    def run(
        self, task: Task, cfg: MethodCfg, t_sat_s: float, on_step: StepHook | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """:func:`~ambit_lab.planner.methods.run_method`: (record, summary)."""
        return run_method(self.robot, task, cfg, t_sat_s=t_sat_s, on_step=on_step)


def run_idle() -> bool:
    """Put the calling process's thread under ``SCHED_IDLE`` (it runs only on a core no other
    thread wants); whether the platform has it."""
    if not hasattr(os, "SCHED_IDLE"):
        return False
    os.sched_setscheduler(0, os.SCHED_IDLE, os.sched_param(0))
    return True


def _serve(conn: Any, robot_name: str, nice: int = 0, idle: bool = False) -> None:
    """A worker's loop (the child process): lower its priority by ``nice`` (and to
    ``SCHED_IDLE`` if ``idle``), load the robot once, then serve requests."""
    from ambit_lab.model.robot import shared_robot

    if nice:
        os.nice(nice)
    if idle:
        run_idle()

    runner = InThread(shared_robot(robot_name))
    conn.send(("ready",))
    while True:
        try:
            req = conn.recv()
        except EOFError:  # the server went away
            return
        if req == "cancel":  # a Cancel that came after its run had ended
            continue
        if req[0] == "close":
            return

        def hook(done: int, total: int, last: list[float] = [0.0]) -> None:  # noqa: B006
            if conn.poll() and conn.recv() == "cancel":
                raise _CancelledError
            now = time.monotonic()
            if now - last[0] >= STEP_EVERY_S or done == total:
                last[0] = now
                conn.send(("step", done, total))

        try:
            if req[0] == "t_sat":
                out: Any = runner.t_sat_s(req[1])
            else:
                _, task, cfg, t_sat_s = req
                out = runner.run(task, cfg, t_sat_s, hook)
            conn.send(("ok", out))
        except _CancelledError:
            conn.send(("cancelled",))
        except Exception as err:  # reported to the tab, the worker goes on
            conn.send(("error", f"{type(err).__name__}: {err}"))


class LoopWorker:
    """One worker process (spawned) for the robot ``robot_name``, serving one request at a
    time, ``nice`` (an ``os.nice`` increment) below the server's priority, and under
    ``SCHED_IDLE`` if ``idle``."""

    def __init__(self, robot_name: str, nice: int = WORKER_NICE, idle: bool = WORKER_IDLE) -> None:
        ctx = mp.get_context("spawn")
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(
            target=_serve,
            args=(child, robot_name, nice, idle),
            daemon=True,
            name="ambit-closed-loop",
        )
        self.proc.start()
        child.close()
        if not self.conn.poll(START_TIMEOUT_S):
            self.proc.kill()
            raise RuntimeError(f"the closed-loop worker did not start in {START_TIMEOUT_S} s")
        self.conn.recv()  # ("ready",)

    def __repr__(self) -> str:
        return f"LoopWorker(pid={self.proc.pid}, alive={self.proc.is_alive()})"

    def _ask(self, req: tuple[Any, ...], on_step: StepHook | None) -> Any:
        """Send ``req`` and wait for its answer, calling ``on_step`` on each progress report;
        what ``on_step`` raises (a Cancel) stops the child's run and is re-raised."""
        self.conn.send(req)
        stop: BaseException | None = None
        while True:
            msg = self.conn.recv()
            if msg[0] == "step":
                if on_step is not None and stop is None:
                    try:
                        on_step(msg[1], msg[2])
                    except BaseException as err:  # the tab's Cancel: stop the child's run
                        stop = err
                        self.conn.send("cancel")
                continue
            if msg[0] == "ok":
                if stop is not None:
                    raise stop
                return msg[1]
            if msg[0] == "cancelled":
                assert stop is not None
                raise stop
            raise RuntimeError(msg[1])

    def t_sat_s(self, task: Task) -> float:
        """The task's frozen-body t_sat [s]
        (:func:`~ambit_lab.control.track.frozen_body_t_sat_s`)."""
        return float(self._ask(("t_sat", task), None))

    def run(
        self, task: Task, cfg: MethodCfg, t_sat_s: float, on_step: StepHook | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """:func:`~ambit_lab.planner.methods.run_method` in the worker: (record, summary)."""
        return self._ask(("run", task, cfg, t_sat_s), on_step)

    def close(self) -> None:
        with suppress(OSError):
            self.conn.send(("close",))
        self.proc.join(5.0)
        if self.proc.is_alive():
            self.proc.kill()


class LoopProcesses:
    """The server's closed-loop workers: a tab takes an idle one (or a new one is spawned) for
    one closed loop and gives it back after, so concurrent closed loops of different tabs run
    in different processes.

    Args:
        robot_name: the robot the workers load (with its default scene options, as the
            workbench loads it).
        nice: the workers' niceness above the server's (:data:`WORKER_NICE`).
        idle: the workers under ``SCHED_IDLE`` (:data:`WORKER_IDLE`).
    """

    def __init__(self, robot_name: str, nice: int = WORKER_NICE, idle: bool = WORKER_IDLE) -> None:
        self.robot_name = robot_name
        self.nice = nice
        self.idle = idle
        self._idle: list[LoopWorker] = []
        self._all: list[LoopWorker] = []
        self._lock = threading.Lock()

    def __repr__(self) -> str:
        return (
            f"LoopProcesses({self.robot_name!r}, workers={len(self._all)}, idle={len(self._idle)})"
        )

    @contextmanager
    def worker(self) -> Iterator[LoopWorker]:
        """An idle worker for the duration of the block (a broken one is replaced)."""
        with self._lock:
            w = self._idle.pop() if self._idle else None
        if w is None or not w.proc.is_alive():
            w = LoopWorker(self.robot_name, self.nice, self.idle)
            with self._lock:
                self._all.append(w)
        try:
            yield w
        finally:
            with self._lock:
                if w.proc.is_alive():
                    self._idle.append(w)

    def ready(self) -> None:
        """Block until one worker is idle (spawned now if none is): a closed loop started next
        does not wait for a worker's start."""
        with self.worker():
            pass

    def warm(self) -> None:
        """Spawn one worker ahead of the first closed loop (:meth:`ready` in the background)."""
        threading.Thread(target=self.ready, daemon=True, name="ambit-closed-loop-warm").start()

    def close(self) -> None:
        """Stop every worker."""
        with self._lock:
            workers, self._all, self._idle = self._all, [], []
        for w in workers:
            w.close()


Runner = InThread | LoopWorker  # where a closed loop runs


__all__ = [
    "WORKER_IDLE",
    "WORKER_NICE",
    "InThread",
    "LoopProcesses",
    "LoopWorker",
    "Runner",
    "run_idle",
]
