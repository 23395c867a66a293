"""Work of one tab off viser's callback threads: a keyed queue on a thread of its own
(:class:`KeyedWorker`), used for the scene updates (:class:`ScenePainter`) and for heavy jobs
(sampling, selection).

Work submitted under a key replaces the work of that key still pending, and moves to the end
of the queue: it supersedes that work, after whatever came between (a drag that outpaces the
renderer sends only its latest pose; a second click on "Sample" while one draw waits replaces
it).

Why the scene goes through a painter: viser applies a message batch that touches the 3-D scene
inside a render frame, and in a browser without a GPU (headless Chromium, software WebGL) the
page's next paint waits for that frame (the compositor reads the WebGL canvas back). A GUI text
sent in the same batch as a scene change shows one or more frames late (0.5-1.4 s measured on
the workbench as it was), while a batch of GUI messages alone is applied at once. So a tab
answers an edit with its GUI (counts, fields), flushed on its own, and its painter sends the
scene work ``delay_s`` later in one atomic batch.
"""

from __future__ import annotations

import logging
import threading
from collections import OrderedDict
from collections.abc import Callable

import viser

log = logging.getLogger(__name__)


class KeyedWorker:
    """A thread that runs submitted work, latest per key, in batches.

    Args:
        name: the thread's name.
        delay_s: how long after the first pending submission a batch starts [s] (work that
            arrives meanwhile joins it).
        gate: called before each piece of work (e.g. :meth:`~ambit_lab.viz.workbench.
            foreground.Foreground.wait`: other tabs' answers first); None: no gate.
    """

    def __init__(
        self, name: str, delay_s: float = 0.0, gate: Callable[[], object] | None = None
    ) -> None:
        self.name = name
        self.delay_s = delay_s
        self.gate = gate
        self._pending: OrderedDict[str, Callable[[], None]] = OrderedDict()
        self._urgent = False  # a pending submission asked not to wait for the delay
        self._cv = threading.Condition()
        self._busy = False
        self._closed = False
        self._thread = threading.Thread(target=self._loop, name=name, daemon=True)
        self._thread.start()

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r}, pending={len(self._pending)})"

    def submit(self, key: str, fn: Callable[[], None], *, urgent: bool = False) -> None:
        """Run ``fn`` on the worker thread soon, replacing pending work of the same key;
        ``urgent`` work (with no GUI answer to let go first) does not wait for the delay."""
        with self._cv:
            if self._closed:
                return
            self._pending.pop(key, None)
            self._pending[key] = fn
            self._urgent = self._urgent or urgent
            self._cv.notify_all()

    def pending(self, key: str) -> bool:
        """Work of ``key`` waits to run."""
        with self._cv:
            return key in self._pending

    def wait_idle(self, timeout_s: float = 30.0) -> bool:
        """Block until nothing is pending or running; False on timeout."""
        with self._cv:
            return self._cv.wait_for(lambda: not self._pending and not self._busy, timeout_s)

    def close(self) -> None:
        """Stop the thread; pending work is dropped, running work finishes."""
        with self._cv:
            self._closed = True
            self._pending.clear()
            self._cv.notify_all()

    def run_batch(self, batch: list[Callable[[], None]], gated: bool = True) -> None:
        """Run one batch (override to wrap it), passing the gate before each piece of work
        (``gated``); an exception is logged, not raised."""
        for fn in batch:
            try:
                if gated and self.gate is not None:
                    self.gate()
                fn()
            except Exception:  # one bad piece of work must not stop the worker
                log.exception("%s: work failed", self.name)

    def _loop(self) -> None:
        while True:
            with self._cv:
                self._cv.wait_for(lambda: bool(self._pending) or self._closed)
                if self._closed:
                    return
                self._busy = True
                if self.delay_s > 0:
                    self._cv.wait_for(lambda: self._closed or self._urgent, self.delay_s)
                batch = list(self._pending.values())
                self._pending.clear()
                self._urgent = False
            try:
                self.run_batch(batch)
            finally:
                with self._cv:
                    self._busy = False
                    self._cv.notify_all()


class ScenePainter(KeyedWorker):
    """One tab's scene updates, sent ``delay_s`` after the GUI's answer in one atomic batch.

    Args:
        api: the tab's client handle (or a server, in tests).
        delay_s: the delay [s]; it lets the GUI's own batch reach the browser and be painted.
        gate: passed once before each batch, not inside it: the batch is one ``atomic()``
            block, which holds back every message of the tab, its answers too.
    """

    def __init__(
        self,
        api: viser.ViserServer | viser.ClientHandle,
        delay_s: float = 0.06,
        gate: Callable[[], object] | None = None,
    ) -> None:
        self.api = api
        super().__init__("scene-painter", delay_s, gate)

    def run_batch(self, batch: list[Callable[[], None]], gated: bool = True) -> None:
        if gated and self.gate is not None:
            self.gate()
        with self.api.atomic():
            super().run_batch(batch, gated=False)
        self.api.flush()


__all__ = ["KeyedWorker", "ScenePainter"]
