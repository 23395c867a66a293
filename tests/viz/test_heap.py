"""Closed tabs' objects are frozen with them: they are collected (one full collection of the real
heap) only once no tab is open or enough of them wait, so a close holds up no open tab."""

from __future__ import annotations

import gc
import time
import weakref

import pytest

from ambit_lab.viz.workbench.heap import ClosedTabs


class _Tab:
    """Stands in for a closed tab's objects: a reference cycle, frozen."""

    def __init__(self) -> None:
        self.me = self


def _closed_tab() -> weakref.ref[_Tab]:
    tab = _Tab()
    gc.freeze()  # as each tab is, when it is made
    return weakref.ref(tab)


def _wait_collected(closed: ClosedTabs, n: int, timeout_s: float = 10.0) -> None:
    """Until ``closed`` has made ``n`` collections (the counters are set after it)."""
    deadline = time.monotonic() + timeout_s
    while closed.collections < n and time.monotonic() < deadline:
        time.sleep(0.01)
    with closed._lock:  # (its collection done)
        pass


@pytest.fixture(autouse=True)
def _thawed() -> object:
    yield None
    gc.unfreeze()  # (the test process's heap as it was)
    gc.collect()


def test_a_closed_tab_waits_while_another_is_open_and_goes_with_the_last() -> None:
    open_tabs, gated = [1], []
    closed = ClosedTabs(lambda: open_tabs[0], most=3, gate=lambda: gated.append(1), after_s=0.02)
    first = _closed_tab()
    closed.closed()
    time.sleep(0.3)
    assert first() is not None and closed.waiting == 1 and closed.collections == 0
    open_tabs[0] = 0  # the last open tab closes
    last = _closed_tab()
    closed.closed()
    _wait_collected(closed, 1)
    assert first() is None and last() is None
    assert closed.waiting == 0 and closed.collections == 1
    assert not gated  # no tab open: nobody's answers to wait for
    assert gc.get_freeze_count() > 0  # frozen again after the collection


def test_enough_closed_tabs_are_collected_even_with_tabs_open() -> None:
    gated: list[int] = []
    closed = ClosedTabs(lambda: 2, most=2, gate=lambda: gated.append(1), after_s=0.02)
    first = _closed_tab()
    closed.closed()
    time.sleep(0.2)
    assert first() is not None
    second = _closed_tab()
    closed.closed()
    _wait_collected(closed, 1)
    assert first() is None and second() is None
    assert closed.collections == 1 and gated == [1]  # after the open tabs' answers
    assert not closed.collect_if_due()  # nothing waits now


def test_most_must_be_a_count() -> None:
    with pytest.raises(ValueError, match="1 or more"):
        ClosedTabs(lambda: 0, most=0)
