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

An answer is flushed, but viser's event loop sends it, and it needs the GIL for that: the work
a callback does after its flush (the scene's updates, the coordinate plot's data: 1-3 ms of
Python) holds the loop off. The window holding a single tab's answer was encoded 1.0-1.6 ms
after the flush, 0.4-0.7 ms once that work was made shorter (medians of 30,
``benchmarks/bench_answer_path.py``). So the callback lets it go first
(:meth:`Foreground.let_send`: it blocks, the GIL released, for :data:`LOOP_TURNS` turns of the
loop, which encode and send the flushed window): 0.3-0.4 ms.

A callback on viser's thread pool starts about 1 ms after its message arrived, and its answer
passes from its thread to the loop's to be sent: two hand-overs of the interpreter, each a
thread to wake, which waits for a core under load. The quick answers (a constraint's edit, the
tolerance) can instead run on the loop itself when their tab is free (``on_loop``;
:meth:`~ambit_lab.viz.workbench.gui.TabGui.quick`): the thread that received the click answers
it and sends the answer, and the scene's part of the answer follows on a thread of the tab's
(:meth:`~ambit_lab.viz.workbench.tab.Tab.after_answer`), handed to it once the loop has sent the
answer (:meth:`Foreground.after_send`: a thread woken sooner takes the interpreter at the loop's
first system call and holds it off the send).
"""

from __future__ import annotations

import asyncio
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ambit_lab.viz.workbench.config import WorkbenchCfg

GRACE_S = 0.015  # background work waits this long after the last answer ended [s]
MAX_WAIT_S = 0.25  # and never longer than this at one checkpoint [s]
#: Turns of viser's event loop from a flush until its window is on the socket: the flush
#: event is set, its waiter task wakes, ``asyncio.wait`` completes, the window generator
#: yields and the producer encodes and sends it (one turn each; two to spare).
LOOP_TURNS = 6
SEND_WAIT_S = 0.003  # :meth:`Foreground.let_send` never blocks longer than this [s]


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


class Foreground:
    """The gate (one per server; a tab alone makes its own).

    Args:
        enabled: False: :meth:`wait` returns at once (background work competes with answers).
        grace_s: background work waits this long after the last answer ended [s].
        max_wait_s: the longest one :meth:`wait` blocks [s].
        loop: the server's event loop (``ViserServer.get_event_loop()``), for
            :meth:`let_send`; None: it returns at once.
        send_first: False: :meth:`let_send` returns at once (the work after a flush competes
            with its send).
        on_loop: quick answers run on the event loop when their tab is free; False: on
            viser's thread pool, as every other callback.
    """

    def __init__(
        self,
        enabled: bool = True,
        grace_s: float = GRACE_S,
        max_wait_s: float = MAX_WAIT_S,
        loop: asyncio.AbstractEventLoop | None = None,
        send_first: bool = True,
        on_loop: bool = True,
    ) -> None:
        if grace_s < 0 or max_wait_s < 0:
            raise ValueError(
                f"grace_s and max_wait_s are durations >= 0 [s], got {grace_s} and {max_wait_s}"
            )
        self.enabled = enabled
        self.loop = loop
        self.send_first = send_first
        self.on_loop = on_loop
        self.grace_s = grace_s
        self.max_wait_s = max_wait_s
        self.stats = ForegroundStats()
        #: called with (start, end) [s, ``time.perf_counter``] of each wait that blocked
        self.on_wait: Callable[[float, float], None] | None = None
        self._cv = threading.Condition()
        self._answering: dict[int, int] = {}  # answers running, per owner (id)
        self._until: dict[int, float] = {}  # when the grace of each owner's last answer ends

    @classmethod
    def from_cfg(cls, cfg: WorkbenchCfg, loop: asyncio.AbstractEventLoop | None) -> Foreground:
        """The gate a workbench's config asks for, on the server's ``loop``."""
        return cls(
            enabled=cfg.answers_first,
            loop=loop,
            send_first=cfg.answer_sent_first,
            on_loop=cfg.answers_on_loop,
        )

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

    def let_send(self) -> None:
        """After a flush, on a callback's thread: block (the GIL released) until the event loop
        has had :data:`LOOP_TURNS` turns, in which it sends the flushed window, at most
        :data:`SEND_WAIT_S`. Returns at once without a loop, with ``send_first`` False, or on
        the loop's own thread."""
        loop = self.loop
        if loop is None or not self.send_first:
            return
        try:
            asyncio.get_running_loop()
            return  # on a loop's thread: it could not turn while this blocks
        except RuntimeError:
            pass
        turned = threading.Event()
        try:
            loop.call_soon_threadsafe(_after_turns, loop, LOOP_TURNS, turned.set)
        except RuntimeError:  # the loop is closed (the server stopped)
            return
        turned.wait(SEND_WAIT_S)

    @staticmethod
    def after_send(fn: Callable[[], None]) -> None:
        """On the event loop's thread: call ``fn`` there after :data:`LOOP_TURNS` turns of the
        loop, in which it sends the windows flushed so far."""
        loop = asyncio.get_running_loop()
        loop.call_soon(_after_turns, loop, LOOP_TURNS, fn)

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


def _after_turns(loop: asyncio.AbstractEventLoop, left: int, fn: Callable[[], None]) -> None:
    """Call ``fn`` on ``loop`` after ``left`` more turns of it."""
    if left == 0:
        fn()
    else:
        loop.call_soon(_after_turns, loop, left - 1, fn)


__all__ = ["GRACE_S", "LOOP_TURNS", "MAX_WAIT_S", "SEND_WAIT_S", "Foreground", "ForegroundStats"]
