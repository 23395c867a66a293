"""Serving the workbench: one :class:`~ambit_lab.viz.workbench.tab.Tab` per connected browser
tab, sharing the data (:class:`~ambit_lab.viz.workbench_data.WorkbenchData`), not the state."""

from __future__ import annotations

import atexit
import gc
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import viser

from ambit_lab.model import Robot
from ambit_lab.viz.workbench.config import WorkbenchCfg
from ambit_lab.viz.workbench.foreground import Foreground
from ambit_lab.viz.workbench.loop_process import LoopProcesses
from ambit_lab.viz.workbench.tab import Tab
from ambit_lab.viz.workbench_data import WorkbenchData

GC_AFTER_CLOSE_S = 1.0  # a closed tab's objects are collected this long after it closed [s]


@dataclass
class Workbench:
    """What :func:`setup` built: the server, the shared data, one :class:`Tab` per client id.

    Attributes:
        loops: the closed-loop worker processes the tabs share (None: closed loops run on
            each tab's job thread, ``WorkbenchCfg.closed_loop_processes``).
        foreground: the tabs' shared gate: answers first, background work after.
        on_session: called with each new tab (tests, scripts).
    """

    server: viser.ViserServer
    data: WorkbenchData
    cfg: WorkbenchCfg
    loops: LoopProcesses | None = None
    foreground: Foreground = field(default_factory=Foreground)
    sessions: dict[int, Tab] = field(default_factory=dict)
    on_session: list[Callable[[Tab], None]] = field(default_factory=list)

    def new_session(self, before: set[int], timeout_s: float = 60.0) -> Tab:
        """The tab of a client that connected after ``before`` (a copy of :attr:`sessions`'
        keys taken before it connected), once the server has made it.

        Raises:
            TimeoutError: no new tab within ``timeout_s``.
        """
        deadline = time.monotonic() + timeout_s
        while not (new := set(self.sessions) - before):
            if time.monotonic() > deadline:
                raise TimeoutError(f"no new tab within {timeout_s} s")
            time.sleep(0.02)
        return self.sessions[new.pop()]

    def close(self) -> None:
        """Close every tab and stop the closed-loop workers (the server is the caller's)."""
        for tab in list(self.sessions.values()):
            tab.close()
        if self.loops is not None:
            self.loops.close()


def setup(
    server: viser.ViserServer,
    robot: Robot,
    data: str | Path | None,
    cfg: WorkbenchCfg | None = None,
) -> Workbench:
    """Serve the workbench on ``server``: each connecting tab gets its own :class:`Tab`."""
    cfg = cfg or WorkbenchCfg()
    if cfg.switch_interval_s is not None:
        sys.setswitchinterval(cfg.switch_interval_s)
    loops = LoopProcesses(robot.name, cfg.loop_nice) if cfg.closed_loop_processes else None
    wb = Workbench(
        server,
        WorkbenchData(robot, data),
        cfg,
        loops,
        Foreground.from_cfg(cfg, server.get_event_loop()),
    )
    server.gui.configure_theme(control_width="large")

    @server.on_client_connect
    def _(client: viser.ClientHandle) -> None:
        tab = Tab(client, wb.data, cfg, wb.loops, wb.foreground)
        wb.sessions[client.client_id] = tab
        if cfg.gc_freeze:
            gc.freeze()  # the new tab's long-lived objects too (no collection: no pause)
        for cb in wb.on_session:
            cb(tab)

    @server.on_client_disconnect
    def _(client: viser.ClientHandle) -> None:
        tab = wb.sessions.pop(client.client_id, None)
        if tab is not None:
            tab.close()
            if cfg.gc_freeze:  # collect the closed tab once viser has let go of its client
                timer = threading.Timer(GC_AFTER_CLOSE_S, freeze_heap, kwargs={"unfreeze": True})
                timer.daemon = True
                timer.start()

    if cfg.gc_freeze:
        freeze_heap()
    return wb


def freeze_heap(unfreeze: bool = False) -> None:
    """Collect, then move every object alive to the garbage collector's permanent generation
    (``gc.freeze``), so later full collections do not traverse them (``unfreeze``: first give
    the frozen objects back, so that garbage among them is collected too).

    Why: a served workbench holds the data, the models and each tab's scene and figures; a
    full (generation 2) collection of all that took 40-230 ms of the GIL at random moments
    (measured during the load check), which was most of the edits answered later than twice
    their single-tab time. Frozen, the collector only walks what was allocated since.
    """
    if unfreeze:
        gc.unfreeze()
    gc.collect()
    gc.freeze()
    if not _unfreeze_at_exit:  # so that the interpreter's last collection frees them
        atexit.register(gc.unfreeze)
        _unfreeze_at_exit.append(True)


_unfreeze_at_exit: list[bool] = []


__all__ = ["Workbench", "freeze_heap", "setup"]
