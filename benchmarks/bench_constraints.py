"""Constraint-filter benchmark: a fan of 41 strategies x 100 samples against four constraints.

Prints the median and p99 wall time of ``ConstraintSet.filter`` on the strategies (stacking
their samples included), of ``body_samples`` alone, and of ``check_samples`` on samples already
stacked; the four constraints are a keep-out box, a torso obstacle, a waist range and a forbidden
forward lean (the E3 shifts with a strategy-space check). Goal: well under 1 ms per fan.

    .venv/bin/python benchmarks/bench_constraints.py [--json] [--repeats N]
"""

from __future__ import annotations

import argparse
import json

import numpy as np
import pinocchio as pin

from ambit_lab.control import STRATEGY_DT_S, Strategy
from ambit_lab.planner import (
    ConstraintSet,
    ForbiddenLean,
    PelvisKeepOutBox,
    TorsoObstacle,
    WaistRange,
    body_samples,
)
from ambit_lab.timing import time_calls

K, N = 41, 100  # strategies per fan, samples per strategy (5 s at 50 ms)


def _fan(seed: int = 0) -> list[Strategy]:
    rng = np.random.default_rng(seed)
    t = STRATEGY_DT_S * np.arange(N)
    R_home = pin.exp3(np.array([0.0, 0.03, 0.0]))
    fan = []
    for _ in range(K):
        z = np.cumsum(rng.normal(0.0, 0.004, (N, 8)), axis=0)
        z[0] = 0.0
        fan.append(Strategy(t, z, np.array([0.0, 0.0, 0.7]), R_home, np.zeros(2)))
    return fan


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print JSON")
    parser.add_argument("--repeats", type=int, default=500, help="timed calls per figure")
    args = parser.parse_args()

    cs = ConstraintSet(
        (
            PelvisKeepOutBox(center_m=(0.35, 0.0, 0.7), size_m=(0.2, 0.6, 0.6)),
            TorsoObstacle(z_max_m=0.72),
            WaistRange(lo_rad=(-0.2, -0.1), hi_rad=(0.2, 0.1)),
            ForbiddenLean(max_deg=5.0),
        )
    )
    fan = _fan()
    samples = body_samples(fan)
    figures = {
        "fan": {"strategies": K, "samples": N, "constraints": len(cs)},
        "kept": int(cs.filter(fan).sum()),
        "filter_us": time_calls(lambda: cs.filter(fan), args.repeats),
        "body_samples_us": time_calls(lambda: body_samples(fan), args.repeats),
        "check_samples_us": time_calls(lambda: cs.check_samples(*samples), args.repeats),
    }
    if args.json:
        print(json.dumps(figures, indent=2))
        return
    print(f"fan of {K} strategies x {N} samples, {len(cs)} constraints ({figures['kept']} kept)")
    for key in ("filter_us", "body_samples_us", "check_samples_us"):
        f = figures[key]
        assert isinstance(f, dict)
        print(f"  {key[:-3]:14s} median {f['median_us']:8.1f} us   p99 {f['p99_us']:8.1f} us")


if __name__ == "__main__":
    main()
