"""Server time of one pose paint: the R1 as the workbench draws it (25 bodies) and one ghost
robot (the closed loop's B1 beside ours), each moved to a new configuration, against the same
moves through viser's public setters (``node.position``, ``node.wxyz``, ``node.batched_*``), in
the same run, alternating, on a real server with one connected tab.

A pose paint runs on every playback frame of every playing tab (20 Hz) and at the end of each
closed loop, under the server's GIL: its time is what every other tab's answer may wait for.

Run: ``.venv/bin/python benchmarks/bench_pose_paint.py [--json] [--reps 60]``.
"""

from __future__ import annotations

import json as json_lib
import statistics
import time
from typing import Any

import mujoco
import numpy as np
import tyro
import viser

from ambit_lab.model import load_robot
from ambit_lab.viz.mesh_lod import LOD_SCENE
from ambit_lab.viz.task_draw import GhostRobots
from ambit_lab.viz.viser_robot import ViserRobot
from ambit_lab.viz.wire_client import WireClient


def _with_setters(robot: ViserRobot, ghost: GhostRobots, data: mujoco.MjData) -> None:
    """The same paint through viser's public setters (every body; each setter checks)."""
    with robot.server.atomic():
        for node, b in zip(robot.body_nodes, robot.body_ids, strict=True):
            node.position = data.xpos[b]
            node.wxyz = data.xquat[b]
        ids = np.fromiter(ghost.meshes, dtype=np.int64)
        for gnode, b in zip(ghost.nodes, ids, strict=True):
            gnode.batched_positions = data.xpos[b][None]
            gnode.batched_wxyzs = data.xquat[b][None]


def main(json: bool = False, reps: int = 60) -> None:
    """Median server time [ms] of a robot + ghost pose paint, ours and through the setters."""
    rob = load_robot("r1")
    model = rob.mj_model
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    client = WireClient(server.get_port())
    try:
        data = mujoco.MjData(model)
        mujoco.mj_kinematics(model, data)
        robot = ViserRobot(server, model, data, face_ratio=LOD_SCENE, material="toon3")
        ghost = GhostRobots(server, model, prefix="/ghost", opacity=0.6)
        rgb = np.array([[200, 80, 80]], dtype=np.uint8)
        ghost.set_poses([data], rgb)
        rng = np.random.default_rng(0)
        poses = []
        for _ in range(2 * reps):
            d = mujoco.MjData(model)
            d.qpos[:] = rob.qpos_from_q(rob.q_home + 0.05 * rng.standard_normal(rob.q_home.shape))
            mujoco.mj_kinematics(model, d)
            poses.append(d)
        ours: list[float] = []
        setters: list[float] = []
        for i, d in enumerate(poses):
            t0 = time.perf_counter()
            if i % 2 == 0:
                robot.update(d)
                ghost.set_poses([d], rgb)
                ours.append(time.perf_counter() - t0)
            else:
                _with_setters(robot, ghost, d)
                robot._xpos_sent[:] = d.xpos[robot.body_ids]  # (its skip stays in step)
                robot._xquat_sent[:] = d.xquat[robot.body_ids]
                setters.append(time.perf_counter() - t0)
            server.flush()
            time.sleep(0.01)  # the event loop sends the paint before the next
    finally:
        client.close()
        server.stop()
    res: dict[str, Any] = {
        "bodies": len(robot.body_nodes),
        "ghost_nodes": len(ghost.nodes),
        "ours_ms_median": 1e3 * statistics.median(ours),
        "setters_ms_median": 1e3 * statistics.median(setters),
        "reps": reps,
    }
    res["ratio_setters_over_ours"] = res["setters_ms_median"] / res["ours_ms_median"]
    if json:
        print(json_lib.dumps(res, indent=1))
        return
    print(
        f"pose paint (robot {res['bodies']} bodies + a ghost): {res['ours_ms_median']:.2f} ms; "
        f"through viser's setters {res['setters_ms_median']:.2f} ms "
        f"(x{res['ratio_setters_over_ours']:.1f})"
    )


if __name__ == "__main__":
    tyro.cli(main)
