"""Benchmark of the hardware layer: the gate on a 10 s command file, the supported-robot
simulation per simulated second, the analysis of a 10 s log.

Usage: ``python benchmarks/bench_hardware.py [--json]``.
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable

import numpy as np

from ambit_lab.hardware import (
    CommandFile,
    RampCfg,
    SupportedRobot,
    analyze,
    build_command_file,
    gate_command,
)
from ambit_lab.model import Robot, load_robot


def ten_second_file(robot: Robot) -> CommandFile:
    """A 10 s command file (8.5 s arm wave + 0.5 s holds + 0.5 s ramps) at 100 Hz."""
    t = np.arange(0.0, 8.5 + 1e-9, 0.01)
    q = np.tile(robot.q_home[robot.index.pin_q], (len(t), 1))
    for name in ("left_shoulder_pitch_joint", "right_shoulder_pitch_joint", "left_elbow_joint"):
        q[:, robot.index.joint_names.index(name)] -= 0.3 * np.sin(np.pi * t / 8.5) ** 2
    return build_command_file(
        robot, t, q, source_episode="bench", source_strategy="wave", source_kind="manual",
        control_period_s=0.01, ramp=RampCfg(hold_s=0.5, ramp_min_s=0.5),
    )  # fmt: skip


def best_of(fn: Callable[[], object], n: int = 3) -> float:
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    robot = load_robot("r1")
    cmd = ten_second_file(robot)
    sim = SupportedRobot(robot)
    log = sim.run(cmd, gate=None)
    out = {
        "file_duration_s": cmd.duration_s,
        "file_samples": cmd.n_samples,
        "gate_s": best_of(lambda: gate_command(robot, cmd)),
        "simulate_s_per_sim_s": best_of(lambda: sim.run(cmd, gate=None)) / cmd.duration_s,
        "analyze_s": best_of(lambda: analyze(robot, log, cmd)),
        "seal_s": best_of(lambda: cmd.compute_sha256()),
    }
    if "--json" in sys.argv:
        print(json.dumps(out, indent=2))
        return
    for key, value in out.items():
        print(f"{key:24s} {value:.4g}")


if __name__ == "__main__":
    main()
