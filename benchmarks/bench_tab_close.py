"""What a tab's close costs the tabs still open: the server's interpreter held by the collection
that frees the closed tab (``ambit_lab.viz.workbench.heap.ClosedTabs``).

Six headless tabs (each on its own demo episode) open on the workbench; they close one by one,
``pause_s`` apart, while a thread of the server's process sleeps 1 ms over and over: its worst
lateness after each close is how long every open tab's answers were held. Both policies in the
same run, one server each: the closed tabs collected once none is open or
``gc_closed_tabs_most`` wait (the default), and collected at every close
(``gc_closed_tabs_most=1``, as before).

Run: ``.venv/bin/python benchmarks/bench_tab_close.py [--pause-s 2.5] [--json] [--out PATH]``
(``--out``: also written there, with provenance; ``results/app/bench_tab_close.json``).
"""

from __future__ import annotations

import json as json_lib
import threading
import time
from pathlib import Path
from typing import Any

import tyro
from bench_app_browser import median, serve_workbench

from ambit_lab.provenance import provenance, write_json_with_provenance
from ambit_lab.viz.wire_client import WireClient
from ambit_lab.viz.workbench.heap import CLOSED_TABS_MOST

EPISODES = (18, 7, 11, 16, 19, 18)  # one demo episode per tab


class Heartbeat:
    """A thread that sleeps 1 ms over and over; :meth:`worst` is its worst lateness [ms] since
    the last call."""

    def __init__(self) -> None:
        self._late: list[float] = [0.0]
        self._stop = threading.Event()
        threading.Thread(target=self._loop, daemon=True).start()

    def _loop(self) -> None:
        while not self._stop.is_set():
            t0 = time.perf_counter()
            time.sleep(0.001)
            self._late.append(time.perf_counter() - t0 - 0.001)

    def worst(self) -> float:
        late, self._late = self._late, [0.0]
        return 1e3 * max(late)

    def stop(self) -> None:
        self._stop.set()


def open_tabs(wb: Any) -> tuple[list[WireClient], list[Any]]:
    """Six wire users on the workbench ``wb``, each tab on its episode (:data:`EPISODES`) and
    drawn: the users and their tabs."""
    users, tabs = [], []
    for _ in EPISODES:
        before = set(wb.sessions)
        users.append(WireClient(wb.server.get_port()))
        tabs.append(wb.new_session(before))
    for tab, ep in zip(tabs, EPISODES, strict=True):
        tab.load_episode(ep)
    for tab in tabs:
        tab.wait_idle(60.0)
    return users, tabs


def closes(most: int, pause_s: float) -> list[dict[str, Any]]:
    """Open six tabs, then close them one by one; per close: tabs still open, the closed tabs
    waiting, and the heartbeat's worst lateness [ms]."""
    rows = []
    with serve_workbench(gc_closed_tabs_most=most) as wb:
        users, tabs = open_tabs(wb)
        del tabs  # (a closed tab's objects are what the collection frees)
        beat = Heartbeat()
        time.sleep(pause_s)
        beat.worst()
        for u in users:
            u.close()
            time.sleep(pause_s)
            rows.append(
                {
                    "open": len(wb.sessions),
                    "waiting": wb.closed.waiting,
                    "held_ms": beat.worst(),
                }
            )
        beat.stop()
    return rows


def main(pause_s: float = 2.5, json: bool = False, out: Path | None = None) -> None:
    """Print each policy's closes, and the median hold of the closes that left tabs open."""
    res: dict[str, Any] = {}
    for name, most in (("at_every_close", 1), ("when_none_open", CLOSED_TABS_MOST)):
        rows = closes(most, pause_s)
        with_open = [r["held_ms"] for r in rows if r["open"]]
        res[name] = {
            "gc_closed_tabs_most": most,
            "closes": rows,
            "held_ms_median_with_tabs_open": median(with_open),
            "held_ms_max_with_tabs_open": max(with_open),
        }
    floor = res["when_none_open"]["held_ms_median_with_tabs_open"]
    res["ratio_median"] = res["at_every_close"]["held_ms_median_with_tabs_open"] / floor
    res["pause_s"] = pause_s
    if out is not None:
        write_json_with_provenance(out, res)
    if json:
        print(json_lib.dumps(res | {"provenance": provenance()}, indent=1))
        return
    for name in ("at_every_close", "when_none_open"):
        r = res[name]
        held = ", ".join(f"{c['held_ms']:.1f}" for c in r["closes"])
        print(f"{name:15s} (most {r['gc_closed_tabs_most']}): held [ms] per close {held}")
    print(f"median hold with tabs open: x{res['ratio_median']:.0f} at every close")


if __name__ == "__main__":
    tyro.cli(main)
