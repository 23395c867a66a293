"""Answers first: one gate per server between the answers users wait for and the work that can
wait (:class:`Foreground`).

Every tab of a server runs in one Python process, and its threads take turns on one interpreter
lock (the GIL). An edit's answer ("survive: N") is a few milliseconds of work; while another
tab's background work runs (its scene painter, its coordinate plot, the tail of its closed loop:
figures built in pure Python, 5-60 ms each), the answer gets the interpreter only every other
switch interval (5 ms) and comes late. The load check (``benchmarks/bench_app_load.py
--trace``) found every edit slower than twice its single-tab time overlapping such work.

So the GUI's callbacks hold :meth:`Foreground.answering` while they answer, and the tabs'
background threads call :meth:`Foreground.wait` before each piece of work (and between the
stages of long ones): while any tab answers, and for ``grace_s`` after (the answer still has to
be sent by viser's event loop), they wait, at most ``max_wait_s`` each time (background work is
delayed, never starved). A wait must never be made while holding a tab's lock or inside a
client's ``atomic()`` block: the answer may need either.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass

GRACE_S = 0.015  # background work waits this long after the last answer ended [s]
MAX_WAIT_S = 0.25  # and never longer than this at one checkpoint [s]


@dataclass
class ForegroundStats:
    """What the gate did: ``answers`` held, ``waits`` that found an answer running, and the
    time those waited [s] (the longest in ``longest_wait_s``)."""

    answers: int = 0
    waits: int = 0
    waited_s: float = 0.0
    longest_wait_s: float = 0.0


class Foreground:
    """The gate (one per server; a tab alone makes its own).

    Args:
        enabled: False: :meth:`wait` returns at once (background work competes with answers).
        grace_s: background work waits this long after the last answer ended [s].
        max_wait_s: the longest one :meth:`wait` blocks [s].
    """

    def __init__(
        self, enabled: bool = True, grace_s: float = GRACE_S, max_wait_s: float = MAX_WAIT_S
    ) -> None:
        if grace_s < 0 or max_wait_s < 0:
            raise ValueError(
                f"grace_s and max_wait_s are durations >= 0 [s], got {grace_s} and {max_wait_s}"
            )
        self.enabled = enabled
        self.grace_s = grace_s
        self.max_wait_s = max_wait_s
        self.stats = ForegroundStats()
        #: called with (start, end) [s, ``time.perf_counter``] of each wait that blocked
        self.on_wait: Callable[[float, float], None] | None = None
        self._cv = threading.Condition()
        self._answering = 0
        self._until = 0.0  # monotonic time the grace of the last answer ends

    def __repr__(self) -> str:
        return f"Foreground(enabled={self.enabled}, answering={self._answering}, {self.stats})"

    @property
    def answering_now(self) -> bool:
        """An answer is running (or its grace has not ended)."""
        return self._answering > 0 or time.monotonic() < self._until

    @contextmanager
    def answering(self) -> Iterator[None]:
        """Hold the gate while answering a user (nests; any thread)."""
        with self._cv:
            self._answering += 1
            self.stats.answers += 1
        try:
            yield
        finally:
            with self._cv:
                self._answering -= 1
                if self._answering == 0:
                    self._until = time.monotonic() + self.grace_s
                    self._cv.notify_all()

    def wait(self) -> float:
        """A checkpoint of background work: block while an answer runs or its grace lasts (at
        most ``max_wait_s``); the time waited [s]."""
        if not self.enabled or not self.answering_now:
            return 0.0
        t0, p0 = time.monotonic(), time.perf_counter()
        deadline = t0 + self.max_wait_s
        with self._cv:
            while (now := time.monotonic()) < deadline:
                if self._answering == 0 and now >= self._until:
                    break
                until = deadline if self._answering else min(self._until, deadline)
                self._cv.wait(until - now)
            waited = time.monotonic() - t0
            st = self.stats
            st.waits += 1
            st.waited_s += waited
            st.longest_wait_s = max(st.longest_wait_s, waited)
        if self.on_wait is not None:
            self.on_wait(p0, time.perf_counter())
        return waited


__all__ = ["GRACE_S", "MAX_WAIT_S", "Foreground", "ForegroundStats"]
