"""The sampled curves reach the screen in the frame that says they are drawn (headless Chromium,
its compositor frames recorded by a CDP screencast). This is what lets
``benchmarks/bench_app_browser.py`` time "Sample" to the frame its text lands in: with the draw
made ahead, the click only swaps the visibility of two buffers, which viser applies inside the
frame that drains the batch, the text with it; curves sent as new geometry (the draw made on
the click) show a frame later than the text, so that path is timed to the frame after."""

from __future__ import annotations

import base64
import io
import time
from typing import Any

import numpy as np
import pytest
import viser

from ambit_lab.cli.app import DEFAULT_DATA, load_workbench_module
from ambit_lab.model import Robot
from ambit_lab.viz.browser import CHROMIUM, CHROMIUM_ARGS, center, new_page, settle

VIEWPORT = {"width": 1200, "height": 760}
VIEW_W = 780  # the 3-D view left of the GUI panel [px]


def _grey(png_b64: str) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(base64.b64decode(png_b64))).convert("L"), float)


@pytest.mark.slow
@pytest.mark.skipif(
    not CHROMIUM.exists(), reason="needs Debian's chromium: apt-get install chromium"
)
def test_curves_drawn_ahead_show_in_the_frame_that_says_drawn(r1: Robot) -> None:
    """For two seeds: the seed's draw is made ahead; after the click on "Sample", no screencast
    frame shows "drawn: 16 samples (run n)" while the 3-D view still lacks the new curves
    (the view's change from the frame before the click to the last one is the curves: the
    selection, which restyles them, is held back past the recording)."""
    playwright = pytest.importorskip("playwright.sync_api", reason="pip install playwright")
    app = load_workbench_module()
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    wb = app.setup(server, r1, DEFAULT_DATA, app.WorkbenchCfg(select_after_draw_s=6.0))
    try:
        with playwright.sync_playwright() as p:
            browser = p.chromium.launch(executable_path=str(CHROMIUM), args=list(CHROMIUM_ARGS))
            try:
                page = new_page(browser, VIEWPORT)
                before = set(wb.sessions)
                # fixedDpr: viser's adaptive resolution would change the whole view's pixels
                page.goto(f"http://127.0.0.1:{server.get_port()}/?fixedDpr=1")
                page.get_by_text("no constraints: survive:").wait_for(timeout=120_000)
                (key,) = set(wb.sessions) - before
                tab = wb.sessions[key]
                cdp = page.context.new_cdp_session(page)
                frames: list[tuple[float, str]] = []

                def on_frame(ev: dict[str, Any]) -> None:
                    frames.append((ev["metadata"]["timestamp"], ev["data"]))
                    cdp.send("Page.screencastFrameAck", {"sessionId": ev["sessionId"]})

                cdp.on("Page.screencastFrame", on_frame)
                xy = center(page.get_by_role("button", name="Sample"))
                for run, seed in enumerate((10, 11), start=1):
                    tab.gui.sample_seed.value = seed  # the draw for this seed is made ahead
                    assert tab.wait_idle(60.0)
                    page.wait_for_timeout(1000)
                    settle(page)
                    frames.clear()
                    cdp.send("Page.startScreencast", {"format": "png", "everyNthFrame": 1})
                    page.wait_for_timeout(500)
                    t_click = time.time()
                    page.mouse.click(*xy)
                    text = f"drawn: 16 samples (run {run})"
                    page.get_by_text(text).wait_for(timeout=60_000)
                    page.wait_for_timeout(2000)
                    cdp.send("Page.stopScreencast")
                    assert tab.scene.samples.shows == {"prepared": run, "drawn": 0}
                    box = page.get_by_text(text).bounding_box()
                    assert box is not None
                    shots = [(t, _grey(d)) for t, d in frames]
                    base = [g for t, g in shots if t < t_click][-1]
                    final = shots[-1][1]
                    x0, y0 = int(box["x"]), int(box["y"])
                    x1, y1 = int(box["x"] + box["width"]), int(box["y"] + box["height"])
                    curves = np.abs(final - base)[:, :VIEW_W].mean()
                    assert curves > 0.005, "the new seed's curves did not change the view"
                    seen = []
                    for t, g in shots:
                        if t < t_click:
                            continue
                        text_shown = np.abs(g - final)[y0:y1, x0:x1].mean() < 0.5
                        view_final = np.abs(g - final)[:, :VIEW_W].mean() < 0.1 * curves
                        seen.append((round(1e3 * (t - t_click)), text_shown, view_final))
                    assert any(s for _, s, _ in seen), seen
                    assert not [f for f in seen if f[1] and not f[2]], seen
            finally:
                browser.close()
    finally:
        wb.close()
        server.stop()
