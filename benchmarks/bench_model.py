"""Benchmark of the model layer's hot paths: kinematics, Jacobians, dynamics, physics steps.

Prints median and p99 per call for the R1 and the G1, and the ratio of pinocchio's full
kinematic update to MuJoCo's. Usage: ``python benchmarks/bench_model.py [--json]``.
"""

from __future__ import annotations

import json
import sys

import mujoco
import numpy as np
import pinocchio as pin

from ambit_lab.model import load_robot
from ambit_lab.timing import time_calls


def bench(name: str, n: int = 2000) -> dict[str, dict[str, float]]:
    robot = load_robot(name)
    model, data = robot.pin_model, robot.pin_data
    q = robot.q_home.copy()
    v = np.random.default_rng(0).normal(size=robot.nv) * 0.1
    hand = robot.frame_id("left_hand")
    mjm = robot.mj_model
    mjd = robot.mj_data()

    def jacobians() -> None:
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        pin.getFrameJacobian(model, data, hand, pin.LOCAL_WORLD_ALIGNED)

    def mj_step() -> None:
        mujoco.mj_step(mjm, mjd)

    out = {
        "pin_fk_frames": time_calls(lambda: pin.framesForwardKinematics(model, data, q), n),
        "pin_jacobians_fk": time_calls(jacobians, n),
        "pin_rnea": time_calls(lambda: pin.rnea(model, data, q, v, v), n),
        "pin_crba": time_calls(lambda: pin.crba(model, data, q), n),
        "pin_com": time_calls(lambda: pin.centerOfMass(model, data, q), n),
        "mj_kinematics": time_calls(lambda: mujoco.mj_kinematics(mjm, mjd), n),
        "mj_step_standing_unactuated": time_calls(mj_step, 200, warmup=0),
    }
    return out


def main() -> None:
    as_json = "--json" in sys.argv
    results = {name: bench(name) for name in ("r1", "g1")}
    if as_json:
        print(json.dumps(results, indent=2))
        return
    for name, rows in results.items():
        print(f"{name}:")
        for key, r in rows.items():
            print(f"  {key:30s} median {r['median_us']:8.1f} us   p99 {r['p99_us']:8.1f} us")
        ratio = rows["pin_fk_frames"]["median_us"] / rows["mj_kinematics"]["median_us"]
        print(f"  pinocchio FK+frames / mj_kinematics: {ratio:.2f}x")


if __name__ == "__main__":
    main()
