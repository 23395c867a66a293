"""The playback clock of one tab: a thread that advances the playback time while playing."""

from __future__ import annotations

import threading
from collections.abc import Callable

PLAYBACK_DT_S = 0.05  # clock tick [s]


class PlaybackClock:
    """Calls ``advance(dt_s)`` every ``tick_s`` while ``running()`` says so; while it does not,
    the thread sleeps until :meth:`wake` (a paused tab's clock costs no wake-ups: it had polled
    20 times a second, each a thread to schedule and the interpreter to take).

    ``advance`` receives the wall time elapsed since the last tick [s] and decides what it means
    (the tab scales it by the playback speed and stops at the end).

    Args:
        advance: called with the tick's wall time [s].
        running: whether the clock should advance now.
        tick_s: the tick [s].
    """

    def __init__(
        self,
        advance: Callable[[float], None],
        running: Callable[[], bool],
        tick_s: float = PLAYBACK_DT_S,
    ) -> None:
        self.advance = advance
        self.running = running
        self.tick_s = tick_s
        self._stop = threading.Event()
        self._woken = threading.Event()
        self._thread = threading.Thread(target=self._loop, name="playback-clock", daemon=True)
        self._thread.start()

    def __repr__(self) -> str:
        return f"PlaybackClock(tick_s={self.tick_s}, alive={self._thread.is_alive()})"

    def _loop(self) -> None:
        while not self._stop.is_set():
            if not self.running():
                self._woken.wait()  # until playing starts (or the clock closes)
                self._woken.clear()
                continue
            if self._stop.wait(self.tick_s):
                return
            if self.running():
                self.advance(self.tick_s)

    def wake(self) -> None:
        """``running()`` may have turned true: tick again (call after starting playback)."""
        self._woken.set()

    def close(self) -> None:
        """Stop the thread."""
        self._stop.set()
        self._woken.set()


__all__ = ["PLAYBACK_DT_S", "PlaybackClock"]
