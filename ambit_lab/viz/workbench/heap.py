"""The served workbench and the garbage collector: the heap frozen, and closed tabs collected when
a full collection holds no one up.

A served workbench holds the data, the models and each tab's scene and figures: about 380k
objects the collector tracks with the demo data, and 7k more per tab. A full collection walks
them all, holding the interpreter (and so every tab's answers) 0.2 s on this project's 2-core
machines; at random moments under load such collections had been most of the late edits. So
the heap is frozen (``gc.freeze``: the collector's permanent generation) once the data has
loaded and as each tab is made, and full collections only walk what was allocated since.

A closed tab's objects were frozen with it: only unfreezing everything and collecting frees
them (its scene and figures, 20-35 MB). That collection is the same 0.2 s hold, so
:class:`ClosedTabs` makes it only once no tab is open to be held up, or once ``most`` closed
tabs wait for it (then after the open tabs' answers, :mod:`~ambit_lab.viz.workbench.foreground`).
"""

from __future__ import annotations

import atexit
import gc
import threading
from collections.abc import Callable

GC_AFTER_CLOSE_S = 1.0  # a closed tab is looked at this long after it closed [s]
CLOSED_TABS_MOST = 8  # closed tabs that are collected even while other tabs are open


def freeze_heap(unfreeze: bool = False) -> None:
    """Collect, then move every object alive to the collector's permanent generation
    (``gc.freeze``; ``unfreeze``: first give the frozen objects back, so that garbage among
    them is collected too: one full collection of the whole heap)."""
    if unfreeze:
        gc.unfreeze()
    gc.collect()
    gc.freeze()
    if not _unfreeze_at_exit:  # so that the interpreter's last collection frees them
        atexit.register(gc.unfreeze)
        _unfreeze_at_exit.append(True)


_unfreeze_at_exit: list[bool] = []


class ClosedTabs:
    """Closed tabs waiting for the full collection that frees them.

    Args:
        open_tabs: how many tabs are open now.
        most: with tabs open, the closed tabs are collected once this many wait.
        gate: passed before collecting (the open tabs' answers first), or None.
        after_s: how long after a close it is looked at [s] (the server lets go of the
            client's objects meanwhile).
    """

    def __init__(
        self,
        open_tabs: Callable[[], int],
        most: int = CLOSED_TABS_MOST,
        gate: Callable[[], object] | None = None,
        after_s: float = GC_AFTER_CLOSE_S,
    ) -> None:
        if most < 1:
            raise ValueError(f"most is a count of closed tabs (1 or more), not {most}")
        self.open_tabs, self.most, self.gate, self.after_s = open_tabs, most, gate, after_s
        self.waiting = 0  # closed tabs not yet collected
        self.collections = 0  # full collections made for closed tabs
        self._lock = threading.Lock()

    def __repr__(self) -> str:
        return (
            f"ClosedTabs(waiting={self.waiting}, most={self.most}, collections={self.collections})"
        )

    def closed(self) -> None:
        """A tab has closed: collect ``after_s`` from now if no tab is open then, or if
        ``most`` closed tabs wait then."""
        with self._lock:
            self.waiting += 1
        timer = threading.Timer(self.after_s, self.collect_if_due)
        timer.daemon = True
        timer.start()

    def collect_if_due(self) -> bool:
        """Collect the closed tabs now if none is open or too many wait; whether it did."""
        with self._lock:
            if not self.waiting or (self.open_tabs() and self.waiting < self.most):
                return False
            if self.gate is not None and self.open_tabs():
                self.gate()
            freeze_heap(unfreeze=True)
            self.waiting = 0
            self.collections += 1
            return True


__all__ = ["CLOSED_TABS_MOST", "GC_AFTER_CLOSE_S", "ClosedTabs", "freeze_heap"]
