"""The cost of the workbench's time cursor as the page pays it: headless Chromium (Debian's,
through Playwright) on the workbench (R1, shipped demo data, episode 18, 41 candidates, a
keep-out box), the strategy-coordinate plot's cursor moved from Python and the page polled
until its SVG shows the move.

In one run, each timed ``reps`` times (median reported), for the coordinate figure drawn
merged (one trace per style and subplot, what the workbench sends) and per candidate (one
trace per line, 328 traces):

- ``cursor_ms``: a cursor move (re-sent layout) until the page draws it;
- ``react_ms``: the page's own ``Plotly.react`` of that message (timed in the page);
- ``floor_ms``: a markdown update until the page shows it (the floor of any GUI message);
- the server side of a move [ms] and its message size [bytes].

A cursor moving at 4 Hz costs the page about ``4 x react_ms`` of main-thread time per second.
Run: ``.venv/bin/python benchmarks/bench_plot_cursor.py [--json] [--reps 7]``.
"""

from __future__ import annotations

import json as json_lib
import statistics
import time
from dataclasses import dataclass
from typing import Any

import tyro
import viser

from ambit_lab.cli.app import DEFAULT_DATA, load_workbench_module
from ambit_lab.model import load_robot
from ambit_lab.viz.browser import CHROMIUM, CHROMIUM_ARGS, wait_for_text_js
from ambit_lab.viz.coords_figure import coordinate_figure

FIND = (
    "Array.from(document.querySelectorAll('.js-plotly-plot'))"
    ".find(e => e.data && e.data.length > 20)"
)
SHAPES_JS = (
    f"() => Array.from(({FIND}).querySelectorAll('.shapelayer path'))"
    ".map(p => p.getAttribute('d')).join()"
)
REACT_JS = f"""(msg) => {{
  const g = {FIND};
  const d = JSON.parse(msg);
  const t0 = performance.now();
  Plotly.react(g, d.data, {{...d.layout, uirevision: 'true', width: g._fullLayout.width,
                            height: g._fullLayout.height}}, d.config);
  return performance.now() - t0;
}}"""


@dataclass(frozen=True)
class Args:
    reps: int = 7
    json: bool = False


def _until_changed(page: Any, js: str, before: str, timeout_s: float = 30.0) -> float:
    t0 = time.perf_counter()
    while page.evaluate(js) == before:
        if time.perf_counter() - t0 > timeout_s:
            raise RuntimeError("the page did not change")
        time.sleep(0.005)
    return 1e3 * (time.perf_counter() - t0)


def main(args: Args) -> None:
    from playwright.sync_api import sync_playwright

    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    wb = load_workbench_module().setup(server, load_robot("r1"), DEFAULT_DATA)
    out: dict[str, Any] = {}
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=str(CHROMIUM), args=list(CHROMIUM_ARGS))
            page = browser.new_page(viewport={"width": 1200, "height": 760})
            page.goto(f"http://127.0.0.1:{server.get_port()}")
            page.wait_for_function(wait_for_text_js("survive:"), timeout=120_000)
            tab = next(iter(wb.sessions.values()))
            tab.load_episode(18)
            tab.add_constraint(tab.default_box())
            assert tab.wait_idle(60.0)
            page.set_default_timeout(120_000)
            page.get_by_text("select candidate").evaluate("e => e.scrollIntoView()")
            plot = tab.coords.plot
            merged = plot.figure
            tab.coords.refresh = lambda st: None  # the figures below stay
            floor = tab.gui.state_md
            for name, per_candidate in (("merged", False), ("per_candidate", True)):
                fig = merged
                if per_candidate:
                    assert tab.coords.last_lines is not None
                    oracle, samples = tab.coords.last_lines
                    fig = coordinate_figure(
                        oracle, samples, tab.coords.names, "bench", per_candidate=True
                    )
                plot.show(fig)
                assert tab.wait_idle(60.0)
                page.wait_for_function(f"() => ({FIND})?.data.length === {len(fig['data'])}")
                page.wait_for_timeout(1500)
                cursor, react, md = [], [], []
                for i in range(args.reps):
                    before = page.evaluate(SHAPES_JS)
                    plot.set_cursor(0.3 + 0.4 * i)
                    tab.api.flush()
                    cursor.append(_until_changed(page, SHAPES_JS, before))
                    react.append(page.evaluate(REACT_JS, plot.handle._plotly_json_str))
                    t0 = time.perf_counter()
                    floor.content = f"floor {name} {i}"
                    tab.api.flush()
                    page.wait_for_function(wait_for_text_js(f"floor {name} {i}"), polling=5)
                    md.append(1e3 * (time.perf_counter() - t0))
                out[name] = {
                    "traces": len(fig["data"]),
                    "message_bytes": plot.stats.message_bytes,
                    "server_cursor_ms": plot.stats.cursor_ms,
                    "cursor_ms_median": statistics.median(cursor),
                    "react_ms_median": statistics.median(react),
                    "floor_ms_median": statistics.median(md),
                }
            browser.close()
    finally:
        server.stop()
    if args.json:
        print(json_lib.dumps(out, indent=2))
    else:
        for name, r in out.items():
            print(
                f"{name:14s} {r['traces']:4d} traces, {r['message_bytes']:7d} B: cursor shown "
                f"{r['cursor_ms_median']:.0f} ms (Plotly.react {r['react_ms_median']:.0f} ms; "
                f"markdown floor {r['floor_ms_median']:.0f} ms; "
                f"server {r['server_cursor_ms']:.2f} ms)"
            )


if __name__ == "__main__":
    main(tyro.cli(Args))
