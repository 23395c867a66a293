"""Serving the workbench: one :class:`~ambit_lab.viz.workbench.tab.Tab` per connected browser
tab, sharing the data (:class:`~ambit_lab.viz.workbench_data.WorkbenchData`), not the state."""

from __future__ import annotations

import gc
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import viser

from ambit_lab.model import Robot
from ambit_lab.viz.workbench.config import WorkbenchCfg
from ambit_lab.viz.workbench.foreground import Foreground
from ambit_lab.viz.workbench.heap import ClosedTabs, freeze_heap
from ambit_lab.viz.workbench.loop_process import LoopProcesses
from ambit_lab.viz.workbench.tab import Tab
from ambit_lab.viz.workbench_data import WorkbenchData


@dataclass
class Workbench:
    """What :func:`setup` built: the server, the shared data, one :class:`Tab` per client id.

    Attributes:
        loops: the closed-loop worker processes the tabs share (None: closed loops run on
            each tab's job thread, ``WorkbenchCfg.closed_loop_processes``).
        foreground: the tabs' shared gate: answers first, background work after.
        on_session: called with each new tab (tests, scripts).
        closed: the closed tabs waiting to be collected (None: the heap is not frozen,
            ``WorkbenchCfg.gc_freeze``).
    """

    server: viser.ViserServer
    data: WorkbenchData
    cfg: WorkbenchCfg
    loops: LoopProcesses | None = None
    foreground: Foreground = field(default_factory=Foreground)
    sessions: dict[int, Tab] = field(default_factory=dict)
    on_session: list[Callable[[Tab], None]] = field(default_factory=list)
    closed: ClosedTabs | None = None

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
    loops = (
        LoopProcesses(robot.name, cfg.loop_nice, cfg.loop_idle)
        if cfg.closed_loop_processes
        else None
    )
    wb = Workbench(
        server,
        WorkbenchData(robot, data),
        cfg,
        loops,
        Foreground.from_cfg(cfg, server.get_event_loop()),
    )
    if cfg.gc_freeze:
        wb.closed = ClosedTabs(
            lambda: len(wb.sessions), cfg.gc_closed_tabs_most, wb.foreground.wait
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
            if wb.closed is not None:  # collected when that holds up no open tab
                wb.closed.closed()

    if cfg.gc_freeze:
        freeze_heap()
    return wb


__all__ = ["Workbench", "setup"]
