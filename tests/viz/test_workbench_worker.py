"""The tab's workers: latest work per key, order kept, delay and urgency, idle waiting."""

from __future__ import annotations

import threading
import time

import viser

from ambit_lab.viz.workbench.worker import KeyedWorker, ScenePainter


def test_latest_work_per_key_in_order() -> None:
    """While the worker is busy, a second submission of a key replaces the first and moves
    behind the keys submitted in between; every key runs once, in that order."""
    w = KeyedWorker("test")
    gate = threading.Event()
    ran: list[str] = []

    def block() -> None:
        gate.wait()

    w.submit("block", block)
    time.sleep(0.05)  # the worker is inside "block"
    w.submit("a", lambda: ran.append("a1"))
    w.submit("b", lambda: ran.append("b"))
    w.submit("a", lambda: ran.append("a2"))
    assert w.pending("a") and w.pending("b")
    gate.set()
    assert w.wait_idle(5.0)
    assert ran == ["b", "a2"]
    w.close()


def test_failing_work_does_not_stop_the_worker() -> None:
    """An exception in one piece of work is logged; later work still runs."""
    w = KeyedWorker("test")
    ran: list[int] = []

    def boom() -> None:
        raise RuntimeError("boom")

    w.submit("x", boom)
    w.submit("y", lambda: ran.append(1))
    assert w.wait_idle(5.0) and ran == [1]
    w.close()


def test_painter_waits_its_delay_unless_urgent(server: viser.ViserServer) -> None:
    """The painter sends a batch no earlier than its delay after the first submission; urgent
    work goes at once."""
    painter = ScenePainter(server, delay_s=0.3)
    t0 = time.perf_counter()
    done: list[float] = []
    painter.submit("a", lambda: done.append(time.perf_counter() - t0))
    assert painter.wait_idle(5.0)
    assert done[0] >= 0.29
    t0 = time.perf_counter()
    painter.submit("b", lambda: done.append(time.perf_counter() - t0), urgent=True)
    assert painter.wait_idle(5.0)
    assert done[1] < 0.2
    painter.close()
