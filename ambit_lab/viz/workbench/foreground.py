"""Answers first: one gate per server between the answers users wait for and the work that can
wait (:class:`Foreground`).

Every tab of a server runs in one Python process, and its threads take turns on one interpreter
lock (the GIL). An edit's answer ("survive: N") is a few milliseconds of work; while another
tab's background work runs (its scene painter, its coordinate plot, the tail of its closed loop:
figures built in pure Python, 5-60 ms each), the answer gets the interpreter only every other
switch interval (5 ms) and comes late. The load check (``benchmarks/bench_app_load.py
--trace``) found each of the six edits slower than twice their single-tab time in two runs
overlapping such work: the closed-loop tab's job starting or ending (5 of them), another tab's
coordinate plot (2).

So the GUI's callbacks hold :meth:`Foreground.answering` while they answer, and the tabs'
background threads call :meth:`Foreground.wait` before each piece of work (and between the
stages of long ones): while another tab answers, and for ``grace_s`` after (the answer still has
to be sent by viser's event loop), they wait, at most ``max_wait_s`` each time (background work
is delayed, never starved). A tab's own answers do not hold back its own work: that work is
what the answer started (a "Sample" click's draw), and its user waits for it too. A wait must
never be made while holding a tab's lock or inside a client's ``atomic()`` block: the answer
may need either.

The closed loops run in worker processes (:mod:`~ambit_lab.viz.workbench.loop_process`),
outside the interpreter lock, but on a machine with few cores they still slow the answers: the
load check counted every edit within 2x with the sixth tab idle, and 3-16 of 240 over it with
its closed loops running at nice 10 (a priority does not free the other core). So the gate
also has a face in shared memory (:class:`SharedGate`): the workers read it after each control
step and pause while an answer runs and for its grace.
"""

from __future__ import annotations

import multiprocessing as mp
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass

GRACE_S = 0.015  # background work waits this long after the last answer ended [s]
MAX_WAIT_S = 0.25  # and never longer than this at one checkpoint [s]
POLL_S = 0.001  # a worker looks at the shared gate this often while it waits [s]


_ANYONE = -1  # the owner of answers made without one
_NO_ONE = -2  # the owner of waits made without one (every answer holds them back)


def _waiter(owner: object) -> int:
    return _NO_ONE if owner is None else id(owner)


@dataclass
class ForegroundStats:
    """What the gate did: ``answers`` held, ``waits`` that found an answer running, and the
    time those waited [s] (the longest in ``longest_wait_s``)."""

    answers: int = 0
    waits: int = 0
    waited_s: float = 0.0
    longest_wait_s: float = 0.0


def _check_durations(grace_s: float, max_wait_s: float) -> None:
    if grace_s < 0 or max_wait_s < 0:
        raise ValueError(
            f"grace_s and max_wait_s are durations >= 0 [s], got {grace_s} and {max_wait_s}"
        )


class SharedGate:
    """The gate as other processes see it: three doubles in shared memory (answers running,
    when the last one's grace ends [s, ``time.monotonic``, the same clock in every process],
    and whether waits wait), written by the server's :class:`Foreground` and read by a worker
    at its checkpoints (:meth:`wait`). Pass it to a process when it is made (spawn); a worker
    never writes it.

    Args:
        enabled: False: :meth:`wait` returns at once (a switch every process sees at once).
        max_wait_s: the longest one :meth:`wait` blocks [s] (a worker is delayed, never
            starved).
    """

    def __init__(self, enabled: bool = True, max_wait_s: float = MAX_WAIT_S) -> None:
        _check_durations(0.0, max_wait_s)
        self.max_wait_s = max_wait_s
        self._a = mp.get_context("spawn").RawArray("d", 3)
        self.enabled = enabled

    def __repr__(self) -> str:
        n, until, _ = self._a
        return f"SharedGate(enabled={self.enabled}, answering={int(n)}, until={until:.3f})"

    @property
    def enabled(self) -> bool:
        return bool(self._a[2])

    @enabled.setter
    def enabled(self, on: bool) -> None:
        self._a[2] = 1.0 if on else 0.0

    def publish(self, answering: int, grace_end: float) -> None:
        """The server's side: ``answering`` answers run; the last grace ends at ``grace_end``
        [s, monotonic]."""
        self._a[1] = max(self._a[1], grace_end)
        self._a[0] = float(answering)

    def busy(self) -> bool:
        """An answer runs, or its grace has not ended."""
        a = self._a
        return a[0] > 0 or time.monotonic() < a[1]

    def wait(self, poll_s: float = POLL_S) -> float:
        """A worker's checkpoint: sleep while :meth:`busy` (polled every ``poll_s``), at most
        ``max_wait_s``; the time waited [s]."""
        if not self.enabled or not self.busy():
            return 0.0
        t0 = time.monotonic()
        deadline = t0 + self.max_wait_s
        while self.busy() and (now := time.monotonic()) < deadline:
            time.sleep(min(poll_s, deadline - now))
        return time.monotonic() - t0


class Foreground:
    """The gate (one per server; a tab alone makes its own).

    Args:
        enabled: False: :meth:`wait` returns at once (background work competes with answers).
        grace_s: background work waits this long after the last answer ended [s].
        max_wait_s: the longest one :meth:`wait` blocks [s].
        shared: the gate's face for the closed-loop workers (each answer is published there);
            None: they do not wait.
    """

    def __init__(
        self,
        enabled: bool = True,
        grace_s: float = GRACE_S,
        max_wait_s: float = MAX_WAIT_S,
        shared: SharedGate | None = None,
    ) -> None:
        _check_durations(grace_s, max_wait_s)
        self.enabled = enabled
        self.grace_s = grace_s
        self.max_wait_s = max_wait_s
        self.shared = shared
        self.stats = ForegroundStats()
        #: called with (start, end) [s, ``time.perf_counter``] of each wait that blocked
        self.on_wait: Callable[[float, float], None] | None = None
        self._cv = threading.Condition()
        self._answering: dict[int, int] = {}  # answers running, per owner (id)
        self._until: dict[int, float] = {}  # when the grace of each owner's last answer ends

    def __repr__(self) -> str:
        return f"Foreground(enabled={self.enabled}, answering={self._answering}, {self.stats})"

    def answering_now(self, owner: object = None) -> bool:
        """An answer of another owner than ``owner`` (None: of anyone) runs, or its grace has
        not ended."""
        now = time.monotonic()
        with self._cv:
            busy, grace_end = self._others(_waiter(owner))
            return busy or grace_end > now

    def _others(self, me: int) -> tuple[bool, float]:
        """Whether an owner other than ``me`` answers now, and when the last of the other
        owners' graces ends (0: none); with the condition's lock held."""
        busy = any(o != me for o in self._answering)
        return busy, max((u for o, u in self._until.items() if o != me), default=0.0)

    @contextmanager
    def answering(self, owner: object = None) -> Iterator[None]:
        """Hold the gate while answering a user of ``owner`` (a tab; None: no one's, which holds
        back every owner's work); nests; any thread."""
        me = _ANYONE if owner is None else id(owner)
        with self._cv:
            self._answering[me] = self._answering.get(me, 0) + 1
            self.stats.answers += 1
            if self.shared is not None:
                self.shared.publish(len(self._answering), 0.0)
        try:
            yield
        finally:
            with self._cv:
                self._answering[me] -= 1
                if self._answering[me] == 0:
                    del self._answering[me]
                    now = time.monotonic()
                    self._until = {o: u for o, u in self._until.items() if u > now}
                    self._until[me] = now + self.grace_s
                    self._cv.notify_all()
                if self.shared is not None:
                    self.shared.publish(len(self._answering), max(self._until.values(), default=0))

    def wait(self, owner: object = None) -> float:
        """A checkpoint of ``owner``'s background work: block while another owner answers or
        its grace lasts (at most ``max_wait_s``; an owner's own answers do not hold back its
        own work, which is what they started); the time waited [s]."""
        if not self.enabled:
            return 0.0
        me = _waiter(owner)
        t0, p0 = time.monotonic(), time.perf_counter()
        deadline = t0 + self.max_wait_s
        with self._cv:
            busy, grace_end = self._others(me)
            if not busy and grace_end <= t0:
                return 0.0
            while (now := time.monotonic()) < deadline:
                busy, grace_end = self._others(me)
                if not busy and grace_end <= now:
                    break
                self._cv.wait((deadline if busy else min(grace_end, deadline)) - now)
            waited = time.monotonic() - t0
            st = self.stats
            st.waits += 1
            st.waited_s += waited
            st.longest_wait_s = max(st.longest_wait_s, waited)
        if self.on_wait is not None:
            self.on_wait(p0, time.perf_counter())
        return waited


__all__ = ["GRACE_S", "MAX_WAIT_S", "POLL_S", "Foreground", "ForegroundStats", "SharedGate"]
