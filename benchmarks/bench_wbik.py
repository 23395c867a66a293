"""Benchmark of the whole-body diff-IK QP: time per 10 ms control step (build + solve +
integrate), B1 mode, over a forward-reach task, for the R1 and the G1.

Prints median and p99 per step [ms] and the split build / solve. Goal (issue 3): median below
0.1 ms and p99 below 0.3 ms on one core. When the compiled fast path is built
(:class:`~ambit_lab.control.fast.FastWholeBodyIK`; its build / solve split timed inside C++),
it is measured in the same run, steps interleaved with the Python ones, and
``kinematic_step_ms_p50`` is its median (goal, issue 10: at most 0.05 ms). Usage:
``python benchmarks/bench_wbik.py [--json] [--python-only]``.
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np

from ambit_lab.control import WholeBodyIK, hand_references
from ambit_lab.control import fast as fast_path
from ambit_lab.model import load_robot
from ambit_lab.provenance import provenance
from ambit_lab.tasks import TaskSuiteCfg, sample_task


def bench(name: str, repeats: int = 3) -> dict[str, float]:
    robot = load_robot(name)
    task = sample_task(TaskSuiteCfg(), "forward_reach", np.random.default_rng(0))
    ik = WholeBodyIK(robot)
    t = task.control_times_s(ik.cfg.dt_s)
    refs = hand_references(robot, task, t, robot.q_home)
    steps, builds, solves = [], [], []
    for _ in range(repeats):
        q = robot.q_home.copy()
        ik.reset(q)
        for k in range(len(t) - 1):
            t0 = time.perf_counter()
            q = ik.step(q, refs.at(k), "b1").q_next
            steps.append(time.perf_counter() - t0)
        q = robot.q_home.copy()
        ik.reset(q)
        for k in range(0, len(t) - 1, 5):
            t0 = time.perf_counter()
            problem, _, _ = ik.build(q, refs.at(k), "b1")
            t1 = time.perf_counter()
            ik.solve(problem)
            builds.append(t1 - t0)
            solves.append(time.perf_counter() - t1)
    ms = np.array(steps) * 1e3
    return {
        "step_ms_p50": float(np.median(ms)),
        "step_ms_p99": float(np.percentile(ms, 99)),
        "build_ms_p50": float(np.median(builds) * 1e3),
        "solve_ms_p50": float(np.median(solves) * 1e3),
        "steps": len(steps),
    }


def bench_fast(name: str, repeats: int = 3) -> dict[str, float]:
    """The fast path on the same steps, interleaved with the Python path (same machine load)."""
    from ambit_lab.control.fast import FastWholeBodyIK

    robot = load_robot(name)
    task = sample_task(TaskSuiteCfg(), "forward_reach", np.random.default_rng(0))
    py, fast = WholeBodyIK(robot), FastWholeBodyIK(robot)
    t = task.control_times_s(py.cfg.dt_s)
    refs = hand_references(robot, task, t, robot.q_home)
    steps_py, steps_fast, parts = [], [], []
    for _ in range(repeats):
        q = robot.q_home.copy()
        py.reset(q)
        fast.reset(q)
        for k in range(len(t) - 1):
            hands = refs.at(k)
            t0 = time.perf_counter()
            q_fast = fast.step(q, hands, "b1").q_next
            t1 = time.perf_counter()
            q = py.step(q, hands, "b1").q_next
            t2 = time.perf_counter()
            steps_fast.append(t1 - t0)
            steps_py.append(t2 - t1)
            parts.append(fast._fast.timing())
            fast.v_pelvis_prev = py.v_pelvis_prev  # identical inputs at the next step
            assert np.abs(q_fast - q).max() < 1e-8
    ms_f, ms_p, part_ms = (
        np.array(steps_fast) * 1e3,
        np.array(steps_py) * 1e3,
        np.array(parts) * 1e3,
    )
    return {
        "step_ms_p50": float(np.median(ms_f)),
        "step_ms_p99": float(np.percentile(ms_f, 99)),
        "build_ms_p50": float(np.median(part_ms[:, 0])),
        "solve_ms_p50": float(np.median(part_ms[:, 1])),
        "integrate_ms_p50": float(np.median(part_ms[:, 2])),
        "python_step_ms_p50": float(np.median(ms_p)),
        "python_step_ms_p99": float(np.percentile(ms_p, 99)),
        "speedup_p50": float(np.median(ms_p) / np.median(ms_f)),
        "steps": len(steps_fast),
    }


def main() -> None:
    results: dict[str, dict] = {name: bench(name) for name in ("r1", "g1")}
    for name in results:
        # the step the simulation runs: the compiled one when it is built
        results[name]["backend"] = "python"
        results[name]["kinematic_step_ms_p50"] = results[name]["step_ms_p50"]
        if fast_path.available() and "--python-only" not in sys.argv:
            results[name]["fast"] = bench_fast(name)
            results[name]["backend"] = "fast"
            results[name]["kinematic_step_ms_p50"] = results[name]["fast"]["step_ms_p50"]
    if "--json" in sys.argv:
        print(json.dumps({**results, "provenance": provenance()}, indent=2))
        return
    for name, r in results.items():
        print(
            f"{name}: step median {r['step_ms_p50']:.3f} ms, p99 {r['step_ms_p99']:.3f} ms "
            f"(build {r['build_ms_p50']:.3f} ms, DAQP solve {r['solve_ms_p50']:.3f} ms; "
            f"{r['steps']} steps)"
        )
        if "fast" in r:
            f = r["fast"]
            print(
                f"{name} fast: step median {f['step_ms_p50']:.4f} ms, p99 {f['step_ms_p99']:.4f} "
                f"ms (build {f['build_ms_p50']:.4f}, DAQP {f['solve_ms_p50']:.4f}, integrate "
                f"{f['integrate_ms_p50']:.4f} ms); Python interleaved {f['python_step_ms_p50']:.3f}"
                f"/{f['python_step_ms_p99']:.3f} ms: {f['speedup_p50']:.1f}x"
            )


if __name__ == "__main__":
    main()
