"""The strategy codec on real oracle strategies: round trip, the Strategy it decodes to, and
that the diff-IK QP follows a decoded strategy in every mode."""

from __future__ import annotations

import numpy as np
import pytest

from ambit_lab.codec import (
    CodecInputError,
    HomeFrame,
    StrategyCodec,
    roundtrip_errors,
    sample_errors,
)
from ambit_lab.control.strategy import Strategy
from ambit_lab.control.track import track
from ambit_lab.model import Robot
from ambit_lab.oracle.episode import EpisodeResult
from ambit_lab.tasks import task_from_dict


def _valid(ep: EpisodeResult) -> np.ndarray:
    return np.flatnonzero(ep.valid[:, 1])


def test_round_trip_on_oracle_strategy_is_within_a_few_mm(demo_episode: EpisodeResult) -> None:
    """A valid oracle strategy survives 16 DCT coefficients: worst sample within 5 mm, 1 deg
    (pelvis) and 1 deg (waist)."""
    codec = StrategyCodec()
    for k in _valid(demo_episode)[:5]:
        z = demo_episode.z_dev[k]
        e = sample_errors(z, codec.decode(codec.encode(z), len(z)))
        assert e[:, 0].max() < 5e-3
        assert np.degrees(e[:, 1].max()) < 1.0
        assert np.degrees(e[:, 2].max()) < 1.0


def test_roundtrip_errors_reports_mm_and_degrees(demo_episode: EpisodeResult) -> None:
    """The round-trip report pools samples and windows, in mm and degrees."""
    windows = [demo_episode.z_dev[k] for k in _valid(demo_episode)]
    rep = roundtrip_errors(windows)
    assert rep.n_windows == len(windows)
    assert rep.n_samples == sum(len(w) for w in windows)
    assert 0 <= rep.pelvis_pos_mm["median"] <= rep.pelvis_pos_mm["p95"] <= 5.0
    assert rep.worst_per_window["pelvis_pos_mm"]["max"] == pytest.approx(rep.pelvis_pos_mm["max"])


def test_code_has_128_numbers(demo_episode: EpisodeResult) -> None:
    """8 coordinates x 16 coefficients, for a whole batch at once."""
    codes = StrategyCodec().encode(demo_episode.z_dev[:4])
    assert codes.shape == (4, 128)


@pytest.mark.slow
def test_decoded_strategy_is_followed_by_the_qp_in_every_mode(
    r1: Robot, r1_home: HomeFrame, demo_episode: EpisodeResult
) -> None:
    """The diff-IK QP accepts a decoded strategy in soft, hard and arms-only mode: every step
    solves (status 1) and the states stay finite."""
    codec = StrategyCodec()
    k = _valid(demo_episode)[3]
    z = codec.decode(codec.encode(demo_episode.z_dev[k]), len(demo_episode.t_s))
    (strategy,) = codec.to_strategies(z[None], demo_episode.t_s, r1_home)
    task = task_from_dict(demo_episode.meta["task"])
    for mode in ("soft", "hard", "arms_only"):
        run = track(r1, task, mode, strategy=strategy)
        assert np.all(run.status == 1), mode
        assert np.all(np.isfinite(run.q)), mode
        assert np.all(np.isfinite(run.err_pos_m)), mode


def test_batched_strategies_interpolate_like_the_regular_constructor(
    r1_home: HomeFrame,
) -> None:
    """Strategies built as one batch give the same poses, twists and waist rates as
    ``Strategy(...)`` one at a time, between and beyond the samples."""
    rng = np.random.default_rng(0)
    t = 1.0 + 0.05 * np.arange(41)
    z = np.cumsum(rng.normal(0.0, 0.004, (5, 41, 8)), axis=1)
    fast = StrategyCodec().to_strategies(z, t, r1_home)
    tq = np.linspace(0.9, 3.2, 301)
    for s, zk in zip(fast, z, strict=True):
        ref = Strategy(t, zk, r1_home.p_world_pelvis_home_m, r1_home.R_world_pelvis_home,
                       r1_home.waist_home_rad)  # fmt: skip
        a, b = s.sample(tq), ref.sample(tq)
        np.testing.assert_allclose(a.T_world_pelvis, b.T_world_pelvis, atol=1e-12)
        np.testing.assert_allclose(a.twist_world, b.twist_world, atol=1e-10)
        np.testing.assert_allclose(a.waist_radps, b.waist_radps, atol=1e-10)
        assert s.to_dict() == ref.to_dict()


def test_non_uniform_grid_and_bad_input(r1_home: HomeFrame) -> None:
    """A non-uniform grid still gives strategies (through the regular constructor); non-finite
    or misshapen windows are refused."""
    t = np.array([0.0, 0.05, 0.15, 0.2])
    (s,) = StrategyCodec().to_strategies(np.zeros((1, 4, 8)), t, r1_home)
    np.testing.assert_allclose(s.t_s, t)
    with pytest.raises(CodecInputError, match="non-finite"):
        StrategyCodec().to_strategies(np.full((1, 4, 8), np.nan), t, r1_home)
    with pytest.raises(CodecInputError, match="z_dev"):
        StrategyCodec().to_strategies(np.zeros((1, 5, 8)), t, r1_home)


def test_strategy_dicts_equal_strategy_to_dict(r1_home: HomeFrame) -> None:
    """The dicts `ambit sample` prints are ``Strategy.to_dict()`` of the decoded strategies,
    and load back as strategies."""
    from ambit_lab.control.strategy import N_COORDS

    assert N_COORDS == 8
    rng = np.random.default_rng(1)
    t = 0.05 * np.arange(30)
    z = rng.normal(0.0, 0.01, (3, 30, 8))
    codec = StrategyCodec()
    dicts = codec.to_dicts(z, t, r1_home)
    for d, s in zip(dicts, codec.to_strategies(z, t, r1_home), strict=True):
        assert d == s.to_dict()
        np.testing.assert_array_equal(Strategy.from_dict(d).z_dev, s.z_dev)
