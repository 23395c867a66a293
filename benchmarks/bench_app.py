"""Workbench responsiveness on the server: median wall time of one constraint edit on a
41-candidate fan of the shipped R1 data, through a real tab (headless viser client): the GUI's
answer (refilter + counts, flushed) and the scene's redraw sent by the tab's painter (which
waits 60 ms for the answer to go first). What the user sees in a browser is
``bench_app_browser.py``.

Run: ``.venv/bin/python benchmarks/bench_app.py [--json] [--edits 20]``.
"""

from __future__ import annotations

import json as json_lib
import time

import numpy as np
import tyro
import viser

from ambit_lab.cli.app import DEFAULT_DATA, load_workbench_module
from ambit_lab.model import load_robot
from ambit_lab.planner.fan import default_keep_out_box
from ambit_lab.viz.headless_client import HeadlessClient


def main(json: bool = False, edits: int = 20, episode: int = 0) -> None:
    """Move a keep-out box back and forth across the fan ``edits`` times; print the median."""
    app = load_workbench_module()
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        wb = app.setup(server, load_robot("r1"), DEFAULT_DATA)
        tab = HeadlessClient(server.get_port())
        while not wb.sessions:
            time.sleep(0.05)
        s = next(iter(wb.sessions.values()))
        s.load_episode(episode)
        editor = s.gui.editor(s.add_constraint(default_keep_out_box(s.fan, "mild")))
        x0 = editor.center.value[0]
        times, sent = [], []
        for i in range(edits):
            c = list(editor.center.value)
            c[0] = x0 + (0.03 if i % 2 == 0 else 0.0)
            t0 = time.perf_counter()
            editor.center.value = tuple(c)
            times.append(time.perf_counter() - t0)
            s.scene.painter.wait_idle()
            sent.append(time.perf_counter() - t0)
        tab.close()
    finally:
        server.stop()
    out = {
        "candidates": len(s.fan),
        "edits": edits,
        "median_ms": 1e3 * float(np.median(times)),
        "max_ms": 1e3 * float(np.max(times)),
        "scene_sent_median_ms": 1e3 * float(np.median(sent)),
    }
    if json:
        print(json_lib.dumps(out))
    else:
        print(
            f"refilter + GUI answer, {out['candidates']} candidates: median "
            f"{out['median_ms']:.2f} ms, max {out['max_ms']:.2f} ms; scene redraw sent after "
            f"{out['scene_sent_median_ms']:.1f} ms (median) over {edits} edits"
        )


if __name__ == "__main__":
    tyro.cli(main)
