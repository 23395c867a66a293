"""What an idle workbench costs its machine: six tabs open on their demo episodes, nobody
editing, nothing playing; the server process's wake-ups (context switches, every thread) and
CPU time per second, against a bare viser server with six clients and one markdown each (the
floor: what viser itself costs idle), measured in the same run.

The users are :class:`~ambit_lab.viz.wire_client.WireClient` tabs in the same process (their
threads sleep on their sockets while nothing is sent, so they add nothing to either side).
Every thread that wakes on a timer costs a core and the interpreter at a moment no answer
chose: a paused tab's playback clock polled 20 times a second until it slept instead
(results/app/README.md, session 23).

Run: ``.venv/bin/python benchmarks/bench_app_idle.py [--windows 3] [--window-s 10] [--json]
[--out PATH]`` (``--out``: also written there, with provenance).
"""

from __future__ import annotations

import contextlib
import json as json_lib
import os
import sys
import threading
import time
from pathlib import Path
from typing import Any

import tyro
import viser
from bench_app_browser import median, serve_workbench
from bench_tab_close import EPISODES, open_tabs

from ambit_lab.provenance import provenance, write_json_with_provenance
from ambit_lab.viz.wire_client import WireClient

SETTLE_S = 5.0  # after the tabs are drawn, before the first window [s]


def _switches() -> int:
    """Context switches of every thread of this process so far (voluntary and not)."""
    n = 0
    for tid in os.listdir("/proc/self/task"):
        with contextlib.suppress(OSError), open(f"/proc/self/task/{tid}/status") as f:
            n += sum(int(ln.split()[1]) for ln in f if ln.startswith(("voluntary_", "nonvol")))
    return n


def _cpu_s() -> float:
    t = os.times()
    return t.user + t.system


def measure(windows: int, window_s: float) -> dict[str, Any]:
    """``windows`` windows of ``window_s`` [s]: wake-ups per second and CPU [ms/s] of each."""
    rows = []
    time.sleep(SETTLE_S)
    for _ in range(windows):
        n0, c0, t0 = _switches(), _cpu_s(), time.perf_counter()
        time.sleep(window_s)
        dt = time.perf_counter() - t0
        rows.append(
            {"switches_per_s": (_switches() - n0) / dt, "cpu_ms_per_s": 1e3 * (_cpu_s() - c0) / dt}
        )
    return {
        "windows": rows,
        "threads": threading.active_count(),
        "switches_per_s_median": median([r["switches_per_s"] for r in rows]),
        "cpu_ms_per_s_median": median([r["cpu_ms_per_s"] for r in rows]),
    }


def _closed(users: list[WireClient]) -> None:
    for u in users:
        u.close()


def bare(windows: int, window_s: float) -> dict[str, Any]:
    """The floor: a viser server whose six clients each get one markdown."""
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)

    @server.on_client_connect
    def _(client: viser.ClientHandle) -> None:
        client.gui.add_markdown("survive: 0")

    users: list[WireClient] = []
    try:
        while len(users) < len(EPISODES):
            users.append(WireClient(server.get_port()))
            users[-1].wait_for_text("survive: 0")
        return measure(windows, window_s)
    finally:
        _closed(users)
        server.stop()


def workbench(windows: int, window_s: float) -> dict[str, Any]:
    """The workbench (R1, shipped demo data), six tabs on their episodes, idle."""
    with serve_workbench() as wb:
        users, _ = open_tabs(wb)
        try:
            return measure(windows, window_s)
        finally:
            _closed(users)


def main(
    windows: int = 3, window_s: float = 10.0, json: bool = False, out: Path | None = None
) -> None:
    """Print both servers' idle cost and the workbench's against the floor."""
    with contextlib.redirect_stdout(sys.stderr):  # (viser's banner: stdout is the report's)
        res: dict[str, Any] = {"bare_viser": bare(windows, window_s)}
        res["workbench"] = workbench(windows, window_s)
    floor, wb = res["bare_viser"], res["workbench"]
    res["switches_per_s_over_floor"] = wb["switches_per_s_median"] - floor["switches_per_s_median"]
    res["cpu_ms_per_s_over_floor"] = wb["cpu_ms_per_s_median"] - floor["cpu_ms_per_s_median"]
    res |= {"windows": windows, "window_s": window_s}
    if out is not None:
        write_json_with_provenance(out, res)
    if json:
        print(json_lib.dumps(res | {"provenance": provenance()}, indent=1))
        return
    for name in ("bare_viser", "workbench"):
        r = res[name]
        print(
            f"{name:10s}: {r['switches_per_s_median']:6.1f} wake-ups/s, "
            f"{r['cpu_ms_per_s_median']:5.1f} ms CPU/s, {r['threads']} threads"
        )
    print(
        f"workbench over the floor: {res['switches_per_s_over_floor']:+.1f} wake-ups/s, "
        f"{res['cpu_ms_per_s_over_floor']:+.1f} ms CPU/s"
    )


if __name__ == "__main__":
    tyro.cli(main)
