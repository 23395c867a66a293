"""The sampler: conditions, K decoded plans, determinism, Strategy objects."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ambit_lab.codec import CodecInputError
from ambit_lab.control.strategy import Strategy
from ambit_lab.learn import Sampler, load_checkpoint
from ambit_lab.oracle.dataset import read_episode
from ambit_lab.tasks import Task, task_from_dict
from tests.learn.conftest import DEMO


def _task() -> Task:
    return task_from_dict(read_episode(DEMO / "episodes" / "ep_000007.npz").meta["task"])


def test_sampling_is_deterministic_for_a_seed(small_ckpt: Path) -> None:
    """The same seed gives the same 16 plans, another seed other plans."""
    s = Sampler(load_checkpoint(small_ckpt))
    task = _task()
    a, b, c = (s.sample(task, 16, seed=k) for k in (5, 5, 6))
    np.testing.assert_array_equal(a.z_dev, b.z_dev)
    assert not np.allclose(a.z_dev, c.z_dev)


def test_sixteen_plans_over_the_remaining_window(small_ckpt: Path) -> None:
    """K plans of (N, 8) deviations on the 50 ms grid of [t0, T]; decoding matches the codec."""
    s = Sampler(load_checkpoint(small_ckpt))
    task = _task()
    batch = s.sample(task, 16, t0_s=1.0, seed=0)
    n = int(np.floor((task.duration_s - 1.0) / 0.05 + 1e-9)) + 1
    assert batch.z_dev.shape == (16, n, 8) and len(batch.t_s) == n
    assert batch.t_s[0] == 1.0
    np.testing.assert_allclose(batch.z_dev, s.strategy_codec.decode(batch.codes, n), atol=1e-12)
    strategies = s.strategies(batch)
    assert len(strategies) == 16 and isinstance(strategies[0], Strategy)
    np.testing.assert_allclose(strategies[0].t_s, batch.t_s)


def test_condition_uses_the_body_state_at_t0(small_ckpt: Path) -> None:
    """The body deviation given at t0 enters the condition (its last 8 numbers)."""
    s = Sampler(load_checkpoint(small_ckpt))
    body = np.linspace(-0.01, 0.01, 8)
    np.testing.assert_allclose(s.condition(_task(), 0.5, body)[193:], body)


def test_features_per_sample(small_ckpt: Path) -> None:
    """Every sample gets the strategy-space features, finite where defined."""
    s = Sampler(load_checkpoint(small_ckpt))
    batch = s.sample(_task(), 4)
    feats = s.features(batch)
    assert all(v.shape == (4,) for v in feats.values())
    assert np.all(np.isfinite(feats["peak_pelvis_translation_m"]))


def test_too_short_remaining_window_is_refused(small_ckpt: Path) -> None:
    """Less than 16 samples left (0.75 s): the codec says the window is too short."""
    s = Sampler(load_checkpoint(small_ckpt))
    task = _task()
    with pytest.raises(CodecInputError, match="cannot carry 16"):
        s.sample(task, 4, t0_s=task.duration_s - 0.5)
