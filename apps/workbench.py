"""ambit-lab workbench

Pick a task, browse the fan of valid strategies, sample strategies from a trained model and
watch the selector choose, draw test-time constraints live and watch a strategy execute in full
MuJoCo dynamics, in a browser tab and without writing code. Every tab has its own state and
scene; the app only serves the library's workbench (``ambit_lab.viz.workbench``).

Features:
- the robot from the MuJoCo model at 7% of its triangles (meshes merged per body,
  pose-only updates), the floor, the support polygon, the hand target paths and frames;
- the oracle fan: one clickable tube per candidate pelvis curve, coloured by validity at a
  chosen tolerance, counts valid / total / modes / surviving as data; ghost robots;
- Sample: K strategies from a checkpoint (default: the shipped R1 CVAE) drawn in their own
  colour beside the oracle's, with the selector's stages (filter, cost, verification, choice);
- execution: play, pause, scrub, or run B1 / the candidate anew; plots with t_sat and t_rec;
- constraints: keep-out box (gizmo + fields), torso cap, waist range, forbidden lean; each edit
  refilters the fan and the samples, and answers before the 3-D view redraws;
- save / load the tab's state as JSON, export the execution as a rerun ``.rrd``.

Run: ``ambit app`` or ``.venv/bin/python apps/workbench.py --robot r1 --port 8080``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import tyro
import viser

from ambit_lab.model import load_robot
from ambit_lab.viz.viser_robot import serve_until_interrupted
from ambit_lab.viz.workbench import Tab, Workbench, WorkbenchCfg, setup

DEMO_DATA = Path(__file__).resolve().parents[1] / "data" / "r1_demo"  # the shipped R1 data

__all__ = ["Tab", "Workbench", "WorkbenchCfg", "main", "setup"]


def main(
    robot: Literal["r1", "g1"] = "r1",
    data: Path | None = DEMO_DATA,
    host: str = "127.0.0.1",
    port: int = 8080,
    face_ratio: float = WorkbenchCfg.face_ratio,
    shadows: bool = False,
) -> None:
    """Serve the workbench at http://HOST:PORT until interrupted (Ctrl-C)."""
    if host not in ("127.0.0.1", "localhost", "::1"):
        print(f"warning: binding to {host}: the workbench has no authentication")
    rob = load_robot(robot)
    server = viser.ViserServer(host=host, port=port)
    if data == DEMO_DATA and robot != "r1":
        data = None  # the shipped data is the R1's
    cfg = WorkbenchCfg(face_ratio=face_ratio, shadows=shadows)
    setup(server, rob, data if data is not None and data.exists() else None, cfg)
    serve_until_interrupted(server)


if __name__ == "__main__":
    tyro.cli(main)
