"""Windows at replan times."""

from __future__ import annotations

import numpy as np
import pytest

from ambit_lab.codec import CodecInputError, WindowCfg, replan_times, window_start, window_times


def test_replan_times_every_half_second_with_a_second_left() -> None:
    """Replan times are 0, 0.5, ... while at least 1 s remains."""
    np.testing.assert_allclose(replan_times(4.1), [0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0])
    np.testing.assert_allclose(replan_times(3.0), [0.0, 0.5, 1.0, 1.5, 2.0])
    assert len(replan_times(3.0, WindowCfg(min_remaining_s=2.5))) == 2


def test_window_times_match_the_strategy_grid() -> None:
    """A window from a replan time is the tail of the 50 ms strategy grid of the episode."""
    T = 4.1
    grid = 0.05 * np.arange(int(np.floor(T / 0.05 + 1e-9)) + 1)
    for t0 in replan_times(T):
        w = window_times(T, float(t0))
        i0 = window_start(grid, float(t0))
        np.testing.assert_allclose(w, grid[i0:], atol=1e-9)


def test_window_outside_the_episode_is_refused() -> None:
    """t0 must lie in [0, T)."""
    with pytest.raises(CodecInputError, match="t0_s"):
        window_times(4.0, 4.0)
