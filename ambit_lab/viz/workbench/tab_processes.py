"""Each browser tab in a process of its own (:class:`TabProcesses`), behind one front door
(:mod:`~ambit_lab.viz.workbench.front`).

Why: the tabs of one server share one interpreter lock. An edit's answer ("survive: N") is a
few milliseconds of work; while other tabs' scene painters, coordinate plots and closed-loop
tails hold the lock, it waits for the interpreter's thread switches (5 ms each), and the load
check (``benchmarks/bench_app_load.py``) counted single edits at 2-7x their single-tab time
behind such work. In a process of its own a tab's answer competes with the other tabs only for
the machine's cores, where the kernel's scheduler hands a woken process a core within a
fraction of a millisecond.

A tab process is a whole workbench (:func:`~ambit_lab.viz.workbench.app.setup` on a viser
server of its own, on a free port of the loopback interface) that serves one client and exits
when that client leaves. Processes are spawned ahead (``spare`` of them): importing the stack
and loading the robot takes 5-10 s, which a user opening a tab should not wait for. Each has its
own closed-loop worker (:class:`~ambit_lab.viz.workbench.loop_process.LoopProcesses`), spawned at
its first closed loop as in a server of one process.

The parent talks to a tab process on a pipe: ``("get", path)`` reads an attribute of its tab
(``"state.counts.surviving"``), ``("call", path, args)`` calls a method of it, ``("pids",)``
lists the process and its closed-loop workers; the answer is ``("ok", value)`` or ``("error",
text)``. Scripts and the load check read the tabs' state that way (:class:`RemoteTab`).
"""

from __future__ import annotations

import atexit
import contextlib
import functools
import io
import multiprocessing as mp
import os
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ambit_lab.viz.workbench.config import WorkbenchCfg

START_TIMEOUT_S = 180.0  # a tab process must be ready within this [s]


def resolve(obj: object, path: str) -> Any:
    """``obj.a.b.c`` for ``path`` "a.b.c" (an empty path: ``obj``)."""
    return functools.reduce(getattr, [p for p in path.split(".") if p], obj)


def _serve_tab(conn: Any, robot_name: str, data: str | None, cfg: WorkbenchCfg) -> None:
    """A tab process's life (the child): a workbench on a viser server of its own, its port
    reported on ``conn``; requests served until its one client has come and gone."""
    import viser

    from ambit_lab.model import load_robot
    from ambit_lab.viz.workbench.app import setup

    with contextlib.redirect_stdout(io.StringIO()):  # viser's banner names an inner port
        server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        wb = setup(server, load_robot(robot_name), data, cfg)
    except Exception as err:  # a bad data folder: said to the parent, which raises it
        conn.send(("error", f"{type(err).__name__}: {err}"))
        server.stop()
        return
    came, left = threading.Event(), threading.Event()
    wb.on_session.append(lambda _tab: came.set())
    server.on_client_disconnect(lambda _client: left.set())
    conn.send(("ready", server.get_port(), os.getpid()))
    try:
        while not left.is_set():  # (a spare waits for its client as long as it takes)
            if not conn.poll(0.1):
                continue
            try:
                req = conn.recv()
            except EOFError:  # the front door went away
                return
            if req[0] == "close":
                return
            try:
                conn.send(("ok", _answer(wb, came, req)))
            except Exception as err:  # reported to the caller; the tab goes on
                conn.send(("error", f"{type(err).__name__}: {err}"))
    finally:
        wb.close()
        server.stop()


def _answer(wb: Any, came: threading.Event, req: tuple[Any, ...]) -> Any:
    if req[0] not in ("get", "call", "pids"):
        raise ValueError(f"unknown request {req[0]!r}: expected 'get', 'call', 'pids' or 'close'")
    if req[0] == "pids":
        return [os.getpid(), *(w.proc.pid for w in (wb.loops._all if wb.loops else []))]
    if not came.wait(60.0):
        raise TimeoutError("no client has connected to this tab process")
    (tab,) = wb.sessions.values()
    if req[0] == "get":
        return resolve(tab, req[1])
    return resolve(tab, req[1])(*req[2])


class TabProcess:
    """One tab process (spawned): its ``port``, its ``pid``, and the calls of the pipe."""

    def __init__(self, robot_name: str, data: str | None, cfg: WorkbenchCfg) -> None:
        ctx = mp.get_context("spawn")
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(
            target=_serve_tab, args=(child, robot_name, data, cfg), name="ambit-tab"
        )  # (not a daemon: it has a child of its own, its closed-loop worker)
        self.proc.start()
        child.close()
        self._lock = threading.Lock()
        self.port = 0
        self.pid = self.proc.pid
        self._ready = threading.Event()

    def __repr__(self) -> str:
        return f"TabProcess(pid={self.pid}, port={self.port}, alive={self.proc.is_alive()})"

    def wait_ready(self, timeout_s: float = START_TIMEOUT_S) -> TabProcess:
        """Block until the process serves its port (raises ``RuntimeError`` if it does not)."""
        with self._lock:
            if not self._ready.is_set():
                if not self.conn.poll(timeout_s):
                    self.proc.kill()
                    raise RuntimeError(f"a tab process did not start in {timeout_s} s")
                try:
                    msg = self.conn.recv()
                except EOFError:
                    msg = ("error", f"it exited with code {self.proc.exitcode}")
                if msg[0] == "error":
                    raise RuntimeError(f"a tab process could not serve the workbench: {msg[1]}")
                _, self.port, self.pid = msg
                self._ready.set()
        return self

    def ask(self, *req: Any) -> Any:
        """Send ``req`` (see the module) and return its answer (raises its error)."""
        with self._lock:
            self.conn.send(req)
            kind, value = self.conn.recv()
        if kind == "error":
            raise RuntimeError(f"tab process {self.pid}: {value}")
        return value

    def close(self, timeout_s: float = 10.0) -> None:
        """Ask the process to exit (killed if it has not after ``timeout_s``)."""
        try:
            with self._lock:
                self.conn.send(("close",))
        except OSError:
            pass
        self.proc.join(timeout_s)
        if self.proc.is_alive():
            self.proc.kill()


class RemoteTab:
    """A tab in a tab process, read and driven as the load check and scripts drive a local
    :class:`~ambit_lab.viz.workbench.tab.Tab`: ``get("state.tolerance")``,
    ``call("load_episode", 7)``."""

    def __init__(self, process: TabProcess) -> None:
        self.process = process

    def __repr__(self) -> str:
        return f"RemoteTab({self.process!r})"

    def get(self, path: str) -> Any:
        """The tab's attribute ``path`` (dotted), as a copy (pickled)."""
        return self.process.ask("get", path)

    def call(self, path: str, *args: Any) -> Any:
        """Call the tab's method ``path`` with ``args``; what it returns, as a copy."""
        return self.process.ask("call", path, args)


class TabProcesses:
    """The front door's tab processes: ``spare`` started ahead; :meth:`take` hands one out
    and starts its replacement.

    Args:
        robot_name: the robot every tab shows.
        data: the workbench data folder (None: episodes generated on demand).
        cfg: every tab's configuration.
        spare: processes kept started ahead of the next tab (at least 1).

    Raises:
        RuntimeError: the first process could not serve (a bad data folder: its reason).
    """

    def __init__(
        self, robot_name: str, data: str | Path | None, cfg: WorkbenchCfg, spare: int = 1
    ) -> None:
        if spare < 1:
            raise ValueError(
                f"spare is the number of tab processes started ahead (>= 1), got {spare}"
            )
        self.robot_name, self.cfg = robot_name, cfg
        self.data = None if data is None else str(data)
        self._lock = threading.Lock()
        self._spare: list[TabProcess] = [self._new() for _ in range(spare)]
        self.taken: list[TabProcess] = []
        self.on_take: list[Callable[[TabProcess], None]] = []
        atexit.register(self.close)  # (before multiprocessing joins its children at exit)
        try:
            self._spare[0].wait_ready()  # a bad configuration fails here, not at the first tab
        except RuntimeError:
            self.close()
            raise

    def __repr__(self) -> str:
        return (
            f"TabProcesses({self.robot_name!r}, spare={len(self._spare)}, taken={len(self.taken)})"
        )

    def _new(self) -> TabProcess:
        return TabProcess(self.robot_name, self.data, self.cfg)

    def take(self) -> TabProcess:
        """A started tab process for a new client (blocks until it serves), replaced by a new
        spare."""
        with self._lock:
            p = self._spare.pop(0)
            while not p.proc.is_alive():  # a spare that died (killed, out of memory): the next
                p = self._spare.pop(0) if self._spare else self._new()
            self._spare.append(self._new())
            self.taken.append(p)
        p.wait_ready()
        for cb in self.on_take:
            cb(p)
        return p

    def release(self, p: TabProcess) -> None:
        """The client of ``p`` left: the process exits."""
        with self._lock:
            if p in self.taken:
                self.taken.remove(p)
        p.close()

    def close(self) -> None:
        """Stop every tab process, taken or spare."""
        with self._lock:
            procs, self.taken, self._spare = [*self.taken, *self._spare], [], []
        for p in procs:
            p.close()


__all__ = ["RemoteTab", "TabProcess", "TabProcesses", "resolve"]
