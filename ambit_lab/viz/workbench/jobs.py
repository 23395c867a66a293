"""A tab's heavy jobs (a closed loop, a live oracle generation, a run anew): one at a time on the
tab's job thread, with a fraction done and a Cancel that stops the work.

:class:`HeavyJobs` runs the work on the tab's :class:`~ambit_lab.viz.workbench.worker.
KeyedWorker` (never on viser's callback threads, so other tabs' edits go on) and records in a
:class:`JobState` what runs, how far it is and how the last one ended. The work reports through
:meth:`HeavyJobs.stage`, a step hook for the library's loops (``on_step`` of
:func:`~ambit_lab.planner.methods.run_method`, :func:`~ambit_lab.control.rollout.rollout`, the
oracle): it updates the fraction and, once Cancel was pressed, raises :class:`JobCancelledError`,
which stops the loop at that control step; the job then ends "cancelled".
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

from ambit_lab.control.simulation import StepHook
from ambit_lab.viz.workbench.worker import KeyedWorker

log = logging.getLogger(__name__)

SHOW_EVERY_S = 0.1  # the progress bar is sent at most this often [s]


class JobCancelledError(Exception):
    """A heavy job stopped by its Cancel button (raised inside the job's loop)."""


@dataclass(kw_only=True)
class JobState:
    """The tab's heavy job.

    Attributes:
        name: the job running or queued ("" when none), e.g. ``closed loop``.
        fraction: its fraction done in [0, 1].
        cancel_requested: Cancel was pressed while it ran.
        started: heavy jobs started in this tab.
        last: the name of the last job that ended ("" when none yet).
        outcome: how it ended: ``done``, ``cancelled`` or ``failed: <reason>``.
        ended_at_fraction: its fraction done when it ended.
    """

    name: str = ""
    fraction: float = 0.0
    cancel_requested: bool = False
    started: int = 0
    last: str = ""
    outcome: str = ""
    ended_at_fraction: float = 0.0

    @property
    def running(self) -> bool:
        return bool(self.name)

    def line(self) -> str:
        """One status line: ``closed loop: 42 %``, ``closed loop: cancelled`` ("" before the
        first job)."""
        if self.running:
            cancel = " (cancelling ...)" if self.cancel_requested else ""
            return f"{self.name}: {100 * self.fraction:.0f} %{cancel}"
        return f"{self.last}: {self.outcome}" if self.last else ""


class HeavyJobs:
    """Runs one tab's heavy jobs, one at a time, on its job worker.

    Args:
        worker: the tab's job thread.
        state: the job's state (in the tab's state).
        lock: the tab's lock (held while the state changes).
        show: shows the state (the progress bar, the Cancel button); called on any thread.
    """

    def __init__(
        self,
        worker: KeyedWorker,
        state: JobState,
        lock: threading.RLock,
        show: Callable[[JobState], None],
    ) -> None:
        self.worker = worker
        self.state = state
        self.lock = lock
        self.show = show
        self._cancel = threading.Event()
        self._shown_at = 0.0

    def __repr__(self) -> str:
        return f"HeavyJobs({self.state.line()!r})"

    def start(self, name: str, work: Callable[[], object]) -> bool:
        """Queue ``work`` as the heavy job ``name``; False (nothing queued) while another runs."""
        with self.lock:
            st = self.state
            if st.running:
                return False
            st.name, st.fraction, st.cancel_requested = name, 0.0, False
            st.started += 1
            self._cancel.clear()
            self.show(st)
        self.worker.submit("heavy", lambda: self._run(work), urgent=True)
        return True

    def cancel(self) -> None:
        """Stop the running job at its next control step (no effect when none runs)."""
        with self.lock:
            if self.state.running:
                self.state.cancel_requested = True
                self._cancel.set()
                self.show(self.state)

    def check(self) -> None:
        """Raise :class:`JobCancelledError` once Cancel was pressed (inside a job's loop)."""
        if self._cancel.is_set():
            raise JobCancelledError(f"{self.state.name or 'job'} cancelled")

    def progress(self, fraction: float) -> None:
        """Set the fraction done (shown at most every :data:`SHOW_EVERY_S`); a no-op outside a
        job (an action called directly, e.g. by a script)."""
        st = self.state
        if not st.running:
            return
        st.fraction = min(max(float(fraction), 0.0), 1.0)
        now = time.monotonic()
        if now - self._shown_at >= SHOW_EVERY_S:
            self._shown_at = now
            self.show(st)

    def stage(self, lo: float, hi: float) -> StepHook:
        """A step hook for a loop that covers the fractions [lo, hi] of the job: it checks for
        a cancel and reports ``lo + (hi - lo) * done / total``."""

        def hook(done: int, total: int) -> None:
            self.check()
            self.progress(lo + (hi - lo) * done / max(total, 1))

        return hook

    def _run(self, work: Callable[[], object]) -> None:
        outcome = "done"
        try:
            work()
        except JobCancelledError:
            outcome = "cancelled"
        except Exception as err:  # shown to the user; the worker goes on
            log.exception("heavy job %s failed", self.state.name)
            outcome = f"failed: {err}"
        with self.lock:
            st = self.state
            st.last, st.outcome, st.ended_at_fraction = st.name, outcome, st.fraction
            st.name, st.cancel_requested = "", False
            self._cancel.clear()
            self.show(st)


__all__ = ["HeavyJobs", "JobCancelledError", "JobState"]
