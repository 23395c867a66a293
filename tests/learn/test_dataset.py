"""Training examples from the oracle data: windows at replan times, solvable episodes, splits
by episode, the shard check."""

from __future__ import annotations

import numpy as np
import pytest

from ambit_lab.codec import ConditionCfg, HomeFrame, replan_times
from ambit_lab.learn import (
    DatasetCfg,
    StrategyDataset,
    TrainingDataError,
    build_dataset,
    codec_roundtrip,
    find_shard,
)
from ambit_lab.oracle.dataset import read_episode, read_manifest
from ambit_lab.tasks import make_shard, shard_spec, write_shard
from tests.learn.conftest import DEMO


def test_examples_at_every_replan_time_of_every_valid_candidate(
    demo_dataset: StrategyDataset,
) -> None:
    """Each episode contributes (valid candidates at mild) x (replan times) examples."""
    for ep in (0, 8, 19):
        r = read_episode(DEMO / "episodes" / f"ep_{ep:06d}.npz")
        n_valid = int(r.valid[:, 1].sum())
        n_t0 = len(replan_times(float(r.meta["task"]["duration_s"])))
        assert int((demo_dataset.episode == ep).sum()) == n_valid * n_t0
    assert demo_dataset.x.shape[1] == 128 and demo_dataset.c.shape[1] == 201


def test_only_solvable_episodes_are_used(demo_dataset: StrategyDataset) -> None:
    """Episode 1 has no candidate valid at mild: it is in no split."""
    split = demo_dataset.split
    assert 1 not in (*split.train, *split.val, *split.test)
    assert 1 not in demo_dataset.episode


def test_splits_share_no_episode(demo_dataset: StrategyDataset) -> None:
    """No episode, hence no window of it, is in two splits."""
    masks = [demo_dataset.mask(s) for s in ("train", "val", "test")]
    assert np.all(sum(m.astype(int) for m in masks) == 1)
    eps = [set(demo_dataset.episode[m]) for m in masks]
    assert not (eps[0] & eps[1]) and not (eps[0] & eps[2]) and not (eps[1] & eps[2])


def test_window_codes_are_of_the_remaining_window(demo_dataset: StrategyDataset) -> None:
    """Later replan times have shorter windows and a smaller remaining duration."""
    m = demo_dataset.episode == 0
    t0, n, rem = demo_dataset.t0_s[m], demo_dataset.n_samples[m], demo_dataset.c[m, 192]
    order = np.argsort(t0)
    assert np.all(np.diff(n[order]) <= 0)
    np.testing.assert_allclose(rem + t0, rem[0] + t0[0], atol=1e-5)


def test_no_preview_flag_changes_only_the_hand_block(
    r1_home: HomeFrame, demo_dataset: StrategyDataset
) -> None:
    """The no-preview data set has the same codes; its conditions differ only in the hand
    block, which holds constant trajectories (DC coefficients only)."""
    np_set = build_dataset(DEMO, r1_home, DatasetCfg(condition=ConditionCfg(preview=False)))
    np.testing.assert_array_equal(np_set.x, demo_dataset.x)
    np.testing.assert_array_equal(np_set.c[:, 192:], demo_dataset.c[:, 192:])
    assert not np.allclose(np_set.c[:, :192], demo_dataset.c[:, :192])
    hands = np_set.c[:, :192].reshape(-1, 12, 16)
    np.testing.assert_allclose(hands[..., 1:], 0.0, atol=1e-5)  # constant: DC only


def test_dataset_for_another_robot_is_refused(r1_home: HomeFrame) -> None:
    """The demo data is for the R1: a G1 home frame is refused, naming both robots."""
    g1 = HomeFrame.from_dict({**r1_home.to_dict(), "robot": "g1"})
    with pytest.raises(TrainingDataError, match="'r1', not 'g1'"):
        build_dataset(DEMO, g1)


@pytest.mark.slow
def test_regenerated_shard_is_found_and_gives_the_same_examples(
    tmp_path, r1_home: HomeFrame, demo_dataset: StrategyDataset
) -> None:
    """The manifest's shard, regenerated deterministically, matches the manifest's hash; its
    tasks give the same examples as the tasks stored in the episodes."""
    manifest = read_manifest(DEMO)
    spec = shard_spec(manifest["shard_kind"])
    shard = make_shard(manifest["robot"], spec.cfg, manifest["shard_seed"], spec.count)
    assert shard.content_sha256 == manifest["shard_sha256"]
    write_shard(shard, tmp_path / "shard")
    found = find_shard(DEMO, tmp_path / "shard")
    assert found is not None
    with_shard = build_dataset(DEMO, r1_home, shard=found)
    np.testing.assert_allclose(with_shard.c, demo_dataset.c, atol=1e-6)
    assert with_shard.dataset_id == demo_dataset.dataset_id


def test_missing_shard_folder_is_an_error(tmp_path) -> None:
    """An explicit --shard that does not exist is refused."""
    with pytest.raises(TrainingDataError, match="no such shard"):
        find_shard(DEMO, tmp_path / "nowhere")


def test_codec_roundtrip_on_demo_data_is_sub_millimetre_in_median() -> None:
    """The codec's round trip on the demo's valid oracle strategies: median under 1 mm and
    0.1 deg, p95 under 3 mm and 1 deg; whole-episode windows are the t0 = 0 subset."""
    rep = codec_roundtrip(DEMO)
    w = rep["windows_at_every_replan_time"]
    assert w["pelvis_pos_mm"]["median"] < 1.0 and w["pelvis_pos_mm"]["p95"] < 3.0
    assert w["pelvis_rot_deg"]["median"] < 0.1 and w["pelvis_rot_deg"]["p95"] < 1.0
    assert w["waist_deg"]["median"] < 0.1 and w["waist_deg"]["p95"] < 1.0
    assert rep["whole_episode_windows"]["n_windows"] < w["n_windows"]
