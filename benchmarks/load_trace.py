"""Where an edit's time goes under load (``bench_app_load.py --trace``): a timeline of the server
process, to set beside each slow edit.

Recorded in the server's process, on one clock (``time.perf_counter``: ``CLOCK_MONOTONIC``, the
same in the users' processes):

- ``work``: each batch a tab's :class:`~ambit_lab.viz.workbench.worker.KeyedWorker` runs (its
  thread's name: ``scene-painter``, ``tab-jobs`` ...), start and end;
- ``gate``: each time background work waited for an answer (:mod:`~ambit_lab.viz.workbench.
  foreground`);
- ``callback``: each callback viser runs on its thread pool (GUI events: the users' clicks and
  edits), start and end, with the CPU time its thread used, the time it waited runnable for
  a core (``queued``: another process had the cores) and the CPU time of the whole server
  process meanwhile [ms]; what is left of the wall time was waiting for the interpreter, or
  the hypervisor's (a stolen vCPU counts as none of them);
- ``gil``: a thread that sleeps 1 ms over and over; when it wakes more than ``LAG_S`` late, the
  interpreter was held by other threads (or the process was off the cores) for that long; how
  much of it the thread waited runnable for a core is in its name (the kernel's ``schedstat``);
- ``loop``: the same on viser's event loop (the thread that sends every tab's messages).

:func:`explain` sets each slow edit (its send time and duration, from the users) against the
spans that overlap it.
"""

from __future__ import annotations

import asyncio
import os
import statistics
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from ambit_lab.viz.workbench.foreground import Foreground
from ambit_lab.viz.workbench.worker import KeyedWorker

LAG_S = 0.002  # a heartbeat this late is recorded [s]
TICK_S = 0.001  # the heartbeats' sleep [s]


def _schedstat_fd() -> int:
    """The calling thread's ``schedstat``, open (read again with :func:`_queued_s`)."""
    return os.open(f"/proc/self/task/{threading.get_native_id()}/schedstat", os.O_RDONLY)


def _queued_s(fd: int) -> float:
    """How long the thread whose ``schedstat`` ``fd`` is has waited runnable for a core, in all
    [s] (the kernel's ``schedstat``: time on a run queue, not running; one ``pread``)."""
    return int(os.pread(fd, 128, 0).split()[1]) * 1e-9


def _run_delay_s() -> float:
    """:func:`_queued_s` of the calling thread."""
    fd = _schedstat_fd()
    try:
        return _queued_s(fd)
    finally:
        os.close(fd)


def _late(queued_s: float) -> str:
    """A late heartbeat's name: how much of its lateness it waited runnable for a core (the
    rest it waited for the interpreter, or the hypervisor)."""
    return f"late, {1e3 * queued_s:.1f} ms of it queued for a core"


def _name(fn: Callable[..., Any]) -> str:
    """A callable's qualified name, a lambda's with the line it was written on."""
    name = getattr(fn, "__qualname__", type(fn).__name__).replace(".<locals>", "")
    code = getattr(fn, "__code__", None)
    return f"{name}:{code.co_firstlineno}" if code is not None and "lambda" in name else name


@dataclass
class Trace:
    """Spans ``(kind, name, t0, t1)`` [s, perf_counter] recorded while installed."""

    spans: list[tuple[str, str, float, float]] = field(default_factory=list)
    #: per callback: (start [s], wall, its thread's CPU, queued for a core, the process's CPU
    #: [ms])
    costs: list[tuple[float, float, float, float, float]] = field(default_factory=list)
    #: per late heartbeat: (kind, how late, how long of it queued for a core, when due) [s]
    lates: list[tuple[str, float, float, float]] = field(default_factory=list)
    _stop: threading.Event = field(default_factory=threading.Event)
    _undo: list[Callable[[], None]] = field(default_factory=list)

    def add(self, kind: str, name: str, t0: float, t1: float) -> None:
        self.spans.append((kind, name, t0, t1))  # (list.append is atomic)

    def late(self, kind: str, t0: float, t1: float, queued_s: float) -> None:
        """A heartbeat due at ``t0`` woke at ``t1`` [s], having waited ``queued_s`` of it
        runnable for a core."""
        self.add(kind, _late(queued_s), t0, t1)
        self.lates.append((kind, t1 - t0, queued_s, t0))

    def install(self, server: Any, foreground: Foreground | None = None) -> Trace:
        """Record the workers' batches, viser's callbacks and both heartbeats of ``server``,
        and the waits of its tabs' ``foreground`` gate."""
        trace = self
        run_batch = KeyedWorker.run_batch

        def traced_batch(
            worker: KeyedWorker, batch: list[Callable[[], None]], gated: bool = True
        ) -> None:
            t0 = time.perf_counter()
            try:
                run_batch(worker, batch, gated)
            finally:
                names = ",".join(_name(fn) for fn in batch)
                trace.add("work", f"{worker.name}: {names}", t0, time.perf_counter())

        KeyedWorker.run_batch = traced_batch  # type: ignore[method-assign,assignment]
        self._undo.append(lambda: setattr(KeyedWorker, "run_batch", run_batch))

        if foreground is not None:
            foreground.on_wait = lambda t0, t1: trace.add("gate", "waited", t0, t1)
            self._undo.append(lambda: setattr(foreground, "on_wait", None))

        pool = server._thread_executor
        submit = pool.submit

        def traced_submit(fn: Callable[..., Any], /, *args: Any, **kw: Any) -> Any:
            name = _name(fn)

            def run() -> Any:
                t0, c0, p0 = time.perf_counter(), time.thread_time(), time.process_time()
                q0 = _run_delay_s()
                try:
                    return fn(*args, **kw)
                finally:
                    t1 = time.perf_counter()
                    mine, queued = time.thread_time() - c0, _run_delay_s() - q0
                    ours = time.process_time() - p0
                    ms = (1e3 * (t1 - t0), 1e3 * mine, 1e3 * queued, 1e3 * ours)
                    trace.costs.append((t0, *ms))
                    cpu = f"[cpu {ms[1]:.1f}, queued {ms[2]:.1f}, process {ms[3]:.1f}]"
                    trace.add("callback", f"{name} {cpu}", t0, t1)

            return submit(run)

        pool.submit = traced_submit
        self._undo.append(lambda: setattr(pool, "submit", submit))

        def gil_beat() -> None:
            fd = _schedstat_fd()
            while not self._stop.is_set():
                t0, q0 = time.perf_counter(), _queued_s(fd)
                time.sleep(TICK_S)
                t1 = time.perf_counter()
                if t1 - t0 - TICK_S > LAG_S:
                    self.late("gil", t0 + TICK_S, t1, _queued_s(fd) - q0)

        threading.Thread(target=gil_beat, name="trace-gil", daemon=True).start()

        async def loop_beat() -> None:
            fd = _schedstat_fd()  # (viser's event loop thread's)
            while not self._stop.is_set():
                t0, q0 = time.perf_counter(), _queued_s(fd)
                await asyncio.sleep(TICK_S)
                t1 = time.perf_counter()
                if t1 - t0 - TICK_S > LAG_S:
                    self.late("loop", t0 + TICK_S, t1, _queued_s(fd) - q0)

        asyncio.run_coroutine_threadsafe(loop_beat(), server._event_loop)
        return self

    def uninstall(self) -> None:
        self._stop.set()
        for undo in reversed(self._undo):
            undo()
        self._undo.clear()

    def overlapping(self, t0: float, t1: float) -> list[tuple[str, str, float, float]]:
        """The spans that overlap [t0, t1], their start and end relative to t0 [ms]."""
        return [
            (k, n, 1e3 * (a - t0), 1e3 * (b - t0))
            for k, n, a, b in list(self.spans)
            if a < t1 and b > t0
        ]


def explain(trace: Trace, edits: list[tuple[str, float, float]], single_ms: float) -> list[str]:
    """One paragraph per edit slower than twice ``single_ms``: ``edits`` are ``(what, sent at [s],
    took [ms])``; lists what overlapped it, and a summary of all edits' overlaps."""
    out = []
    for what, sent, ms in edits:
        if ms <= 2.0 * single_ms:
            continue
        spans = trace.overlapping(sent, sent + ms / 1e3)
        out.append(f"{what}: {ms:.1f} ms (x{ms / single_ms:.1f})")
        out += [f"    {k:8s} {n:70.70s} {a:7.1f} .. {b:7.1f} ms" for k, n, a, b in spans]
    return out


def costs(trace: Trace, slow: list[tuple[float, float]]) -> list[str]:
    """Where the callbacks' time went: the medians of wall time, their thread's CPU, time
    queued for a core and the server process's CPU [ms], over all callbacks and over those
    that overlapped one of the ``slow`` edits (from, to [s])."""
    groups = {
        "all callbacks": trace.costs,
        "callbacks of slow edits": [
            c for c in trace.costs if any(a < c[0] + c[1] / 1e3 and c[0] < b for a, b in slow)
        ],
    }
    out = []
    for label, rows in groups.items():
        if rows:
            med = [statistics.median(r[i] for r in rows) for i in range(1, 5)]
            out.append(
                f"{label} ({len(rows)}): wall {med[0]:.1f}, cpu {med[1]:.1f}, queued "
                f"{med[2]:.1f}, process {med[3]:.1f} ms (medians)"
            )
    return out


def lateness(trace: Trace, arm_on: Callable[[float], bool] | None = None) -> list[str]:
    """Per heartbeat, its late wake-ups: how many, their median and total lateness, and the
    share of it spent queued for a core (the rest: waiting for the interpreter, or the
    hypervisor); with ``arm_on`` (an A/B's: whether the lever was on at a time [s]), per arm."""
    arms: dict[str, Callable[[float], bool]] = (
        {"": lambda t: True}
        if arm_on is None
        else {" (lever on)": arm_on, " (lever off)": lambda t: not arm_on(t)}
    )
    out = []
    for kind in ("gil", "loop"):
        for label, keep in arms.items():
            rows = [(late, q) for k, late, q, at in trace.lates if k == kind and keep(at)]
            if rows:
                total, queued = sum(r[0] for r in rows), sum(r[1] for r in rows)
                out.append(
                    f"{kind} heartbeat{label}: {len(rows)} late wake-ups, median "
                    f"{1e3 * statistics.median(r[0] for r in rows):.1f} ms, in all "
                    f"{1e3 * total:.0f} ms, {100 * queued / total:.0f}% of it queued for a core"
                )
    return out


def holds(trace: Trace, min_ms: float = 10.0) -> list[str]:
    """One paragraph per heartbeat late by more than ``min_ms`` (the interpreter or viser's
    event loop held that long), with the work and callbacks that overlapped it."""
    out = []
    for kind, _, t0, t1 in sorted(trace.spans, key=lambda s: s[2]):
        if kind not in ("gil", "loop") or 1e3 * (t1 - t0) <= min_ms:
            continue
        out.append(f"{kind} held {1e3 * (t1 - t0):.1f} ms")
        out += [
            f"    {k:8s} {n:70.70s} {a:7.1f} .. {b:7.1f} ms"
            for k, n, a, b in trace.overlapping(t0, t1)
            if k in ("work", "callback", "gate")
        ]
    return out


__all__ = ["Trace", "costs", "explain", "holds"]
