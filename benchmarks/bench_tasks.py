"""Task-suite benchmark: sampling a task at 100 Hz, and making a 3000-episode main shard.

Prints the median wall time of: ``Task.sample`` over the 100 Hz grid of the whole duration, per
family; ``Task.targets_world`` on the same grid; ``make_shard`` for the main shard (3000
episodes); and writing and reading it back (with hash checks). ``--json`` prints JSON instead.

    .venv/bin/python benchmarks/bench_tasks.py [--json] [--repeats N] [--shard-repeats M]
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from collections.abc import Callable

import numpy as np

from ambit_lab.tasks import (
    FAMILY_NAMES,
    make_shard,
    read_shard,
    sample_task,
    shard_spec,
    write_shard,
)

DT_S = 0.01  # control period [s] (100 Hz)


def _median_s(fn: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print JSON")
    parser.add_argument("--repeats", type=int, default=200, help="repeats per sampling figure")
    parser.add_argument("--shard-repeats", type=int, default=3, help="repeats of the shard")
    args = parser.parse_args()

    spec = shard_spec("main")
    rng = np.random.default_rng(0)
    T0 = np.eye(4)
    sample_ms: dict[str, float] = {}
    world_ms: dict[str, float] = {}
    for family in FAMILY_NAMES:
        task = sample_task(spec.cfg, family, rng)
        t = task.control_times_s(DT_S)
        sample_ms[family] = 1e3 * _median_s(lambda: task.sample(t), args.repeats)  # noqa: B023
        world_ms[family] = 1e3 * _median_s(
            lambda: task.targets_world(T0, T0, t),  # noqa: B023
            args.repeats,
        )

    shards = []
    make_s = _median_s(
        lambda: shards.append(make_shard("r1", spec.cfg, 0, spec.count)), args.shard_repeats
    )
    with tempfile.TemporaryDirectory() as d:
        write_s = _median_s(lambda: write_shard(shards[0], d), args.shard_repeats)
        read_s = _median_s(lambda: read_shard(d), args.shard_repeats)

    figures = {
        "sample_100hz_ms": sample_ms,
        "targets_world_100hz_ms": world_ms,
        "make_main_shard_s": make_s,
        "main_shard_count": spec.count,
        "write_shard_s": write_s,
        "read_shard_s": read_s,
    }
    if args.json:
        print(json.dumps(figures, indent=2))
        return
    print(f"median over {args.repeats} runs, one task's whole duration at 100 Hz:")
    for family in FAMILY_NAMES:
        print(
            f"  {family:14s} sample {sample_ms[family]:6.3f} ms   "
            f"targets_world {world_ms[family]:6.3f} ms"
        )
    print(f"median over {args.shard_repeats} runs, main shard ({spec.count} episodes):")
    print(f"  make {make_s:.3f} s   write {write_s:.3f} s   read + verify {read_s:.3f} s")


if __name__ == "__main__":
    main()
