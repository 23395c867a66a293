"""Benchmark of the viz layer: per-frame ViserRobot.update and a plotly robot figure.

Prints median and p99 per call for the R1 (one-time costs too: mesh conversion, node
creation, decimation). The viser server runs on 127.0.0.1 with no client connected, so the
figure is the Python-side cost of queuing the pose messages. Usage:
``python benchmarks/bench_viz.py [--json]``.
"""

from __future__ import annotations

import contextlib
import json
import sys
import time
from collections.abc import Callable
from typing import Any

import mujoco
import numpy as np
import viser

from ambit_lab.model import Robot, load_robot
from ambit_lab.timing import summarize_us, time_calls
from ambit_lab.viz import ViserRobot, body_meshes, plot_meshes, robot_figure


def _once_s(fn: Callable[[], object]) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def _time_update_moved(
    robot: Robot, data: mujoco.MjData, scene_robot: ViserRobot, n: int
) -> dict[str, float]:
    """ViserRobot.update after every joint moved (all poses change), kinematics untimed."""
    model = robot.mj_model
    rng = np.random.default_rng(0)
    samples = np.empty(n)
    for i in range(n):
        data.qpos[:] = robot.qpos_home
        data.qpos[7:] += rng.normal(0.0, 0.2, model.nq - 7)
        mujoco.mj_kinematics(model, data)
        t0 = time.perf_counter()
        scene_robot.update(data)
        samples[i] = time.perf_counter() - t0
    return summarize_us(samples)


def bench(name: str = "r1") -> dict[str, Any]:
    robot = load_robot(name)
    model = robot.mj_model
    data = robot.mj_data()
    meshes_s = _once_s(lambda: body_meshes(model))
    decimate_s = _once_s(lambda: plot_meshes(model))
    meshes = body_meshes(model)

    with contextlib.redirect_stdout(sys.stderr):  # viser's banner: keep --json output clean
        server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        t0 = time.perf_counter()
        scene_robot = ViserRobot(server, model, data, frames=robot.cfg.hand_frames)
        add_s = time.perf_counter() - t0
        update_moved = _time_update_moved(robot, data, scene_robot, 500)
        update_unchanged = time_calls(lambda: scene_robot.update(data), 500)
    finally:
        with contextlib.redirect_stdout(sys.stderr):
            server.stop()

    figure = time_calls(lambda: robot_figure(robot), 20, warmup=2)
    figure_full = time_calls(lambda: robot_figure(robot, decimate_m=None), 5, warmup=1)
    fig = robot_figure(robot)
    return {
        "robot": name,
        "bodies": len(meshes),
        "faces_full": int(sum(len(m.faces) for m in meshes.values())),
        "faces_plot": int(sum(len(m.faces) for m in plot_meshes(model).values())),
        "once_body_meshes_s": meshes_s,
        "once_decimate_s": decimate_s,
        "once_viser_add_nodes_s": add_s,
        "viser_update_all_moved": update_moved,
        "viser_update_unchanged": update_unchanged,
        "robot_figure": figure,
        "robot_figure_full_res": figure_full,
        "figure_json_mb": len(fig.to_json()) / 1e6,
    }


def main() -> None:
    r = bench("r1")
    if "--json" in sys.argv:
        print(json.dumps(r, indent=2))
        return
    print(
        f"{r['robot']}: {r['bodies']} bodies, {r['faces_full']} faces ({r['faces_plot']} in plots)"
    )
    once = (
        f"body_meshes {1e3 * r['once_body_meshes_s']:.0f} ms, "
        f"decimate {1e3 * r['once_decimate_s']:.0f} ms, "
        f"viser nodes {1e3 * r['once_viser_add_nodes_s']:.0f} ms"
    )
    print(f"  once: {once}")
    for key in (
        "viser_update_all_moved",
        "viser_update_unchanged",
        "robot_figure",
        "robot_figure_full_res",
    ):
        t = r[key]
        print(
            f"  {key:24s} median {t['median_us'] / 1e3:8.3f} ms   p99 {t['p99_us'] / 1e3:8.3f} ms"
        )
    print(f"  figure JSON: {r['figure_json_mb']:.1f} MB")


if __name__ == "__main__":
    main()
