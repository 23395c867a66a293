"""Where a workbench frame's time goes in headless Chromium (software WebGL): the median time of
one rendered frame of the workbench's scene with everything shown, with each top-level group of
the tab's scene hidden in turn, with only the robot's meshes, and with nothing shown.

A frame is made to render by moving a tiny node out of view; its time is the page's gap between
animation frames while it renders (an idle page's frames are 17 ms apart; a rendering one waits
for the software rasteriser). The page is opened with viser's ``fixedDpr=1`` so that its
adaptive resolution (which drops to 0.75 when frames are slow) does not change the canvas
between measurements.

Run: ``.venv/bin/python benchmarks/bench_app_frames.py [--reps 10] [--json] [--out PATH]``.
"""

from __future__ import annotations

import json as json_lib
from pathlib import Path
from typing import Any

import tyro
from bench_app_browser import VIEWPORT, median, serve_workbench

from ambit_lab.provenance import write_json_with_provenance
from ambit_lab.viz.browser import CHROMIUM, CHROMIUM_ARGS, settle, wait_for_text_js

#: Animation-frame gaps longer than this [ms] are frames that rendered (an idle one is 17 ms).
RENDER_GAP_MS = 25.0
#: The 3-D canvas's size [px] (the largest canvas on the page).
CANVAS_JS = """() => [...document.querySelectorAll('canvas')]
  .map(c => [c.width, c.height]).sort((a, b) => b[0] * b[1] - a[0] * a[1])[0]"""
GAPS_JS = """(ms) => new Promise(done => {
  const gaps = []; let last = performance.now(); const t0 = last;
  const tick = t => { gaps.push(t - last); last = t;
    if (t - t0 < ms) requestAnimationFrame(tick); else done(gaps); };
  requestAnimationFrame(tick);
})"""


def frame_ms(page: Any, api: Any, reps: int) -> float:
    """Median time [ms] of one rendered frame of the page's scene (``reps`` frames)."""
    out = []
    for i in range(reps):
        settle(page)
        api.scene.add_icosphere("/_frame_probe", radius=1e-3, position=(0.0, 0.0, -5.0 - 1e-3 * i))
        gaps = [g for g in page.evaluate(GAPS_JS, 900) if g > RENDER_GAP_MS]
        out.append(sum(gaps) / len(gaps) if gaps else 0.0)
    api.scene.remove_by_name("/_frame_probe")
    return median(out)


def main(reps: int = 10, json: bool = False, out: Path | None = None) -> None:
    """Print (and with ``out``, write) the frame medians [ms] of each configuration."""
    from playwright.sync_api import ViewportSize, sync_playwright

    res: dict[str, float] = {}
    with sync_playwright() as p, serve_workbench() as wb:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=list(CHROMIUM_ARGS))
        page = browser.new_page(
            viewport=ViewportSize(width=VIEWPORT["width"], height=VIEWPORT["height"])
        )
        page.goto(f"http://127.0.0.1:{wb.server.get_port()}/?fixedDpr=1")
        page.wait_for_function(wait_for_text_js("no constraints: survive:"), timeout=120_000)
        page.wait_for_timeout(3000)  # meshes uploaded and drawn
        (client,) = wb.server.get_clients().values()
        nodes = dict(client.scene._handle_from_node_name)  # the tab's scene (viser internals)
        tops = sorted({"/" + n.strip("/").split("/")[0] for n in nodes if n.strip("/")})
        res["everything"] = frame_ms(page, client, reps)
        for top in tops:
            group = [h for n, h in nodes.items() if n == top or n.startswith(top + "/")]
            for h in group:
                h.visible = False
            res[f"without {top}"] = frame_ms(page, client, reps)
            for h in group:
                h.visible = True
        others = [h for n, h in nodes.items() if n.split("/")[1:2] != ["robot"]]
        frames = [h for n, h in nodes.items() if n.startswith("/robot/frames")]
        for h in others + frames:
            h.visible = False
        res["only the robot's meshes"] = frame_ms(page, client, reps)
        nodes["/robot"].visible = False
        res["nothing"] = frame_ms(page, client, reps)
        canvas = page.evaluate(CANVAS_JS)
        browser.close()
    info = {"frame_ms_median": res, "reps": reps, "canvas_px": canvas, "viewport": VIEWPORT}
    if out is not None:
        write_json_with_provenance(out, info, browser=str(CHROMIUM))
    if json:
        print(json_lib.dumps(info))
    else:
        for k, v in res.items():
            print(f"{k:28s} {v:7.0f} ms")


if __name__ == "__main__":
    tyro.cli(main)
