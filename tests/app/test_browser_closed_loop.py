"""The Closed loop panel in headless Chromium (Debian's /usr/bin/chromium through Playwright): a
click on "Run closed loop" shows the results of ours and B1 on the page, the figures held in
the tab's state; screenshot 08 in results/app/."""

from __future__ import annotations

import re
import time
from pathlib import Path
from typing import Any

import pytest

from ambit_lab.viz.browser import CHROMIUM, CHROMIUM_ARGS, screenshot, wait_for_text_js

SHOTS = Path(__file__).resolve().parents[2] / "results" / "app"
EPISODE = 18  # traversal, T = 4.1 s (the browser tests' episode)


@pytest.mark.slow
@pytest.mark.skipif(
    not CHROMIUM.exists(), reason="needs Debian's chromium: apt-get install chromium"
)
def test_closed_loop_in_chromium(workbench: Any) -> None:
    """Choose an episode, click "Run closed loop": the page shows "closed loop 1: done" and a
    row per tolerance with ours' and B1's success, the same as the tab's state; the time
    cursor then plays both (screenshot 08 at mid-task)."""
    playwright = pytest.importorskip("playwright.sync_api", reason="pip install playwright")
    SHOTS.mkdir(parents=True, exist_ok=True)
    url = f"http://127.0.0.1:{workbench.server.get_port()}"
    with playwright.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=list(CHROMIUM_ARGS))
        try:
            page = browser.new_page(viewport={"width": 1200, "height": 760})
            before = set(workbench.sessions)
            page.goto(url)
            page.wait_for_function(wait_for_text_js("no constraints: survive:"), timeout=60_000)
            (key,) = set(workbench.sessions) - before
            tab = workbench.sessions[key]
            page.get_by_role("combobox", name="episode", exact=True).click()
            page.get_by_role("option", name=workbench.data.episode_label(EPISODE)).click()
            page.wait_for_function(wait_for_text_js(f"main-s0-{EPISODE:06d}"), timeout=30_000)

            page.get_by_role("button", name="Run closed loop").click()
            page.wait_for_function(wait_for_text_js("closed loop 1: done"), timeout=120_000)
            cl = tab.state.closed_loop
            assert cl.done and cl.ours is not None and cl.b1 is not None
            text = page.inner_text("body")
            for tol in ("mild", "strict"):
                m = re.search(rf"success {tol}\s+(yes|no)\s+(yes|no)", text)
                assert m is not None, text[-800:]
                assert m.groups() == tuple(
                    "yes" if o.success[tol] else "no" for o in (cl.ours, cl.b1)
                )
            assert re.search(r"switches\s+(\d+)\s+-", text).group(1) == str(cl.ours.switches)  # type: ignore[union-attr]
            assert tab.state.execution is cl.ours.execution  # the main robot plays ours

            # both robots at mid-task on the one clock: ours (main), B1 (orange ghost)
            tab.seek(0.5 * tab.state.duration_s)
            assert tab.wait_idle(60.0)
            assert tab.closed_loop.playing and tab.closed_loop.ghost.shown
            page.get_by_text("closed loop 1: done").scroll_into_view_if_needed()
            time.sleep(1.5)
            screenshot(page, SHOTS / "08_closed_loop.png")
        finally:
            browser.close()
