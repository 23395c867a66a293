"""Shift presets and task authoring in headless Chromium (Debian's /usr/bin/chromium through
Playwright): E3's keep-out preset applied in the page leaves the library's survivors; a
waypoint's gizmo dragged with the mouse and its time typed in its slider's field edit the task,
and the page shows its frozen-body t_sat; "Save task" writes it. Screenshots 09 and 10 go to
results/app/."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import viser.transforms as tf

from ambit_lab.control.track import frozen_body_t_sat_s
from ambit_lab.experiments.e3 import SHIFT_LABELS, e3_shifts
from ambit_lab.model import Robot
from ambit_lab.provenance import REPO
from ambit_lab.tasks import load_task_file, task_to_dict
from ambit_lab.viz.browser import CHROMIUM, CHROMIUM_ARGS, screenshot, wait_for_text_js
from ambit_lab.viz.workbench.author_panel import GIZMO_SCALE
from ambit_lab.viz.workbench.tab import survivors

SHOTS = REPO / "results" / "app"
VIEW = (1200, 760)  # the page's viewport [px]


def pixel_of(camera: Any, p_world: np.ndarray, view: tuple[int, int]) -> tuple[float, float]:
    """Page pixel (x, y) of a world point (3,) [m] in a tab's view: viser's camera pose is in
    OpenCV convention (+z forward, +y down), its fov vertical [rad], the canvas the page."""
    w, h = view
    R_world_camera = tf.SO3(np.asarray(camera.wxyz)).as_matrix()
    p = R_world_camera.T @ (np.asarray(p_world) - np.asarray(camera.position))
    f = 0.5 * h / math.tan(0.5 * camera.fov)  # focal length [px]
    return 0.5 * w + f * p[0] / p[2], 0.5 * h + f * p[1] / p[2]


@pytest.mark.slow
@pytest.mark.skipif(
    not CHROMIUM.exists(), reason="needs Debian's chromium: apt-get install chromium"
)
def test_shift_preset_and_authoring_in_chromium(workbench: Any, r1: Robot, tmp_path: Path) -> None:
    """In the page: "E3: pelvis keep-out" + "Apply shift" shows the survivors the library
    computes (and the tab's state holds them); "Edit waypoints" puts gizmos on the waypoints;
    the left hand's first waypoint dragged up its gizmo's z arrow with the mouse moves up (x, y
    kept), its time typed into its slider's field retimes it, and the page shows the edited
    task without a fan and its frozen-body t_sat, the library's; "Save task" writes a task
    file that loads as the edited task."""
    playwright = pytest.importorskip("playwright.sync_api", reason="pip install playwright")
    SHOTS.mkdir(parents=True, exist_ok=True)
    url = f"http://127.0.0.1:{workbench.server.get_port()}"
    with playwright.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=list(CHROMIUM_ARGS))
        try:
            page = browser.new_page(viewport={"width": VIEW[0], "height": VIEW[1]})
            page.set_default_timeout(60_000)  # a machine shared with other jobs
            before = set(workbench.sessions)
            page.goto(url)
            page.wait_for_function(wait_for_text_js("no constraints: survive:"), timeout=60_000)
            (key,) = set(workbench.sessions) - before
            tab = workbench.sessions[key]

            # a shift preset: E3's keep-out box in front of the pelvis
            label = f"E3: {SHIFT_LABELS['keepout']}"
            expected = survivors(tab.fan, tab.state.tolerance, e3_shifts(r1)["keepout"])
            assert expected < tab.state.counts.valid
            page.get_by_role("combobox", name="shift preset").click()
            page.get_by_role("option", name=label).click()
            page.get_by_role("button", name="Apply shift").click()
            page.wait_for_function(wait_for_text_js(f"survive: {expected} valid"), timeout=30_000)
            assert tab.state.counts.surviving == expected and len(tab.state.constraints) == 1
            assert tab.wait_idle(60.0)
            page.get_by_role("button", name="Apply shift").scroll_into_view_if_needed()
            page.wait_for_timeout(1500)
            screenshot(page, SHOTS / "10_shift_preset.png")

            # authoring: drag a waypoint's gizmo up, then retime it in its slider's field
            page.get_by_role("button", name="Clear constraints").click()
            page.get_by_role("checkbox", name="Edit waypoints").check()
            page.wait_for_function(wait_for_text_js("left waypoint 1"), timeout=30_000)
            assert tab.wait_idle(60.0)
            assert len(tab.author.gizmos.handles) == 4  # two waypoints per hand
            original = tab.state.task
            gizmo = tab.author.gizmos.handles[("left", 1)]
            p0 = np.array(gizmo.position)
            x, y = pixel_of(tab.api.camera, p0 + np.array([0.0, 0.0, 0.85 * GIZMO_SCALE]), VIEW)
            page.wait_for_timeout(1000)  # the gizmos drawn
            page.mouse.move(x, y)
            page.mouse.down()
            for i in range(1, 11):  # 40 px up the gizmo's z arrow
                page.mouse.move(x, y - 4 * i)
                page.wait_for_timeout(50)
            page.mouse.up()
            page.wait_for_function(wait_for_text_js("(edited, unsaved)"), timeout=30_000)
            dragged = tab.state.task
            lift = dragged.left.p_rel_m[1] - original.left.p_rel_m[1]
            assert lift[2] > 0.01 and np.allclose(lift[:2], 0.0, atol=1e-9), lift
            t0 = round(float(original.left.t_s[1]), 2)
            row = page.get_by_text("left waypoint 1", exact=True).locator(
                "xpath=ancestor::div[.//*[@role='slider']][1]"
            )
            field = row.locator("input[inputmode=decimal]")
            field.fill(f"{t0 + 0.05:.2f}")
            field.press("Enter")
            page.wait_for_function(wait_for_text_js("-edit2"), timeout=30_000)
            assert tab.wait_idle(60.0)
            task = tab.state.task
            assert float(task.left.t_s[1]) == pytest.approx(t0 + 0.05)
            np.testing.assert_array_equal(task.left.p_rel_m, dragged.left.p_rel_m)
            t_sat, _ = frozen_body_t_sat_s(r1, task)
            shown = "never" if math.isinf(t_sat) else f"{t_sat:.2f} s"
            page.wait_for_function(wait_for_text_js(f"frozen-body t_sat: {shown}"), timeout=30_000)
            page.wait_for_function(wait_for_text_js("authored task: no oracle fan"))
            assert tab.state.fan is None and tab.state.authoring.t_sat_s == t_sat
            page.get_by_text("frozen-body t_sat").scroll_into_view_if_needed()
            page.wait_for_timeout(1500)
            screenshot(page, SHOTS / "09_authoring.png")

            path = tmp_path / "authored.json"
            tab.author.path_txt.value = str(path)  # the text field (its label has no id to fill)
            page.get_by_role("button", name="Save task").click()
            page.wait_for_function(wait_for_text_js(f"saved {path}"), timeout=30_000)
            assert task_to_dict(load_task_file(path)) == tab.state.authoring.task
        finally:
            browser.close()
