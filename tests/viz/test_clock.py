"""The playback clock: ticks while running, sleeps (no polling) while paused."""

from __future__ import annotations

import time

from ambit_lab.viz.workbench.clock import PlaybackClock


class _Playing:
    """A tab's playing flag, counting how often the clock reads it."""

    def __init__(self) -> None:
        self.on = False
        self.reads = 0
        self.ticks: list[float] = []

    def __call__(self) -> bool:
        self.reads += 1
        return self.on


def test_a_paused_clock_sleeps_and_a_woken_one_ticks_until_paused() -> None:
    playing = _Playing()
    clock = PlaybackClock(playing.ticks.append, playing, tick_s=0.01)
    try:
        time.sleep(0.3)  # paused: a polling clock would read the flag about 30 times
        assert playing.reads <= 2 and playing.ticks == []
        playing.on = True
        clock.wake()
        time.sleep(0.3)
        n = len(playing.ticks)
        assert n >= 5 and all(dt == 0.01 for dt in playing.ticks)
        playing.on = False
        time.sleep(0.05)
        reads, n = playing.reads, len(playing.ticks)
        time.sleep(0.3)
        assert len(playing.ticks) == n and playing.reads == reads  # asleep again
    finally:
        clock.close()
    clock._thread.join(1.0)
    assert not clock._thread.is_alive()


def test_close_stops_a_paused_and_a_running_clock() -> None:
    for on in (False, True):
        playing = _Playing()
        playing.on = on
        clock = PlaybackClock(playing.ticks.append, playing, tick_s=0.01)
        time.sleep(0.05)
        clock.close()
        clock._thread.join(1.0)
        assert not clock._thread.is_alive()
