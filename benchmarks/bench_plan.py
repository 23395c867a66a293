"""Planner benchmark: the wall time of one replan, and of one B4 re-optimisation, on one core.

- ``plan_ms_median`` / ``plan_ms_p95``: one replan of the receding-horizon runtime (K = 16
  samples from the shipped R1 CVAE or ``--ckpt``, strategy-space filters, cost, verification of
  up to 6 in cost order, commitment), measured on every replan of closed-loop runs (zero
  latency, soft execution, full dynamics) over the tasks of the shipped demo data
  (``data/r1_demo``), each planned from the state measured there. Goal: at most 50 ms.
  Per stage: ``stage_ms_median`` (sample, filter, cost, verify); ``verified_mean`` (passes run
  per replan) and ``verify_ms_per_step_median`` (one 10 ms step of the arms-only pass).
- ``b4_s_median``: one B4 re-optimisation (16 kinematic soft-mode tracks of the whole task,
  filter, cost), on the first ``--b4-tasks`` demo tasks. Goal: at most 1.0 s.

    .venv/bin/python benchmarks/bench_plan.py [--json] [--ckpt PATH] [--b4-tasks N]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np
import torch

from ambit_lab.control import hand_references
from ambit_lab.learn import Sampler
from ambit_lab.model import load_robot
from ambit_lab.oracle.dataset import load_dataset
from ambit_lab.planner import Runtime, RuntimeCfg, Selector
from ambit_lab.planner.baselines.b4 import B4
from ambit_lab.provenance import REPO, provenance
from ambit_lab.tasks import task_from_dict

DEFAULT_CKPT = REPO / "data" / "models" / "r1_cvae_demo.pt"
DEMO = REPO / "data" / "r1_demo"


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print JSON")
    parser.add_argument("--ckpt", type=Path, default=DEFAULT_CKPT, help="checkpoint")
    parser.add_argument("--b4-tasks", type=int, default=3, help="tasks timed for B4")
    args = parser.parse_args()
    torch.set_num_threads(1)
    robot = load_robot("r1")
    _, episodes = load_dataset(DEMO)
    tasks = [task_from_dict(ep.meta["task"]) for ep in episodes.values()]
    selector = Selector(robot, Sampler.from_path(args.ckpt))
    runtime = Runtime(robot, selector, RuntimeCfg())
    hands = hand_references(robot, tasks[0], tasks[0].control_times_s(0.01), robot.q_home)
    selector.plan(tasks[0], hands, 0.0, robot.q_home)  # torch and caches warm
    totals: list[float] = []
    verified: list[int] = []
    per_step: list[float] = []
    stages: dict[str, list[float]] = {s: [] for s in ("sample", "filter", "cost", "verify")}
    for task in tasks:
        res = runtime.run(task)
        for e in res.events:
            t = e.selection.timings_ms
            totals.append(t["total"])
            for s in stages:
                stages[s].append(t[s])
            verified.append(len(e.selection.verdicts))
            steps = sum(v.steps + 1 for _, v in e.selection.verdicts)
            if steps:
                per_step.append(t["verify"] / steps)
    b4 = B4(robot)
    b4_s = [b4.plan(task, seed=0).wall_s for task in tasks[: args.b4_tasks]]
    figures: dict[str, Any] = {
        "checkpoint": str(args.ckpt),
        "tasks": len(tasks),
        "plans": len(totals),
        "plan_ms_median": float(np.median(totals)),
        "plan_ms_p95": float(np.percentile(totals, 95)),
        "stage_ms_median": {s: float(np.median(v)) for s, v in stages.items()},
        "verified_mean": float(np.mean(verified)),
        "verify_ms_per_step_median": float(np.median(per_step)),
        "b4_s_median": float(np.median(b4_s)),
        "b4_tasks": len(b4_s),
        "goals": {"plan_ms_median": 50.0, "b4_s_median": 1.0},
        "provenance": provenance(torch_threads=1),
    }
    if args.json:
        print(json.dumps(figures, indent=2))
        return
    print(
        f"one replan (K = 16, {len(totals)} replans on {len(tasks)} demo tasks): median "
        f"{figures['plan_ms_median']:.1f} ms, p95 {figures['plan_ms_p95']:.1f} ms (goal 50 ms)"
    )
    stage = figures["stage_ms_median"]
    print("  stages (median ms): " + ", ".join(f"{s} {v:.1f}" for s, v in stage.items()))
    print(
        f"  passes per replan {figures['verified_mean']:.2f}, "
        f"{figures['verify_ms_per_step_median']:.3f} ms per pass step"
    )
    print(f"one B4 re-optimisation: median {figures['b4_s_median']:.2f} s (goal 1.0 s)")


if __name__ == "__main__":
    main()
