"""Benchmark of the oracle: seconds per episode per core (41 candidates, full dynamics).

Runs ``run_episode`` on the first episodes of the main shard in one process and prints the
median wall time per episode (``s_per_episode_per_core``), episodes per hour per core, and the
split generation (kinematic QP runs) / execution (rollouts). The paper's pipeline, at 1.1 s per
rollout, is about 45 s per episode; the goal is under 8 s. Usage:
``python benchmarks/bench_oracle.py [--episodes N] [--json]``.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from ambit_lab.model import load_robot
from ambit_lab.oracle.dataset import episode_seed
from ambit_lab.oracle.episode import run_episode
from ambit_lab.provenance import provenance
from ambit_lab.tasks import TaskSuiteCfg, make_shard


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=3)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    robot = load_robot("r1")
    shard = make_shard("r1", TaskSuiteCfg(), seed=0, count=max(args.episodes, 1))
    total, gen, steps = [], [], []
    for i in range(args.episodes):
        res = run_episode(robot, shard.task(i), episode_seed(0, i))
        total.append(res.meta["timing_s"]["total"])
        gen.append(res.meta["timing_s"]["generate"])
        steps.append(int(res.steps.sum()))
    s = float(np.median(total))
    out = {
        "episodes": args.episodes,
        "candidates_per_episode": int(res.n_candidates),
        "s_per_episode_per_core": s,
        "episodes_per_hour_per_core": 3600.0 / s,
        "generate_s_median": float(np.median(gen)),
        "execute_s_median": float(np.median(np.array(total) - np.array(gen))),
        "executed_control_steps_median": float(np.median(steps)),
    }
    if args.json:
        print(json.dumps({**out, "provenance": provenance()}, indent=2))
        return
    print(
        f"oracle: {s:.1f} s per episode per core ({3600.0 / s:.0f} episodes/h/core), "
        f"generate {out['generate_s_median']:.1f} s, execute {out['execute_s_median']:.1f} s, "
        f"{out['executed_control_steps_median']:.0f} control steps executed per episode"
    )


if __name__ == "__main__":
    main()
