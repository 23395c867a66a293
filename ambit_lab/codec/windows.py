"""Windows at replan times: the remaining part [t0, T] of an episode on the 50 ms grid.

The runtime replans every 0.5 s and conditions the model on the remaining window, so training
examples start at every replan time t0 = 0, 0.5, 1.0, ... as long as at least
``min_remaining_s`` remain (a window must carry the 16 DCT coefficients: N >= 16 samples).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ambit_lab.codec.exceptions import CodecInputError

WINDOW_DT_S = 0.05  # sample period of strategy and condition windows [s] (= STRATEGY_DT_S)
_EPS_S = 1e-9


@dataclass(frozen=True, kw_only=True)
class WindowCfg:
    """Where windows start and how short they may be."""

    replan_dt_s: float = 0.5  # interval between replan times [s] (paper Sec. IV-D)
    min_remaining_s: float = 1.0  # shortest remaining window [s] (21 samples at 50 ms)
    dt_s: float = WINDOW_DT_S  # sample period inside a window [s]

    def __post_init__(self) -> None:
        for name in ("replan_dt_s", "min_remaining_s", "dt_s"):
            if not getattr(self, name) > 0:
                raise CodecInputError(name, f"must be > 0, got {getattr(self, name)}")


def replan_times(duration_s: float, cfg: WindowCfg | None = None) -> np.ndarray:
    """Replan times t0 (M,) [s]: multiples of ``replan_dt_s`` with at least ``min_remaining_s``
    left before ``duration_s``."""
    cfg = cfg or WindowCfg()
    n = math.floor((duration_s - cfg.min_remaining_s) / cfg.replan_dt_s + _EPS_S) + 1
    return cfg.replan_dt_s * np.arange(max(n, 0), dtype=float)


def window_times(duration_s: float, t0_s: float, dt_s: float = WINDOW_DT_S) -> np.ndarray:
    """Sample times (N,) [s] of the window [t0, T]: ``t0 + k dt`` up to and including T (when
    on the grid). Raises :class:`CodecInputError` when t0 lies outside [0, T)."""
    if not 0.0 <= t0_s < duration_s:
        raise CodecInputError("t0_s", f"{t0_s} s is outside [0, {duration_s}) s")
    n = math.floor((duration_s - t0_s) / dt_s + _EPS_S) + 1
    return t0_s + dt_s * np.arange(n, dtype=float)


def window_start(t_s: np.ndarray, t0_s: float) -> int:
    """Index of the sample of a uniform grid ``t_s`` (N,) at ``t0_s`` (to 1e-6 s)."""
    i = int(np.searchsorted(t_s, t0_s - 1e-6))
    if i >= len(t_s) or abs(t_s[i] - t0_s) > 1e-6:
        raise CodecInputError("t0_s", f"{t0_s} s is not a sample time of the grid")
    return i


__all__ = ["WINDOW_DT_S", "WindowCfg", "replan_times", "window_start", "window_times"]
