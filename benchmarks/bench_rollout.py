"""Benchmark of full-dynamics rollouts: B1 under the torque QP on 20 episodes of the main shard.

For the R1 and the G1: rollout wall time per episode, bare-physics time for the same steps
(replayed torques, measured in the same run), their ratio, and the per-control-step time of
each QP (median, p99). Goals (issue 4): ratio <= 2.0; both QPs together < 0.5 ms per step at
p99; a 4.5 s rollout < 0.2 s on one core. Usage: ``python benchmarks/bench_rollout.py
[--episodes N] [--json]``.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from ambit_lab.control.rollout import rollout
from ambit_lab.model import load_robot
from ambit_lab.provenance import provenance
from ambit_lab.tasks import TaskSuiteCfg, make_shard


def bench(name: str, episodes: int) -> dict[str, float]:
    robot = load_robot(name)
    shard = make_shard(name, TaskSuiteCfg(), seed=0, count=episodes)
    walls, bares, per_45, wbik, torque, both = [], [], [], [], [], []
    for task in shard.tasks():
        rec = rollout(robot, task, "b1")
        walls.append(rec.meta["wall_time_s"])
        bares.append(rec.meta["bare_physics_s"])
        per_45.append(rec.meta["wall_time_s"] * 4.5 / rec.t_s[-1])
        wbik.extend(rec.wbik_step_s[:-1])
        torque.extend(rec.exec_step_s[:-1])
        both.extend(rec.wbik_step_s[:-1] + rec.exec_step_s[:-1])
    ms = 1e3
    return {
        "episodes": episodes,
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
    args = parser.parse_args()
    per_robot = {name: bench(name, args.episodes) for name in ("r1", "g1")}
    out = {**per_robot["r1"], "per_robot": per_robot}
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
            f"both p99 {r['both_qps_step_ms_p99']:.3f} ms"
        )


if __name__ == "__main__":
    main()
