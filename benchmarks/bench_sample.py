"""Sampler benchmark: 16 CVAE samples decoded to body plans, on one core.

Times, on the shipped R1 CVAE (``data/models/r1_cvae_demo.pt``, or ``--ckpt``) and a forward
reach of 4 s at t0 = 0 (81 samples per plan):

- ``ms_16_samples_median``: draw 16 codes under a fixed condition and decode them to deviation
  windows (16, 81, 8) (normalisation undone, one DCT matrix product). Goal: at most 2 ms.
- ``condition_ms_median``: build the condition of the task (hand targets, their DCT).
- ``strategies_ms_median``: turn the 16 decoded windows into ``Strategy`` objects (their
  cubic splines fitted as one batch), for the consumers that need them.
- ``ms_16_samples_to_strategies_median``: both of the above in one call (sample, decode,
  ``Strategy`` objects).

    .venv/bin/python benchmarks/bench_sample.py [--json] [--repeats N] [--ckpt PATH]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import torch

from ambit_lab.learn import Sampler, load_checkpoint
from ambit_lab.provenance import REPO, provenance
from ambit_lab.tasks import Task
from ambit_lab.tasks.trajectory import HandTrajectory
from ambit_lab.timing import time_calls

K = 16
DEFAULT_CKPT = REPO / "data" / "models" / "r1_cvae_demo.pt"


def _task() -> Task:
    def hand(dy: float) -> HandTrajectory:
        return HandTrajectory(
            t_s=[0.0, 2.0],
            p_rel_m=[[0.0, 0.0, 0.0], [0.3, dy, -0.15]],
            quat_rel_wxyz=[[1.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]],
            hold_s=[0.0, 1.0],
        )

    return Task(family="forward_reach", duration_s=4.0, left=hand(0.02), right=hand(-0.02))


def _ms(figures: dict[str, float]) -> float:
    return figures["median_us"] / 1e3


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print JSON")
    parser.add_argument("--repeats", type=int, default=500, help="timed calls per figure")
    parser.add_argument("--ckpt", type=Path, default=DEFAULT_CKPT, help="checkpoint")
    args = parser.parse_args()
    torch.set_num_threads(1)

    sampler = Sampler(load_checkpoint(args.ckpt))
    task = _task()
    c = sampler.condition(task)
    n = len(sampler.sample(task, K).t_s)
    state = {"seed": 0}

    def sample_and_decode() -> None:
        state["seed"] += 1
        sampler.decode(sampler.sample_codes(c, K, state["seed"]), n)

    def sample_to_strategies() -> None:
        state["seed"] += 1
        z = sampler.decode(sampler.sample_codes(c, K, state["seed"]), n)
        sampler.strategy_codec.to_strategies(z, batch.t_s, sampler.home)

    batch = sampler.sample(task, K)
    t_sample = time_calls(sample_and_decode, args.repeats)
    t_full = time_calls(sample_to_strategies, args.repeats)
    t_cond = time_calls(lambda: sampler.condition(task), args.repeats)
    t_strat = time_calls(lambda: sampler.strategies(batch), args.repeats)
    figures = {
        "checkpoint": str(args.ckpt),
        "kind": sampler.ckpt.kind,
        "k": K,
        "samples_per_plan": n,
        "ms_16_samples_median": _ms(t_sample),
        "ms_16_samples_p99": t_sample["p99_us"] / 1e3,
        "condition_ms_median": _ms(t_cond),
        "strategies_ms_median": _ms(t_strat),
        "ms_16_samples_to_strategies_median": _ms(t_full),
        "goal_ms_16_samples": 2.0,
        "threads": torch.get_num_threads(),
        "provenance": provenance(),
    }
    if args.json:
        print(json.dumps(figures, indent=2))
        return
    print(f"{K} samples from {figures['kind']} ({args.ckpt.name}), {n} samples per plan, 1 core")
    print(f"  sample + decode   median {figures['ms_16_samples_median']:.3f} ms (goal <= 2 ms)")
    print(f"  condition         median {figures['condition_ms_median']:.3f} ms")
    print(f"  16 Strategy objs  median {figures['strategies_ms_median']:.3f} ms")
    print(f"  all three         median {figures['ms_16_samples_to_strategies_median']:.3f} ms")


if __name__ == "__main__":
    main()
