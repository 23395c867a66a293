"""Benchmark of full-dynamics rollouts: B1 under the torque QP on 20 episodes of the main shard.

For the R1 and the G1: rollout wall time per episode, bare-physics time for the same steps
(replayed torques, measured in the same run), their ratio, and the per-control-step time of
each QP (median, p99), with the default backend (the compiled QPs when built); with
``--compare``, the Python reference backend on the same episodes in the same run
(``per_backend``). Goals (issue 10): ratio <= 2.0; both QPs together < 0.25 ms per step at p99.
Usage: ``python benchmarks/bench_rollout.py [--episodes N] [--json] [--compare]``.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from ambit_lab.control.rollout import RolloutCfg, rollout
from ambit_lab.control.simulation import Backend
from ambit_lab.model import load_robot
from ambit_lab.provenance import provenance
from ambit_lab.tasks import TaskSuiteCfg, make_shard


def bench(name: str, episodes: int, backend: Backend = "auto") -> dict[str, float | str]:
    robot = load_robot(name)
    shard = make_shard(name, TaskSuiteCfg(), seed=0, count=episodes)
    walls: list[float] = []
    bares: list[float] = []
    per_45: list[float] = []
    wbik: list[float] = []
    torque: list[float] = []
    both: list[float] = []
    cfg = RolloutCfg(backend=backend)
    ran = ""
    for task in shard.tasks():
        rec = rollout(robot, task, "b1", cfg=cfg)
        ran = rec.meta["backend"]
        walls.append(rec.meta["wall_time_s"])
        bares.append(rec.meta["bare_physics_s"])
        per_45.append(rec.meta["wall_time_s"] * 4.5 / rec.t_s[-1])
        wbik.extend(rec.wbik_step_s[:-1])
        torque.extend(rec.exec_step_s[:-1])
        both.extend(rec.wbik_step_s[:-1] + rec.exec_step_s[:-1])
    ms = 1e3
    return {
        "episodes": episodes,
        "backend": ran,
        "rollout_s_median": float(np.median(walls)),
        "bare_physics_s_median": float(np.median(bares)),
        "ratio_to_bare_physics": float(np.median(np.array(walls) / np.array(bares))),
        "rollout_s_per_4p5s_median": float(np.median(per_45)),
        "wbik_step_ms_p50": float(np.median(wbik) * ms),
        "wbik_step_ms_p99": float(np.percentile(wbik, 99) * ms),
        "torque_step_ms_p50": float(np.median(torque) * ms),
        "torque_step_ms_p99": float(np.percentile(torque, 99) * ms),
        "both_qps_step_ms_p99": float(np.percentile(both, 99) * ms),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--compare", action="store_true", help="also the Python backend")
    args = parser.parse_args()
    per_robot = {name: bench(name, args.episodes) for name in ("r1", "g1")}
    out: dict = {**per_robot["r1"], "per_robot": per_robot}
    if args.compare:
        out["per_backend_python"] = {
            name: bench(name, args.episodes, "python") for name in ("r1", "g1")
        }
    if args.json:
        print(json.dumps({**out, "provenance": provenance()}, indent=2))
        return
    for name, r in per_robot.items():
        print(
            f"{name}: rollout {r['rollout_s_median']:.3f} s (median of {r['episodes']}), bare "
            f"physics {r['bare_physics_s_median']:.3f} s, ratio {r['ratio_to_bare_physics']:.1f}x; "
            f"per 4.5 s {r['rollout_s_per_4p5s_median']:.3f} s; wbik {r['wbik_step_ms_p50']:.3f}"
            f"/{r['wbik_step_ms_p99']:.3f} ms, torque QP {r['torque_step_ms_p50']:.3f}/"
            f"{r['torque_step_ms_p99']:.3f} ms (p50/p99); "
            f"both p99 {r['both_qps_step_ms_p99']:.3f} ms ({r['backend']})"
        )
    for name, r in out.get("per_backend_python", {}).items():
        print(f"{name} python backend: ratio {r['ratio_to_bare_physics']:.1f}x")


if __name__ == "__main__":
    main()
