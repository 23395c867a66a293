"""The strategy-coordinate panel and the hardware-log viewer in headless Chromium (Debian's
/usr/bin/chromium through Playwright): the coordinate plot renders every candidate's lines and
its time cursor follows a seek (timed as the page shows it); the simulated E5 log opens from
the page and plays. Screenshots 11 (coordinates) and 12 (hardware log) go to results/app/."""

from __future__ import annotations

import statistics
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ambit_lab.hardware import load_command_file, simulate_supported, write_log
from ambit_lab.model import Robot
from ambit_lab.planner.fan import tolerance_index
from ambit_lab.provenance import REPO
from ambit_lab.viz.browser import CHROMIUM, CHROMIUM_ARGS, screenshot, wait_for_text_js

SHOTS = REPO / "results" / "app"
COMMAND = REPO / "results" / "e5" / "commands" / "ep5_b1.json"

#: The coordinate plot's graph div (the one with the most traces, dozens), as a JS expression.
COORDS_DIV_JS = (
    "Array.from(document.querySelectorAll('.js-plotly-plot'))"
    ".find(e => e.data && e.data.length > 20)"
)
#: Its trace count and the SVG paths of its shapes (the cursors are drawn there).
COORDS_JS = (
    "() => { const g = "
    + COORDS_DIV_JS
    + """;
  if (!g) return null;
  return {n: g.data.length,
          d: Array.from(g.querySelectorAll('.shapelayer path')).map(p => p.getAttribute('d'))};
}"""
)


#: The hardware log's graph div (its traces are named).
HW_PLOT_JS = (
    "Array.from(document.querySelectorAll('.js-plotly-plot'))"
    ".find(e => e.data && e.data.some(t => t.name === 'pelvis measured'))"
)


def _until(page: Any, js: str, changed: Any, timeout_s: float = 10.0) -> float:
    """Poll ``js`` until its value differs from ``changed``; the seconds it took."""
    t0 = time.perf_counter()
    while page.evaluate(js) == changed:
        if time.perf_counter() - t0 > timeout_s:
            raise AssertionError(f"the page did not change within {timeout_s} s")
        time.sleep(0.01)
    return time.perf_counter() - t0


def _scroll_to(page: Any, text: str) -> None:
    """Scroll the GUI panel to the element showing ``text`` (Playwright's own scrolling waits
    for the element to stand still, which a re-laid-out plot above it may never do)."""
    page.get_by_text(text, exact=True).evaluate("e => e.scrollIntoView({block: 'center'})")


@pytest.mark.slow
@pytest.mark.skipif(
    not CHROMIUM.exists(), reason="needs Debian's chromium: apt-get install chromium"
)
def test_coordinates_and_hardware_log_in_chromium(
    workbench: Any, r1: Robot, tmp_path: Path
) -> None:
    """The coordinate plot renders the traces the server sent and its cursor moves on a seek
    (median latency printed); the E5 ep 5 b1 log simulated here opens from the page's "Open log",
    replays on Play (until Pause), and the page shows its analysis. The panel's picker, used in
    the page, selects its candidate."""
    playwright = pytest.importorskip("playwright.sync_api", reason="pip install playwright")
    log = write_log(simulate_supported(r1, load_command_file(COMMAND)), tmp_path / "ep5_b1.parquet")
    SHOTS.mkdir(parents=True, exist_ok=True)
    url = f"http://127.0.0.1:{workbench.server.get_port()}"
    with playwright.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=list(CHROMIUM_ARGS))
        try:
            page = browser.new_page(viewport={"width": 1200, "height": 760})
            page.set_default_timeout(120_000)  # a busy machine stalls software WebGL for seconds
            before = set(workbench.sessions)
            page.goto(url)
            page.wait_for_function(wait_for_text_js("survive:"), timeout=60_000)
            (key,) = set(workbench.sessions) - before
            tab = workbench.sessions[key]
            tab.load_episode(18)
            page.get_by_role("button", name="Add keep-out box").click()
            page.wait_for_function(wait_for_text_js("struck out"), timeout=30_000)
            assert tab.wait_idle(60.0)
            K = len(tab.fan)
            n_traces = len(tab.coords.plot.figure["data"])
            _scroll_to(page, "select candidate")
            page.wait_for_function(f"() => ({COORDS_JS})()?.n === {n_traces}", timeout=30_000)

            # the cursor as the page draws it, after a seek (server: seek -> plot worker)
            js = f"({COORDS_JS})()"
            latencies = []
            for t in (0.5, 1.0, 1.5, 2.0, 2.5):
                shown = page.evaluate(js)
                tab.seek(t)
                latencies.append(_until(page, js, shown))
            stats = tab.coords.plot.stats
            print(
                f"coordinate plot ({8 * K} lines in {n_traces} traces, {stats.message_bytes} B per "
                "message): cursor "
                f"shown {1e3 * statistics.median(latencies):.0f} ms after a seek (median of 5, "
                f"max {1e3 * max(latencies):.0f}); server side {stats.cursor_ms:.2f} ms per move, "
                f"{stats.figure_ms:.1f} ms per full figure"
            )
            assert len(page.evaluate(js)["d"]) >= 8
            # the page's CSS (gui.PAGE_CSS) reached the plot, which kept its size
            contain, height = page.evaluate(
                f"() => {{ const g = {COORDS_DIV_JS};"
                " return [getComputedStyle(g).contain, g.getBoundingClientRect().height]; }"
            )
            assert "paint" in contain and height > 200, (contain, height)

            # the panel's picker selects, as a click on a line would (viser sends no plot clicks)
            ok = np.flatnonzero(
                tab.fan.valid[:, tolerance_index(tab.state.tolerance)] & tab.state.mask
            )
            k = int(ok[len(ok) // 2])
            page.get_by_role("combobox", name="select candidate").click()
            page.get_by_role("option", name=tab.fan.label(k), exact=True).click()
            page.wait_for_function(wait_for_text_js(f"candidate {k:02d} (dataset)"))
            assert tab.state.selected == k and tab.wait_idle(60.0)
            page.mouse.move(5, 740)  # off the plot: no hover toolbar in the picture
            time.sleep(1.5)
            screenshot(page, SHOTS / "11_coordinates.png")

            # the hardware log: paths in the fields, "Open log" clicked in the page
            page.get_by_role("button", name="Clear constraints").click()
            page.get_by_text("Hardware log", exact=True).click()  # unfold the folder
            tab.hwlog.log_txt.value = str(log)
            tab.hwlog.cmd_txt.value = str(COMMAND)
            page.get_by_role("button", name="Open log").click()
            page.wait_for_function(wait_for_text_js("SIMULATED log"), timeout=60_000)
            assert tab.wait_idle(60.0)
            assert tab.state.hwlog.active
            page.get_by_role("button", name="Play").click()
            time.sleep(1.5)
            page.get_by_role("button", name="Pause").click()
            assert tab.state.playback_t_s > 0.5 and tab.state.hwlog.active
            tab.seek(3.2)  # mid-motion (the trajectory phase) for the picture
            page.evaluate(HW_PLOT_JS + ".scrollIntoView({block: 'end'})")
            assert tab.wait_idle(60.0)
            page.mouse.move(5, 740)
            time.sleep(1.5)
            screenshot(page, SHOTS / "12_hardware_log.png")
        finally:
            browser.close()
