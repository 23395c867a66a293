"""The workbench in headless Chromium (Debian's /usr/bin/chromium through Playwright): the page
loads and the robot renders; choosing an episode shows its counts; a keep-out box added in the
GUI drops the surviving count to what the library computes; Play advances the time; a second
tab keeps its own state. Screenshots go to results/app/."""

from __future__ import annotations

import io
import re
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ambit_lab.planner import ConstraintSet
from ambit_lab.planner.fan import default_keep_out_box, tolerance_index
from ambit_lab.viz.browser import CHROMIUM, CHROMIUM_ARGS, SOFTWARE_WEBGL_NOTICE, screenshot

SHOTS = Path(__file__).resolve().parents[2] / "results" / "app"
ARGS = list(CHROMIUM_ARGS)
EPISODE = 18  # traversal: 35 of 41 candidates valid at mild


def _scene_pixel_std(png: bytes) -> float:
    """Grey-level standard deviation of the 3D view (the left 60% of the page, clear of the
    GUI panel): about 0 for a blank canvas."""
    from PIL import Image

    grey = np.asarray(Image.open(io.BytesIO(png)).convert("L"), dtype=float)
    return float(grey[:, : int(0.6 * grey.shape[1])].std())


def _wait_text(page: Any, pattern: str, timeout_s: float = 30.0) -> re.Match[str]:
    """Wait until the page's text matches ``pattern``; the match."""
    deadline = time.monotonic() + timeout_s
    while True:
        m = re.search(pattern, page.inner_text("body"))
        if m is not None:
            return m
        if time.monotonic() > deadline:
            raise AssertionError(f"no {pattern!r} on the page")
        time.sleep(0.1)


def _time_shown(page: Any) -> float:
    """The playback time [s] in the read-only time display ``t = 1.23 s / 4.00 s`` (found by its
    value: viser gives a text input an id its label does not point to)."""
    values = page.eval_on_selector_all("input[disabled]", "els => els.map(e => e.value)")
    shown = [m for v in values if (m := re.match(r"t = (\d+\.\d+) s / ", v))]
    assert len(shown) == 1, values
    return float(shown[0].group(1))


@pytest.mark.slow
@pytest.mark.skipif(
    not CHROMIUM.exists(), reason="needs Debian's chromium: apt-get install chromium"
)
def test_workbench_in_chromium(workbench: Any, tmp_path: Path) -> None:
    """Load, render, choose an episode, add a keep-out box, play; a second tab is independent."""
    playwright = pytest.importorskip("playwright.sync_api", reason="pip install playwright")
    SHOTS.mkdir(parents=True, exist_ok=True)
    url = f"http://127.0.0.1:{workbench.server.get_port()}"
    with playwright.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        try:
            ctx = browser.new_context(viewport={"width": 1200, "height": 760})
            page = ctx.new_page()
            page.goto(url)
            page.wait_for_selector("canvas", timeout=60_000)
            _wait_text(page, r"survive: \d+", 60.0)
            time.sleep(2.0)  # meshes uploaded and drawn
            png = screenshot(page, SHOTS / "01_loaded.png")
            assert _scene_pixel_std(png) > 5.0, "blank 3D view"
            assert SOFTWARE_WEBGL_NOTICE not in page.inner_text("body"), (
                "the notice covers the view"
            )

            # choose an episode in the dropdown
            session = next(iter(workbench.sessions.values()))
            label = workbench.data.episode_label(EPISODE)
            page.get_by_role("combobox", name="episode", exact=True).click()
            page.get_by_role("option", name=label).click()
            _wait_text(page, rf"main-s0-{EPISODE:06d}")
            fan = workbench.data.fan(EPISODE)
            n_valid = int(fan.valid[:, tolerance_index("mild")].sum())
            _wait_text(page, rf"\b{n_valid} valid / {len(fan)}\b")  # (with the task: test_wire_tab)
            assert int(_wait_text(page, r"survive: (\d+)").group(1)) == n_valid
            screenshot(page, SHOTS / "02_episode.png")

            # a keep-out box across part of the fan: the count the library computes
            box = default_keep_out_box(fan, "mild")
            keep = ConstraintSet((box,)).filter(fan.strategies)
            expected = int((fan.valid[:, tolerance_index("mild")] & keep).sum())
            assert 0 < expected < n_valid
            page.get_by_role("button", name="Add keep-out box").click()
            _wait_text(page, rf"survive: {expected} valid")
            time.sleep(1.0)
            screenshot(page, SHOTS / "03_keep_out_box.png")

            # play: the time display advances
            t0 = _time_shown(page)
            page.get_by_role("button", name="Play").click()
            time.sleep(1.5)
            t1 = _time_shown(page)
            assert t1 > t0 + 0.3, (t0, t1)
            screenshot(page, SHOTS / "04_playing.png")

            # a second tab: its own episode, no constraints; the first tab is unchanged
            other = ctx.new_page()
            other.goto(url)
            _wait_text(other, r"no constraints: survive: \d+", 60.0)
            assert int(_wait_text(page, r"survive: (\d+) valid").group(1)) == expected
            assert len(workbench.sessions) >= 2
            assert session.state.episode_index == EPISODE and len(session.state.constraints) == 1
            assert session.state.counts.surviving == expected
        finally:
            browser.close()


@pytest.mark.slow
@pytest.mark.skipif(
    not CHROMIUM.exists(), reason="needs Debian's chromium: apt-get install chromium"
)
def test_samples_in_chromium(workbench: Any) -> None:
    """Sample 16 in the page: the page shows 16 drawn, the count the library draws; a keep-out
    box added in the page leaves the number of samples that ConstraintSet.filter keeps, shown
    on the page and held in the tab's state. Screenshots 05-07 (07: magnified 4 times)."""
    playwright = pytest.importorskip("playwright.sync_api", reason="pip install playwright")
    SHOTS.mkdir(parents=True, exist_ok=True)
    url = f"http://127.0.0.1:{workbench.server.get_port()}"
    with playwright.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        try:
            page = browser.new_page(viewport={"width": 1200, "height": 760})
            before = set(workbench.sessions)
            page.goto(url)
            _wait_text(page, r"no constraints: survive: \d+", 60.0)
            (key,) = set(workbench.sessions) - before
            tab = workbench.sessions[key]
            page.get_by_role("button", name="Sample").click()
            _wait_text(page, r"drawn: 16 samples \(run 1\)", 60.0)
            assert tab.wait_idle(60.0)
            sp = tab.state.sample
            lib = tab.sampling.selector(sp.ckpt, 16).candidates(
                tab.state.task, 0.0, tab.data.q_home, None, sp.seed
            )
            assert sp.n_drawn == len(lib) == 16
            np.testing.assert_allclose(sp.result.candidates.z_dev, lib.z_dev)
            _wait_text(page, r"16 pass the filters")
            page.get_by_text("pass the filters").scroll_into_view_if_needed()
            time.sleep(1.0)
            screenshot(page, SHOTS / "05_samples.png")

            box = default_keep_out_box(tab.state.fan, tab.state.tolerance)
            expected = int(ConstraintSet((box,)).filter(lib.strategies).sum())
            assert 0 < expected < 16
            page.get_by_role("button", name="Add keep-out box").click()
            _wait_text(page, rf"\b{expected} pass the filters \(1 constraint")
            assert tab.state.sample.n_feasible == expected
            assert tab.wait_idle(60.0)
            assert tab.state.sample.result.selection.counts["survivors"] == expected
            _wait_text(page, r"chosen: (#\d+|none)")
            page.get_by_text("pass the filters").scroll_into_view_if_needed()
            time.sleep(1.0)
            screenshot(page, SHOTS / "06_samples_keep_out_box.png")

            # the curves and the box magnified 4 times about the pelvis, with a scale bar
            tab.set_magnification(4.0)
            assert tab.wait_idle(60.0)
            assert tab.scene.scale_bar_length_m == pytest.approx(0.04)
            time.sleep(1.5)
            screenshot(page, SHOTS / "07_magnified.png")
        finally:
            browser.close()
