"""Benchmark of the compiled fast path inside full-dynamics B1 rollouts, against the Python path.

For the R1 and the G1, on episodes of the main shard: the control loop of
:func:`ambit_lab.control.rollout.rollout` reduced to what costs (diff-IK step on the reference
state, torque QP on the measured state, 5 physics steps of 2 ms with the torques held), run
once with the Python classes and once with the fast ones. Per control step [ms]: each QP and
both together (median, p99), the 5 physics steps, and the ratio (physics + both QPs) / physics,
the loop's floor over bare physics (the rollout's own bookkeeping comes on top). Then the real
:func:`~ambit_lab.control.rollout.rollout` with each backend (``RolloutCfg.backend``): its wall
time over its bare physics (goal: at most 2.0x). Goals on the QPs: both together
< 0.25 ms at p99 and well under 0.1 ms at the median. Also a profile of one Python
diff-IK step (where its time goes) beside the C++ split. Run with ``OPENBLAS_NUM_THREADS=1``
on a shared machine (numpy's BLAS threads otherwise stall the Python path by milliseconds).
Usage: ``python benchmarks/bench_fast_path.py [--episodes N] [--json]``.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from typing import Any

import mujoco
import numpy as np
import pinocchio as pin

from ambit_lab.control import WholeBodyIK, hand_references
from ambit_lab.control.fast import FastTorqueQP, FastWholeBodyIK
from ambit_lab.control.rollout import RolloutCfg, rollout
from ambit_lab.control.torque_qp import TorqueQP
from ambit_lab.model import Robot, load_robot
from ambit_lab.model.indexing import v_pin_from_qvel
from ambit_lab.provenance import provenance
from ambit_lab.tasks import Task, TaskSuiteCfg, make_shard

SUBSTEPS = 5


def control_loop(robot: Robot, task: Task, fast: bool) -> dict[str, np.ndarray]:
    """One B1 rollout's control loop; per-step wall times [s] of the QPs and of physics."""
    ik = (FastWholeBodyIK if fast else WholeBodyIK)(robot)
    tq = (FastTorqueQP if fast else TorqueQP)(robot)
    model = robot.mj_model
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    idx = robot.index
    q0 = robot.q_from_qpos(data.qpos)
    ik.reset(q0.copy(), home=ik.body_state(robot.q_home))
    tq.reset(q0)
    t = task.control_times_s(ik.cfg.dt_s)
    hands = hand_references(robot, task, t, q0)
    q_ref = q0.copy()
    n = len(t) - 1
    times = {k: np.zeros(n) for k in ("wbik", "torque", "physics")}
    for k in range(n):
        q = robot.q_from_qpos(data.qpos)
        v = v_pin_from_qvel(idx, data.qpos, data.qvel)
        t0 = time.perf_counter()
        res = ik.step(q_ref, hands.at(k), "b1")
        t1 = time.perf_counter()
        cmd = tq.solve(q, v, res.q_next, res.v)
        t2 = time.perf_counter()
        data.ctrl[idx.mj_actuator] = cmd.tau_nm
        for _ in range(SUBSTEPS):
            mujoco.mj_step(model, data)
        t3 = time.perf_counter()
        q_ref = res.q_next
        times["wbik"][k], times["torque"][k], times["physics"][k] = t1 - t0, t2 - t1, t3 - t2
    return times


def stats(times: list[dict[str, np.ndarray]]) -> dict[str, float]:
    cat = {k: np.concatenate([t[k] for t in times]) * 1e3 for k in times[0]}
    both = cat["wbik"] + cat["torque"]
    out: dict[str, float] = {}
    for name, x in (*cat.items(), ("both_qps", both)):
        out[f"{name}_ms_p50"] = float(np.median(x))
        out[f"{name}_ms_p99"] = float(np.percentile(x, 99))
    out["ratio_physics_plus_qps"] = float(
        (cat["physics"].sum() + both.sum()) / cat["physics"].sum()
    )
    out["steps"] = len(both)
    return out


def profile_python_step(robot: Robot, task: Task, repeats: int = 2) -> dict[str, float]:
    """Where one Python diff-IK step goes [ms, medians]: kinematics (joint Jacobians, frame
    placements), the reduced map (leg LU solves), the rest of the QP build, the DAQP call,
    integration with the foot projection; beside the fast path's C++ split."""
    ik, fast = WholeBodyIK(robot), FastWholeBodyIK(robot)
    t = task.control_times_s(ik.cfg.dt_s)
    refs = hand_references(robot, task, t, robot.q_home)
    parts: dict[str, list[float]] = {
        k: [] for k in ("kinematics", "reduced_map", "build", "solve", "integrate", "step")
    }
    cxx: list[tuple[float, float, float]] = []
    for _ in range(repeats):
        q = robot.q_home.copy()
        ik.reset(q)
        fast.reset(q)
        for k in range(len(t) - 1):
            hands = refs.at(k)
            fast.v_pelvis_prev = ik.v_pelvis_prev
            fast.step(q, hands, "b1")
            cxx.append(fast._fast.timing())
            t0 = time.perf_counter()
            pin.computeJointJacobians(ik.model, ik.data, q)
            pin.updateFramePlacements(ik.model, ik.data)
            t1 = time.perf_counter()
            ik.reduced_map(q)
            t2 = time.perf_counter()
            v_prev = ik.v_pelvis_prev.copy()
            t3 = time.perf_counter()
            problem, S, s0 = ik.build(q, hands, "b1")
            t4 = time.perf_counter()
            x, status = ik.solve(problem)
            t5 = time.perf_counter()
            res = ik._integrate(q, S, s0, x, status)
            t6 = time.perf_counter()
            ik.v_pelvis_prev = v_prev
            t7 = time.perf_counter()
            ik.step(q, hands, "b1")
            t8 = time.perf_counter()
            parts["kinematics"].append(t1 - t0)
            parts["reduced_map"].append(t2 - t1)
            parts["build"].append(t4 - t3)
            parts["solve"].append(t5 - t4)
            parts["integrate"].append(t6 - t5)
            parts["step"].append(t8 - t7)
            q = res.q_next
    out = {f"python_{k}_ms_p50": float(np.median(v) * 1e3) for k, v in parts.items()}
    c = np.array(cxx) * 1e3
    out |= {
        "fast_build_ms_p50": float(np.median(c[:, 0])),
        "fast_solve_ms_p50": float(np.median(c[:, 1])),
        "fast_integrate_ms_p50": float(np.median(c[:, 2])),
    }
    return out


def rollout_ratio(robot: Robot, tasks: list[Task], fast: bool) -> dict[str, float]:
    """The real rollout (B1, torque executor) with the Python or the fast backend: median wall
    time, bare physics and their ratio over the episodes."""
    cfg = RolloutCfg(backend="fast" if fast else "python")
    recs = [rollout(robot, task, "b1", cfg=cfg) for task in tasks]
    wall = np.array([r.meta["wall_time_s"] for r in recs])
    bare = np.array([r.meta["bare_physics_s"] for r in recs])
    return {
        "rollout_s_median": float(np.median(wall)),
        "bare_physics_s_median": float(np.median(bare)),
        "ratio_to_bare_physics": float(np.median(wall / bare)),
    }


def bench(name: str, episodes: int) -> dict[str, Any]:
    robot = load_robot(name)
    shard = make_shard(name, TaskSuiteCfg(), seed=0, count=episodes)
    py, fa = [], []
    for task in shard.tasks():  # alternate, so that both see the same machine load
        py.append(control_loop(robot, task, fast=False))
        fa.append(control_loop(robot, task, fast=True))
    tasks = list(shard.tasks())
    return {
        "episodes": episodes,
        "python": stats(py),
        "fast": stats(fa),
        "rollout_python": rollout_ratio(robot, tasks, fast=False),
        "rollout_fast": rollout_ratio(robot, tasks, fast=True),
        "profile": profile_python_step(robot, shard.task(0)),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=5)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    results = {name: bench(name, args.episodes) for name in ("r1", "g1")}
    if args.json:
        env = {k: os.environ.get(k) for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")}
        print(json.dumps({**results, "env": env, "provenance": provenance()}, indent=2))
        return
    for name, r in results.items():
        for path in ("python", "fast"):
            s = r[path]
            print(
                f"{name} {path:6s}: wbik {s['wbik_ms_p50']:.4f}/{s['wbik_ms_p99']:.4f} ms, "
                f"torque QP {s['torque_ms_p50']:.4f}/{s['torque_ms_p99']:.4f} ms, both "
                f"{s['both_qps_ms_p50']:.4f}/{s['both_qps_ms_p99']:.4f} ms (p50/p99); physics "
                f"{s['physics_ms_p50']:.4f} ms; (physics + QPs) / physics "
                f"{s['ratio_physics_plus_qps']:.2f}x ({s['steps']} steps)"
            )
        for path in ("python", "fast"):
            rr = r[f"rollout_{path}"]
            print(
                f"{name} rollout() {path:6s}: {rr['rollout_s_median']:.3f} s, bare physics "
                f"{rr['bare_physics_s_median']:.3f} s, ratio {rr['ratio_to_bare_physics']:.2f}x"
            )
        p = r["profile"]
        print(
            f"{name} Python diff-IK step {p['python_step_ms_p50']:.4f} ms: kinematics "
            f"{p['python_kinematics_ms_p50']:.4f}, reduced map {p['python_reduced_map_ms_p50']:.4f}"
            f", build (incl. both) {p['python_build_ms_p50']:.4f}, DAQP call "
            f"{p['python_solve_ms_p50']:.4f}, integrate {p['python_integrate_ms_p50']:.4f}; "
            f"fast C++: build {p['fast_build_ms_p50']:.4f}, DAQP {p['fast_solve_ms_p50']:.4f}, "
            f"integrate {p['fast_integrate_ms_p50']:.4f}"
        )


if __name__ == "__main__":
    main()
