"""The scheduler slice a thread asks for (``benchmarks/sched_slice.py``, a lever of the load
check; real system calls, on this kernel)."""

from __future__ import annotations

import os
import platform
import subprocess
import sys
import threading
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

import pytest

sys.path.insert(0, str(Path(__file__).parents[1] / "benchmarks"))
from sched_slice import set_process_slice, set_slice, slice_s

T = TypeVar("T")


def _kernel_has_custom_slices() -> bool:
    """Linux 6.12 or later (``sched_runtime`` sets a fair thread's slice)."""
    if sys.platform != "linux":
        return False
    major, minor = (int(x) for x in platform.release().split(".")[:2])
    return (major, minor) >= (6, 12)


needs_slices = pytest.mark.skipif(
    not _kernel_has_custom_slices(), reason="custom slices need Linux 6.12+"
)


def _in_thread(fn: Callable[[], T]) -> T:
    """``fn()`` on a thread of its own (pytest's own thread keeps its slice)."""
    out: list[T] = []
    t = threading.Thread(target=lambda: out.append(fn()))
    t.start()
    t.join()
    return out[0]


@needs_slices
def test_a_thread_gets_the_slice_it_asks_for_and_keeps_its_niceness() -> None:
    def ask() -> tuple[bool, float, float, int]:
        tid = threading.get_native_id()
        os.setpriority(os.PRIO_PROCESS, tid, os.getpriority(os.PRIO_PROCESS, tid) + 3)
        nice = os.getpriority(os.PRIO_PROCESS, tid)
        before = slice_s()
        ok = set_slice(2.5e-4)
        return ok, before, slice_s(), os.getpriority(os.PRIO_PROCESS, tid) - nice

    ok, before, after, nice_change = _in_thread(ask)
    assert ok
    assert after == pytest.approx(2.5e-4)
    assert before != pytest.approx(2.5e-4)
    assert nice_change == 0


@needs_slices
def test_a_thread_started_later_inherits_the_slice() -> None:
    def ask() -> float:
        set_slice(3e-4)
        return _in_thread(slice_s)

    assert _in_thread(ask) == pytest.approx(3e-4)


@needs_slices
def test_a_process_slice_reaches_each_of_its_threads() -> None:
    code = (
        "import threading, time\n"
        "for _ in range(3): threading.Thread(target=time.sleep, args=(30,), daemon=True).start()\n"
        "print('up', flush=True); time.sleep(30)"
    )
    child = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout is not None and child.stdout.readline().strip() == "up"
        assert set_process_slice(0.05, child.pid) == 4
        tids = [int(t) for t in os.listdir(f"/proc/{child.pid}/task")]
        assert {round(slice_s(t) * 1e3, 3) for t in tids} == {50.0}
    finally:
        child.kill()
        child.wait()
    assert set_process_slice(0.05, child.pid) == 0  # an ended process has no threads


def test_a_slice_out_of_the_kernels_bounds_is_refused_with_them() -> None:
    with pytest.raises(ValueError, match=r"\[0.0001, 0.1\] s, got 0.5"):
        set_slice(0.5)
