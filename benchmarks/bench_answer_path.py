"""Where one edit's answer time goes, across processes on one clock (``time.perf_counter``,
CLOCK_MONOTONIC on Linux): a user process (a :class:`~ambit_lab.viz.wire_client.WireClient`)
clicks "Add keep-out box" and waits for "constraints (1)"; the server times its callback
(start, flush of the answer, end); viser stamps the window it encodes, the kernel stamps its
arrival on the client's socket, and the client times when its threads have read it. Printed:
the median of each stage's end since the click [ms], over ``reps`` adds (a clear between
them, the tab idle before each), one tab alone, no closed loops.

Run: ``.venv/bin/python benchmarks/bench_answer_path.py [--reps 30] [--no-send-first]
[--no-on-loop] [--json]``; ``--no-send-first``: the callback goes on after its flush without
letting viser's loop send the answer first (``WorkbenchCfg.answer_sent_first``);
``--no-on-loop``: the click is answered on viser's thread pool, not on its event loop
(``WorkbenchCfg.answers_on_loop``; on the loop, ``callback_end`` is the answer's end, its
scene work following on the tab's tail thread).
"""

from __future__ import annotations

import json as json_lib
import multiprocessing as mp
import statistics
import time
from collections.abc import Callable
from typing import Any

import tyro
from bench_app_browser import serve_workbench

from ambit_lab.provenance import provenance

EPISODE = 18  # traversal: the browser tests' episode
STAGES = ("callback", "flush", "encoded", "on_socket", "arrived", "shown", "callback_end")


def _user(port: int, conn: Any, reps: int) -> None:
    """The user process: ``reps`` adds (and clears); (click, encoded, on the socket, arrived,
    shown) [s]."""
    from ambit_lab.viz.wire_client import WireClient

    c = WireClient(port)
    c.wait_for_text("survive:", 120.0)
    conn.send("ready")
    conn.recv()  # the tab is idle
    out = []
    for _ in range(reps):
        t0 = time.perf_counter()
        c.click("Add keep-out box")
        shown = c.wait_for_text("constraints (1)", 10.0)
        encoded, on_socket, arrived = c.stamps[-1]  # the window that held it
        out.append((t0, encoded, on_socket, arrived, shown))
        conn.send("added")
        conn.recv()  # the tab idle again
        c.click("Clear constraints")
        c.wait_for_text("no constraints", 10.0)
        conn.send("cleared")
        conn.recv()
    conn.send(out)
    c.close()


def _instrument(marks: list[dict[str, float]]) -> None:
    """Time each GUI callback of the workbench (start, first flush, end) into ``marks``."""
    from ambit_lab.viz.workbench.gui import TabGui
    from ambit_lab.viz.workbench.tab import Tab

    send = Tab.send
    now: dict[str, float] = {}

    def timed(run: Callable[[TabGui, Any], Any]) -> Callable[[TabGui, Any], Any]:
        """``run`` (a way of answering), timed; an answer on the loop that did not run (the tab
        busy: it goes to a thread, timed there) leaves no mark."""

        def timed_run(self: TabGui, action: Any) -> Any:
            now.clear()
            now["callback"] = time.perf_counter()
            if (ran := run(self, action)) is not False:
                marks.append(dict(now, callback_end=time.perf_counter()))
            return ran

        return timed_run

    def timed_send(self: Tab) -> None:
        now.setdefault("flush", time.perf_counter())
        send(self)

    TabGui.user = timed(TabGui.user)  # type: ignore[method-assign,assignment]
    TabGui.answer_on_loop = timed(TabGui.answer_on_loop)  # type: ignore[method-assign,assignment]
    Tab.send = timed_send  # type: ignore[method-assign]


def main(reps: int = 30, send_first: bool = True, on_loop: bool = True, json: bool = False) -> None:
    """Print the stages' medians [ms since the click] (``--json``: as JSON)."""
    marks: list[dict[str, float]] = []
    _instrument(marks)
    cfg = {"answer_sent_first": send_first, "answers_on_loop": on_loop}
    with serve_workbench(closed_loop_processes=False, **cfg) as wb:
        ctx = mp.get_context("spawn")
        here, there = ctx.Pipe()
        before = set(wb.sessions)
        proc = ctx.Process(target=_user, args=(wb.server.get_port(), there, reps))
        proc.start()
        here.recv()
        tab = wb.new_session(before)
        tab.load_episode(EPISODE)
        adds = []
        for _ in range(2 * reps + 1):
            tab.wait_idle(60.0)
            time.sleep(0.3)
            marks.clear()
            here.send("go")
            if (msg := here.recv()) == "added":
                deadline = time.monotonic() + 5.0
                while not marks and time.monotonic() < deadline:  # the callback may go on
                    time.sleep(0.001)
                adds.append(marks[0])
        out = msg
        proc.join(30.0)
    rows = [
        {
            "callback": m["callback"] - t0,
            "flush": m["flush"] - t0,
            "encoded": encoded - t0,
            "on_socket": (on_socket or float("nan")) - t0,
            "arrived": arrived - t0,
            "shown": shown - t0,
            "callback_end": m["callback_end"] - t0,
        }
        for (t0, encoded, on_socket, arrived, shown), m in zip(out, adds, strict=True)
    ]
    medians = {s: 1e3 * statistics.median(r[s] for r in rows) for s in STAGES}
    res = {"ms_since_click_median": medians, "reps": reps, **cfg}
    if json:
        print(json_lib.dumps(res | {"provenance": provenance()}, indent=2))
        return
    print(f"one add, {reps} reps, {cfg} (median ms since the click)")
    for s in STAGES:
        print(f"  {s:13s} {medians[s]:6.2f}")


if __name__ == "__main__":
    tyro.cli(main)
