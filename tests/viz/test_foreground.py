"""The answers-first gate: background work waits while any tab answers and for the grace
after, never longer than its bound; the tabs' workers pass it (a painter before its atomic
batch, not inside it); a callback lets viser's loop send its flushed answer before it goes
on, within a bound, and never blocks the loop itself."""

from __future__ import annotations

import asyncio
import threading
import time

import pytest
import viser

from ambit_lab.viz.workbench import foreground
from ambit_lab.viz.workbench.foreground import LOOP_TURNS, SEND_WAIT_S, Foreground
from ambit_lab.viz.workbench.worker import KeyedWorker, ScenePainter


def test_wait_returns_at_once_when_no_one_answers() -> None:
    gate = Foreground(grace_s=0.05)
    t0 = time.monotonic()
    assert gate.wait() == 0.0
    assert time.monotonic() - t0 < 0.01
    assert gate.stats.waits == 0


def test_background_waits_for_the_answer_and_its_grace() -> None:
    """A checkpoint reached during an answer returns once the answer has ended and its grace
    has passed, not before."""
    gate = Foreground(grace_s=0.05, max_wait_s=5.0)
    ended: list[float] = []
    passed: list[float] = []
    entered = threading.Event()

    def answer() -> None:
        with gate.answering():
            entered.set()
            time.sleep(0.1)
        ended.append(time.monotonic())

    t = threading.Thread(target=answer)
    t.start()
    entered.wait(1.0)
    waited = gate.wait()
    passed.append(time.monotonic())
    t.join()
    assert passed[0] >= ended[0] + 0.045  # the grace, too (clock slack: 5 ms)
    assert 0.1 <= waited < 1.0
    assert gate.stats.waits == 1 and gate.stats.answers == 1


def test_wait_is_bounded_by_max_wait() -> None:
    """An answer that never ends delays background work by max_wait_s, no more."""
    gate = Foreground(max_wait_s=0.1)
    with gate.answering():
        t0 = time.monotonic()
        gate.wait()
        dt = time.monotonic() - t0
    assert 0.09 <= dt < 0.5


def test_answers_nest_and_a_disabled_gate_never_waits() -> None:
    gate = Foreground(grace_s=0.0, max_wait_s=1.0)
    with gate.answering():
        with gate.answering():
            pass
        assert gate.answering_now()  # the outer answer still runs
    assert not gate.answering_now()
    off = Foreground(enabled=False)
    with off.answering():
        assert off.wait() == 0.0


def test_a_tabs_own_answer_does_not_hold_back_its_own_work() -> None:
    """Tab A's answer holds back B's background work, not A's (A's user waits for it: a
    "Sample" click's draw); once A's answer and grace are over, B's work goes on."""
    gate = Foreground(grace_s=0.05, max_wait_s=5.0)
    a, b = object(), object()
    with gate.answering(a):
        assert gate.wait(a) == 0.0
        assert gate.answering_now(b) and not gate.answering_now(a)
    t0 = time.monotonic()
    waited = gate.wait(b)  # A's grace
    assert 0.03 <= waited <= time.monotonic() - t0 + 1e-3
    assert not gate.answering_now(b)


def test_bad_durations_are_refused() -> None:
    with pytest.raises(ValueError, match="durations >= 0"):
        Foreground(grace_s=-1.0)


def test_a_worker_runs_its_work_after_the_answer() -> None:
    """Work submitted to a gated worker during an answer starts only after it ended."""
    gate = Foreground(grace_s=0.0, max_wait_s=5.0)
    w = KeyedWorker("test", gate=gate.wait)
    ran: list[float] = []
    with gate.answering():
        w.submit("x", lambda: ran.append(time.monotonic()))
        time.sleep(0.1)
        assert not ran
        ended = time.monotonic()
    assert w.wait_idle(5.0)
    assert ran and ran[0] >= ended
    w.close()


def test_a_painter_passes_the_gate_before_its_atomic_batch(server: viser.ViserServer) -> None:
    """The painter waits at the gate once, before the batch: inside ``atomic()`` no message of
    the tab would leave, its own answers included."""
    gate = Foreground(grace_s=0.0, max_wait_s=5.0)
    calls: list[str] = []

    def counting_wait() -> float:
        calls.append("gate")
        return gate.wait()

    p = ScenePainter(server, delay_s=0.05, gate=counting_wait)  # (one batch of the three)
    with gate.answering():
        for key in "abc":
            p.submit(key, lambda k=key: calls.append(k))  # type: ignore[misc]
        time.sleep(0.1)
        assert "a" not in calls
    assert p.wait_idle(5.0)
    assert calls[0] == "gate" and sorted(calls[1:]) == ["a", "b", "c"]
    p.close()


def _turns(loop: asyncio.AbstractEventLoop) -> list[int]:
    """A counter of the loop's turns from now on (one increment per turn, as long as it runs)."""
    count = [0]

    def tick() -> None:
        count[0] += 1
        if count[0] < 1000:
            loop.call_soon(tick)

    loop.call_soon_threadsafe(tick)
    return count


def test_let_send_waits_for_the_loops_turns(server: viser.ViserServer) -> None:
    """After a flush, a callback's thread blocks until viser's loop has turned LOOP_TURNS times
    (in which it sends the flushed window), not before."""
    loop = server.get_event_loop()
    count = _turns(loop)
    Foreground(loop=loop).let_send()
    assert count[0] >= LOOP_TURNS - 1, count  # (the counter may start a turn late)


def test_let_send_is_bounded_and_never_blocks_the_loop(
    server: viser.ViserServer, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A busy loop holds the callback back at most SEND_WAIT_S; without ``send_first``, or
    without a loop, it goes on at once; on the loop's own thread (an async callback) it returns
    at once too: the loop could not turn while it blocked."""
    loop = server.get_event_loop()
    gate = Foreground(loop=loop)
    loop.call_soon_threadsafe(time.sleep, 0.3)  # the loop busy for 0.3 s
    time.sleep(0.02)
    t0 = time.monotonic()
    gate.let_send()
    assert time.monotonic() - t0 < SEND_WAIT_S + 0.1

    monkeypatch.setattr(foreground, "SEND_WAIT_S", 2.0)  # a wait now shows
    time.sleep(0.3)
    loop.call_soon_threadsafe(time.sleep, 0.5)
    time.sleep(0.02)
    gate.send_first = False
    t0 = time.monotonic()
    gate.let_send()
    Foreground().let_send()  # no loop
    assert time.monotonic() - t0 < 0.25
    gate.send_first = True

    async def on_loop() -> float:
        t = time.monotonic()
        gate.let_send()
        return time.monotonic() - t

    assert asyncio.run_coroutine_threadsafe(on_loop(), loop).result(5.0) < 1.0


def test_after_send_calls_back_on_the_loop_after_its_turns(server: viser.ViserServer) -> None:
    """On the loop (a quick answer), ``after_send`` calls back there, LOOP_TURNS turns later:
    after the loop has sent what the answer flushed, not at once."""
    loop = server.get_event_loop()
    seen: list[tuple[int, bool]] = []
    done = threading.Event()

    async def answer() -> None:
        count = [0]

        def tick() -> None:
            count[0] += 1
            if count[0] < 100:
                loop.call_soon(tick)

        loop.call_soon(tick)  # turns counted from the answer on

        def after() -> None:
            seen.append((count[0], asyncio.get_running_loop() is loop))
            done.set()

        Foreground.after_send(after)
        assert not seen  # not yet: the loop has not turned

    asyncio.run_coroutine_threadsafe(answer(), loop).result(5.0)
    assert done.wait(5.0)
    ((turns, on_loop),) = seen
    assert on_loop and turns >= LOOP_TURNS - 1, seen
