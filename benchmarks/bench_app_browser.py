"""Workbench latency as the user sees it: headless Chromium (Debian's, through Playwright) acts,
and the page itself records when the frame showing the answer was rendered.

Each time runs from the page's first input event of the action (the click or keystroke as the
page receives it) until the frame that shows the answer's text has been rendered (a
MutationObserver sees the text; the end of the frame it landed in when viser applied it inside
an animation frame, as it does a batch that touches the 3-D scene, else the end of the next
frame: ``ambit_lab.viz.browser.time_answer``). ``next_frame`` keeps the measure used until
session 11 (always the end of the next frame: one frame late, 150-250 ms here, for the text that
comes with the sampled curves; the same for the GUI-only answers of the floor, add and edit).
The JSON also keeps ``polled``: from the action's start
until a poll every 16 ms saw the text, which adds Playwright's own steps (resolving and focusing
a field: 40-55 ms) and whatever the page did after the answer's frame before the poll ran (the
3-D redraw that follows: 200-300 ms per frame in software WebGL). Until session 5 the headline
was that polled time.

In one run, each timed ``reps`` times (median reported):

- ``floor``: a bare viser app, no scene, whose button updates one markdown: the floor of a click
  answered by the server on this machine;
- ``add_box``: the workbench (R1, shipped demo data, first episode) from a click on "Add keep-out
  box" until the page shows the new "survive: N" count (the library's count for that box);
- ``edit_box``: typing a new x size of that box in its field until the count changes;
- ``sample``: a click on "Sample" until the page says the K samples are drawn;
- ``sample_on_click``: the same with the draw made on the click, on a second workbench
  (``WorkbenchCfg.sample_ahead`` off: the draw is not made ahead and sent hidden), the
  reference for what drawing ahead saves (``--no-on-click`` skips it). Its curves arrive as
  new geometry, which shows a frame after the text, so it is timed to the end of that frame
  (``next_frame``).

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
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Literal

import tyro
import viser

from ambit_lab.cli.app import DEFAULT_DATA, load_workbench_module
from ambit_lab.model import load_robot
from ambit_lab.planner import ConstraintSet, PelvisKeepOutBox
from ambit_lab.planner.fan import Fan, default_keep_out_box
from ambit_lab.provenance import RESULTS, write_json_with_provenance
from ambit_lab.viz.browser import (
    CHROMIUM,
    CHROMIUM_ARGS,
    Answer,
    center,
    new_page,
    time_answer,
    wait_for_text_js,
)
from ambit_lab.viz.workbench import survivors

OUT = RESULTS / "app" / "bench_browser.json"
#: Actions whose answer is new geometry: viser mounts it in a React commit after the frame that
#: drains its batch, so the curves show a frame after the text that came with them
#: (``tests/app/test_browser_sample_frames.py`` records both); timed to the frame after.
NEW_GEOMETRY = frozenset({"sample_on_click"})
VIEWPORT = {"width": 1200, "height": 760}
FLOOR_BUTTON = "Ping"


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


def two_sizes(fan: Fan, tolerance: str, box: PelvisKeepOutBox) -> list[tuple[float, int]]:
    """Two x sizes [m] of ``box`` (its own and a larger one) with different surviving counts."""
    n0 = survivors(fan, tolerance, ConstraintSet((box,)))
    for dx in (0.01, 0.02, 0.04, 0.08, 0.16, -0.1):
        size = round(box.size_m[0] + dx, 3)
        b = dataclasses.replace(box, size_m=(size, *box.size_m[1:]))
        n = survivors(fan, tolerance, ConstraintSet((b,)))
        if n != n0:
            return [(box.size_m[0], n0), (size, n)]
    raise RuntimeError("no x size of the default box changes the count")


def median(xs: list[float]) -> float:
    return float(statistics.median(xs))


def bench_floor(browser: Any, reps: int) -> list[Answer]:
    """Clicks on the bare app's button until its markdown shows the new count."""
    with _floor_app() as server:
        page = new_page(browser, VIEWPORT)
        page.goto(f"http://127.0.0.1:{server.get_port()}")
        page.get_by_text("clicks: 0").wait_for(timeout=60_000)
        xy = center(page.get_by_role("button", name=FLOOR_BUTTON))
        times = [
            time_answer(page, lambda: page.mouse.click(*xy), f"clicks: {i + 1}")
            for i in range(reps)
        ]  # (the same settling before each click as in the workbench)
        page.close()
    return times


@contextmanager
def serve_workbench(**cfg: Any) -> Iterator[Any]:
    """The workbench (R1, the shipped demo data) on a server of its own, with
    ``WorkbenchCfg(**cfg)`` (None values: the defaults); the ``Workbench``."""
    app = load_workbench_module()
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    kw = {k: v for k, v in cfg.items() if v is not None}
    try:
        yield app.setup(server, load_robot("r1"), DEFAULT_DATA, app.WorkbenchCfg(**kw))
    finally:
        server.stop()


def open_tab(browser: Any, wb: Any, viewport: dict[str, int] = VIEWPORT) -> tuple[Any, Any]:
    """A new page on the workbench, loaded (counts shown, meshes drawn), and its tab (open one
    page at a time: the tab is the session that appeared)."""
    before = set(wb.sessions)
    page = new_page(browser, viewport)
    page.goto(f"http://127.0.0.1:{wb.server.get_port()}")
    page.wait_for_function(wait_for_text_js("no constraints: survive:"), timeout=120_000)
    (key,) = set(wb.sessions) - before
    page.wait_for_timeout(2000)  # meshes uploaded and drawn
    return page, wb.sessions[key]


def time_edits(page: Any, tab: Any, reps: int, timeout_s: float = 60.0) -> dict[str, list[Answer]]:
    """From a page without constraints: add a keep-out box until the page shows its count, clear
    it, ``reps`` times; then one box whose x size is typed in back and forth ``reps`` times
    until the count changes (one input event each: Playwright fill). Leaves the box (at its
    own size when ``reps`` is even). Times [ms] of each: ``add_box``, ``edit_box``; an answer
    slower than ``timeout_s`` is an error."""
    fan, tol = tab.fan, tab.state.tolerance
    add = page.get_by_role("button", name="Add keep-out box")
    clear = page.get_by_role("button", name="Clear constraints")
    box = default_keep_out_box(fan, tol)
    expected = survivors(fan, tol, ConstraintSet((box,)))
    ms = 1e3 * timeout_s
    add_ms = []
    for _ in range(reps):
        xy = center(add)  # (where it is now: the panel may have scrolled)
        add_ms.append(
            time_answer(
                page,
                lambda xy=xy: page.mouse.click(*xy),  # type: ignore[misc]
                f"constraints (1): survive: {expected} valid",
                timeout_s,
            )
        )
        page.mouse.click(*center(clear))
        page.wait_for_function(wait_for_text_js("no constraints: survive:"), timeout=ms)
    page.mouse.click(*center(add))
    page.wait_for_function(wait_for_text_js(f"survive: {expected} valid"), timeout=ms)
    size_x = page.get_by_label("size [m]").first
    sizes = two_sizes(fan, tol, box)
    edit_ms = []
    for i in range(reps):
        size, count = sizes[(i + 1) % 2]
        edit_ms.append(
            time_answer(
                page,
                # force: no actionability wait (Playwright's wait for two animation frames with
                # the field at rest cost 20-70 ms on the workbench; a user just types)
                lambda s=size: size_x.fill(f"{s:.3f}", force=True),  # type: ignore[misc]
                f"constraints (1): survive: {count} valid",
                timeout_s,
            )
        )
    return {"add_box": add_ms, "edit_box": edit_ms}


def time_sample(page: Any, tab: Any, reps: int) -> list[Answer]:
    """Clicks on "Sample" until the page says the K samples of that click are drawn."""
    k = tab.state.sample.k
    xy = center(page.get_by_role("button", name="Sample"))
    return [
        time_answer(page, lambda: page.mouse.click(*xy), f"drawn: {k} samples (run {i + 1})")
        for i in range(reps)
    ]


def bench_workbench(
    browser: Any, reps: int, face_ratio: float | None, shadows: bool, material: str | None
) -> dict[str, list[Answer]]:
    """Add a keep-out box, clear it, again; then edit the box's x size back and forth; then
    sample (when the workbench has a Sample button)."""
    with serve_workbench(face_ratio=face_ratio, shadows=shadows, material=material) as wb:
        page, tab = open_tab(browser, wb)
        out = time_edits(page, tab, reps)
        if page.get_by_role("button", name="Sample").count():
            out["sample"] = time_sample(page, tab, reps)
        page.close()
        return out


def bench_sample_on_click(
    browser: Any, reps: int, face_ratio: float | None, shadows: bool, material: str | None
) -> list[Answer]:
    """ "Sample" with the draw made on the click (``WorkbenchCfg.sample_ahead`` off), the
    keep-out box of ``time_edits`` in place: the same action before session 11."""
    with serve_workbench(
        face_ratio=face_ratio, shadows=shadows, material=material, sample_ahead=False
    ) as wb:
        page, tab = open_tab(browser, wb)
        page.get_by_role("button", name="Add keep-out box").click()
        page.wait_for_function(wait_for_text_js("constraints (1): survive:"), timeout=60_000)
        out = time_sample(page, tab, reps)
        page.close()
        return out


def main(
    json: bool = False,
    reps: int = 10,
    out: Path | None = None,
    face_ratio: float | None = None,
    shadows: bool = False,
    material: Literal["standard", "toon3", "toon5"] | None = None,
    on_click: bool = True,
) -> None:
    """Time the floor and the workbench's edits in one headless Chromium; print the medians
    and write them, with provenance, to ``out`` (None: do not write). ``on_click``: also time
    "Sample" with its draw made on the click (``sample_on_click``, no goal: the reference)."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=list(CHROMIUM_ARGS))
        try:
            floor = bench_floor(browser, reps)
            wb = bench_workbench(browser, reps, face_ratio, shadows, material)
            if on_click:
                wb["sample_on_click"] = bench_sample_on_click(
                    browser, reps, face_ratio, shadows, material
                )
            floor_again = bench_floor(browser, reps)  # the machine's load may have changed
        finally:
            browser.close()
    runs = {"floor": floor + floor_again, **wb}
    painted = {name: [a.painted_ms for a in xs] for name, xs in runs.items()}
    polled = {name: [a.polled_ms for a in xs] for name, xs in runs.items()}
    next_frame = {name: [a.next_frame_ms for a in xs] for name, xs in runs.items()}
    fl = median(painted["floor"])
    res: dict[str, Any] = {"floor_ms_median": fl}
    for name in wb:  # (curves sent as new geometry show a frame after their text)
        res[f"{name}_ms_median"] = median((next_frame if name in NEW_GEOMETRY else painted)[name])
    goals = {
        "add_box_ms_median": 2.0 * fl,
        "edit_box_ms_median": 2.0 * fl,
        "sample_ms_median": fl + 300.0,
    }
    res["goals_ms"] = {k: v for k, v in goals.items() if k in res}
    res["goals_met"] = {k: bool(res[k] <= v) for k, v in goals.items() if k in res}
    res["polled_medians_ms"] = {name: median(xs) for name, xs in polled.items()}
    res["next_frame_medians_ms"] = {name: median(xs) for name, xs in next_frame.items()}
    res["in_frame_share"] = {
        name: sum(a.in_frame for a in xs) / len(xs) for name, xs in runs.items()
    }
    res["samples_ms"] = painted
    res["polled_samples_ms"] = polled
    res["next_frame_samples_ms"] = next_frame
    res["reps"] = reps
    res["scene"] = {"face_ratio": face_ratio, "shadows": shadows, "material": material}
    if out is not None:
        write_json_with_provenance(out, res, browser=str(CHROMIUM))
    if json:
        print(json_lib.dumps({k: v for k, v in res.items() if not k.endswith("samples_ms")}))
    else:
        for k, v in res.items():
            if k.endswith("_ms_median"):
                goal = res["goals_ms"].get(k)
                note = "" if goal is None else f"  (goal <= {goal:.0f} ms)"
                print(f"{k:22s} {v:8.1f} ms{note}")
        polled_ms = {k: round(v) for k, v in res["polled_medians_ms"].items()}
        print("polled (a poll every 16 ms saw it):", polled_ms)
        nf = {k: round(v) for k, v in res["next_frame_medians_ms"].items()}
        print("end of the frame after the text's (the measure until session 11):", nf)


if __name__ == "__main__":
    tyro.cli(main)
