"""Workbench latency as the user sees it: headless Chromium (Debian's, through Playwright) clicks
and the page is polled every 16 ms until it shows the answer.

In one run, each timed ``reps`` times (median reported):

- ``floor``: a bare viser app, no scene, whose button updates one markdown: the floor of a click
  answered by the server on this machine;
- ``add_box``: the workbench (R1, shipped demo data, first episode) from a click on "Add keep-out
  box" until the page shows the new "survive: N" count (the library's count for that box);
- ``edit_box``: typing a new x size of that box in its field until the count changes;
- ``sample``: a click on "Sample" until the page says the K samples are drawn.

Each timed action starts from a settled page (no 3-D frame rendering: six short animation
frames in a row). Goals (issue 14): add and edit at most twice the floor, sample at most the
floor + 300 ms. "drawn" is shown in the same message batch as the sampled curves, so it
appears once the browser has applied (and rendered) them; the constraint counts go out ahead
of the scene's redraw (``ambit_lab.viz.workbench.worker``).

Run: ``.venv/bin/python benchmarks/bench_app_browser.py [--json] [--reps 10] [--out PATH]``;
``--face-ratio 1 --shadows --material standard`` serves the robot as the first workbench did
(its other drawings stay as they are now).
"""

from __future__ import annotations

import dataclasses
import json as json_lib
import statistics
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Literal

import tyro
import viser

from ambit_lab.cli.app import DEFAULT_DATA, load_workbench_module
from ambit_lab.model import load_robot
from ambit_lab.planner import ConstraintSet, PelvisKeepOutBox
from ambit_lab.planner.fan import Fan, default_keep_out_box, tolerance_index
from ambit_lab.provenance import RESULTS, write_json_with_provenance
from ambit_lab.viz.browser import CHROMIUM, CHROMIUM_ARGS, wait_for_text_js

OUT = RESULTS / "app" / "bench_browser.json"
VIEWPORT = {"width": 1200, "height": 760}
FLOOR_BUTTON = "Ping"
#: The page is checked every 16 ms (a 60 Hz frame). Polling on animation frames instead
#: (``polling="raf"``) made headless Chromium drop the clicks altogether.
POLL_MS = 16


@contextmanager
def _floor_app() -> Iterator[viser.ViserServer]:
    """A bare viser app: one button, one markdown that counts the clicks; no scene."""
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    md = server.gui.add_markdown("clicks: 0")
    button = server.gui.add_button(FLOOR_BUTTON)
    clicks = [0]

    @button.on_click
    def _(_: Any) -> None:
        clicks[0] += 1
        md.content = f"clicks: {clicks[0]}"

    try:
        yield server
    finally:
        server.stop()


#: Resolves once the page has had SETTLE_FRAMES consecutive animation frames shorter than
#: SETTLE_FRAME_MS, i.e. the 3-D view is not rendering (an idle frame takes ~17 ms, a rendered
#: workbench frame 80-120 ms in software WebGL).
#: A scene whose frames take longer than viser's 1 s render heartbeat never settles: then the
#: wait gives up after SETTLE_TIMEOUT_MS.
SETTLE_FRAMES = 6
SETTLE_FRAME_MS = 40
SETTLE_TIMEOUT_MS = 20_000
SETTLE_JS = f"""() => new Promise(done => {{
  let n = 0, last = performance.now();
  const t0 = last;
  const tick = t => {{
    n = t - last < {SETTLE_FRAME_MS} ? n + 1 : 0;
    last = t;
    if (n >= {SETTLE_FRAMES} || t - t0 > {SETTLE_TIMEOUT_MS}) done();
    else requestAnimationFrame(tick);
  }};
  requestAnimationFrame(tick);
}})"""


def _settle(page: Any) -> None:
    """Wait until the page stops rendering, so each timed action starts from a quiet page (as a
    user's next click does), not inside the frames of the previous one."""
    page.evaluate(SETTLE_JS)


def _center(locator: Any) -> tuple[float, float]:
    """The on-screen centre of an element, scrolled into view first (the GUI panel scrolls)."""
    locator.scroll_into_view_if_needed()
    box = locator.bounding_box()
    assert box is not None, locator
    return box["x"] + 0.5 * box["width"], box["y"] + 0.5 * box["height"]


def _time_ms(page: Any, act: Callable[[], None], text: str, timeout_s: float = 60.0) -> float:
    """Wall time [ms] from ``act()`` until the page's text contains ``text`` (checked every
    :data:`POLL_MS` on the page's main thread, which a slow WebGL frame blocks: it counts)."""
    _settle(page)
    t0 = time.perf_counter()
    act()
    try:
        page.wait_for_function(wait_for_text_js(text), polling=POLL_MS, timeout=1e3 * timeout_s)
    except Exception as err:
        shown = page.inner_text("body")[-600:]
        raise RuntimeError(f"the page never showed {text!r}; it shows: ...{shown}") from err
    return 1e3 * (time.perf_counter() - t0)


def _survivors(fan: Fan, tolerance: str, box: PelvisKeepOutBox) -> int:
    """What the library says survives ``box``: valid at the tolerance and passing the filter."""
    keep = ConstraintSet((box,)).filter(fan.strategies)
    return int((fan.valid[:, tolerance_index(tolerance)] & keep).sum())


def _two_sizes(fan: Fan, tolerance: str, box: PelvisKeepOutBox) -> list[tuple[float, int]]:
    """Two x sizes [m] of ``box`` (its own and a larger one) with different surviving counts."""
    n0 = _survivors(fan, tolerance, box)
    for dx in (0.01, 0.02, 0.04, 0.08, 0.16, -0.1):
        size = round(box.size_m[0] + dx, 3)
        b = dataclasses.replace(box, size_m=(size, *box.size_m[1:]))
        n = _survivors(fan, tolerance, b)
        if n != n0:
            return [(box.size_m[0], n0), (size, n)]
    raise RuntimeError("no x size of the default box changes the count")


def _median(xs: list[float]) -> float:
    return float(statistics.median(xs))


def bench_floor(browser: Any, reps: int) -> list[float]:
    """Clicks on the bare app's button until its markdown shows the new count."""
    with _floor_app() as server:
        page = browser.new_page(viewport=VIEWPORT)
        page.goto(f"http://127.0.0.1:{server.get_port()}")
        page.get_by_text("clicks: 0").wait_for(timeout=60_000)
        xy = _center(page.get_by_role("button", name=FLOOR_BUTTON))
        times = [
            _time_ms(page, lambda: page.mouse.click(*xy), f"clicks: {i + 1}") for i in range(reps)
        ]  # (the same settling before each click as in the workbench)
        page.close()
    return times


def bench_workbench(
    browser: Any, reps: int, face_ratio: float | None, shadows: bool, material: str | None
) -> dict[str, list[float]]:
    """Add a keep-out box, clear it, again; then edit the box's x size back and forth; then
    sample (when the workbench has a Sample button)."""
    app = load_workbench_module()
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    kw: dict[str, Any] = {"shadows": shadows}
    if face_ratio is not None:
        kw["face_ratio"] = face_ratio
    if material is not None:
        kw["material"] = material
    try:
        wb = app.setup(server, load_robot("r1"), DEFAULT_DATA, app.WorkbenchCfg(**kw))
        page = browser.new_page(viewport=VIEWPORT)
        page.goto(f"http://127.0.0.1:{server.get_port()}")
        page.wait_for_function(wait_for_text_js("no constraints: survive:"), timeout=120_000)
        tab = next(iter(wb.sessions.values()))
        fan, tol = tab.fan, tab.state.tolerance
        page.wait_for_timeout(2000)  # meshes uploaded and drawn
        add = _center(page.get_by_role("button", name="Add keep-out box"))
        clear = _center(page.get_by_role("button", name="Clear constraints"))
        box = default_keep_out_box(fan, tol)
        expected = _survivors(fan, tol, box)
        add_ms = []
        for _ in range(reps):
            add_ms.append(
                _time_ms(
                    page,
                    lambda: page.mouse.click(*add),
                    f"constraints (1): survive: {expected} valid",
                )
            )
            page.mouse.click(*clear)
            page.wait_for_function(wait_for_text_js("no constraints: survive:"))
        # one box; its x size typed in (one input event: Playwright fill), two sizes, two counts
        page.mouse.click(*add)
        page.wait_for_function(wait_for_text_js(f"survive: {expected} valid"))
        size_x = page.get_by_label("size [m]").first
        sizes = _two_sizes(fan, tol, box)
        edit_ms = []
        for i in range(reps):
            size, count = sizes[(i + 1) % 2]
            edit_ms.append(
                _time_ms(
                    page,
                    lambda s=size: size_x.fill(f"{s:.3f}"),  # type: ignore[misc]
                    f"constraints (1): survive: {count} valid",
                )
            )
        out = {"add_box": add_ms, "edit_box": edit_ms}
        sample_btn = page.get_by_role("button", name="Sample")
        if sample_btn.count():
            k = tab.state.sample.k
            xy = _center(sample_btn)
            out["sample"] = [
                _time_ms(
                    page,
                    lambda: page.mouse.click(*xy),
                    f"drawn: {k} samples (run {i + 1})",
                )
                for i in range(reps)
            ]
        page.close()
        return out
    finally:
        server.stop()


def main(
    json: bool = False,
    reps: int = 10,
    out: Path | None = OUT,
    face_ratio: float | None = None,
    shadows: bool = False,
    material: Literal["standard", "toon3", "toon5"] | None = None,
) -> None:
    """Time the floor and the workbench's edits in one headless Chromium; print the medians
    and write them, with provenance, to ``out`` (None: do not write)."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=list(CHROMIUM_ARGS))
        try:
            floor = bench_floor(browser, reps)
            wb = bench_workbench(browser, reps, face_ratio, shadows, material)
            floor_again = bench_floor(browser, reps)  # the machine's load may have changed
        finally:
            browser.close()
    fl = _median(floor + floor_again)
    res: dict[str, Any] = {"floor_ms_median": fl}
    for name, xs in wb.items():
        res[f"{name}_ms_median"] = _median(xs)
    goals = {
        "add_box_ms_median": 2.0 * fl,
        "edit_box_ms_median": 2.0 * fl,
        "sample_ms_median": fl + 300.0,
    }
    res["goals_ms"] = {k: v for k, v in goals.items() if k in res}
    res["goals_met"] = {k: bool(res[k] <= v) for k, v in goals.items() if k in res}
    res["samples_ms"] = {"floor": floor + floor_again, **wb}
    res["reps"] = reps
    res["scene"] = {"face_ratio": face_ratio, "shadows": shadows, "material": material}
    if out is not None:
        write_json_with_provenance(out, res, browser=str(CHROMIUM))
    if json:
        print(json_lib.dumps({k: v for k, v in res.items() if k != "samples_ms"}))
    else:
        for k, v in res.items():
            if k.endswith("_ms_median"):
                goal = res["goals_ms"].get(k)
                note = "" if goal is None else f"  (goal <= {goal:.0f} ms)"
                print(f"{k:22s} {v:8.1f} ms{note}")


if __name__ == "__main__":
    tyro.cli(main)
