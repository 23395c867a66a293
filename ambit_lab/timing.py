"""Timing helpers for the benchmarks: medians and tails of repeated calls."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np


def summarize_us(samples_s: np.ndarray) -> dict[str, float]:
    """Median / p99 / mean [us] of wall-time samples given in seconds."""
    us = np.asarray(samples_s) * 1e6
    return {
        "median_us": float(np.median(us)),
        "p99_us": float(np.percentile(us, 99)),
        "mean_us": float(np.mean(us)),
        "n": len(us),
    }


def time_calls(fn: Callable[[], object], n: int, warmup: int = 20) -> dict[str, float]:
    """Call ``fn`` ``n`` times after a warm-up; return median / p99 / mean wall time [us]."""
    for _ in range(warmup):
        fn()
    samples = np.empty(n)
    for i in range(n):
        t0 = time.perf_counter()
        fn()
        samples[i] = time.perf_counter() - t0
    return summarize_us(samples)
