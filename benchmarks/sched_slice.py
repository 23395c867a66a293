"""The scheduler's time slice a thread asks for (Linux 6.12+, the EEVDF scheduler): a lever
of the load check (``bench_app_load.py --ab-what slice``), not used by the app, since it moved
the load bar no further than the machine's noise (results/app/README.md, session 20).

Under EEVDF a thread that wakes up preempts the running one at once only if it asked for a
shorter slice (the ``PREEMPT_SHORT`` feature); with equal slices (the default, 0.7 ms times
1 + log2 of the cores) the running thread may finish its slice first, even at a higher
niceness. A batch process (the closed-loop workers) asking for a long slice and the server's
answering threads asking for a short one let an answer take a core the moment it is ready.

``sched_setattr(2)`` with ``sched_runtime`` set is the kernel's interface for it; it needs no
privilege for ``SCHED_OTHER``. Python has no binding, so this calls the system call through
``ctypes``. Kernels before 6.12 keep ``sched_runtime`` for deadline tasks only: there the call
leaves the slice alone and :func:`slice_s` reads back the default.
"""

from __future__ import annotations

import ctypes
import functools
import os
import platform
from pathlib import Path

#: the x86-64 and aarch64 system-call numbers of ``sched_setattr`` and ``sched_getattr``
_SYSCALLS = {"x86_64": (314, 315), "aarch64": (274, 275)}
#: the kernel's bounds on a requested slice [s]
SLICE_MIN_S, SLICE_MAX_S = 1e-4, 0.1


class _SchedAttr(ctypes.Structure):
    _fields_ = [
        ("size", ctypes.c_uint32),
        ("sched_policy", ctypes.c_uint32),
        ("sched_flags", ctypes.c_uint64),
        ("sched_nice", ctypes.c_int32),
        ("sched_priority", ctypes.c_uint32),
        ("sched_runtime", ctypes.c_uint64),
        ("sched_deadline", ctypes.c_uint64),
        ("sched_period", ctypes.c_uint64),
        ("sched_util_min", ctypes.c_uint32),
        ("sched_util_max", ctypes.c_uint32),
    ]


@functools.cache
def _libc() -> ctypes.CDLL:
    """The C library (loaded once)."""
    return ctypes.CDLL(None, use_errno=True)


def _syscall(which: int, tid: int, attr: _SchedAttr, *extra: int) -> None:
    """Call ``sched_setattr`` (0) or ``sched_getattr`` (1) for ``tid``; raise ``OSError``."""
    numbers = _SYSCALLS.get(platform.machine())
    if numbers is None:
        raise OSError(f"sched_setattr: no system-call number for {platform.machine()!r}")
    if _libc().syscall(numbers[which], tid, ctypes.byref(attr), *extra) != 0:
        err = ctypes.get_errno()
        raise OSError(err, f"{('sched_setattr', 'sched_getattr')[which]}: {os.strerror(err)}")


def _attr(tid: int) -> _SchedAttr:
    """Thread ``tid``'s scheduling attributes (policy, niceness, slice)."""
    attr = _SchedAttr()
    _syscall(1, tid, attr, ctypes.sizeof(attr), 0)
    return attr


def slice_s(tid: int = 0) -> float:
    """The slice thread ``tid`` (0: the calling thread) runs with [s]."""
    return _attr(tid).sched_runtime * 1e-9


def set_slice(seconds: float, tid: int = 0) -> bool:
    """Ask for a slice of ``seconds`` (within [1e-4, 0.1] s) for thread ``tid`` (0: the calling
    thread), its policy and niceness unchanged. False where the kernel or the platform has no
    such call (the slice then stays the default); a bad ``seconds`` raises ``ValueError``."""
    if not SLICE_MIN_S <= seconds <= SLICE_MAX_S:
        raise ValueError(f"a slice must lie in [{SLICE_MIN_S}, {SLICE_MAX_S}] s, got {seconds}")
    try:
        attr = _attr(tid)  # its policy and niceness, written back as they are
        attr.size, attr.sched_flags = ctypes.sizeof(_SchedAttr), 0
        attr.sched_runtime = round(seconds * 1e9)
        _syscall(0, tid, attr, 0)
    except OSError:
        return False
    return True


def threads_of(pid: int) -> list[int]:
    """The thread ids of process ``pid`` (from ``/proc``; empty once it has ended)."""
    try:
        return [int(p.name) for p in Path(f"/proc/{pid}/task").iterdir()]
    except OSError:
        return []


def set_process_slice(seconds: float, pid: int) -> int:
    """Ask for a slice of ``seconds`` for each thread of process ``pid``; how many took it.
    Threads started later keep their creator's slice."""
    return sum(set_slice(seconds, tid) for tid in threads_of(pid))
