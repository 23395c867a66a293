"""Checkpoints: round trip, weights_only loading, refusal of a mismatched checkpoint."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from ambit_lab.learn import (
    CheckpointError,
    CheckpointMismatchError,
    StrategyDataset,
    load_checkpoint,
    save_checkpoint,
)


def test_checkpoint_loads_with_weights_only(small_ckpt: Path) -> None:
    """The file holds only plain types and tensors: torch.load(weights_only=True) reads it."""
    payload = torch.load(small_ckpt, weights_only=True)
    for key in ("state_dict", "robot", "dims", "normalizer", "split", "provenance", "data"):
        assert key in payload
    assert payload["robot"] == "r1"
    assert payload["dims"] == {"strategy": 128, "condition": 201, "n_coeffs": 16}


def test_round_trip_keeps_weights_context_and_samples(
    small_ckpt: Path, demo_dataset: StrategyDataset, tmp_path: Path
) -> None:
    """Loaded, saved again and reloaded: the same weights, normaliser, split, data id and git
    revision, and the same samples for a seed."""
    a = load_checkpoint(small_ckpt)
    b = load_checkpoint(save_checkpoint(a, tmp_path / "again.pt"))
    for k, v in a.state_dict.items():
        assert torch.equal(v, b.state_dict[k])
    np.testing.assert_array_equal(a.x_normalizer.mean, b.x_normalizer.mean)
    assert a.split == b.split == demo_dataset.split
    assert a.data["id"] == b.data["id"] == demo_dataset.dataset_id
    assert "git_revision" in a.provenance
    c = torch.zeros((1, 201))
    sa = a.build_model().sample(c, 4, torch.Generator().manual_seed(0))
    sb = b.build_model().sample(c, 4, torch.Generator().manual_seed(0))
    assert torch.equal(sa, sb)


def test_checkpoint_for_another_robot_is_refused(small_ckpt: Path) -> None:
    """Asking for a G1 model with an R1 checkpoint names the field that differs."""
    with pytest.raises(CheckpointMismatchError, match="'robot' is 'r1', expected 'g1'"):
        load_checkpoint(small_ckpt, robot="g1")


def test_checkpoint_with_other_dimensions_is_refused(small_ckpt: Path) -> None:
    """Other condition dimensions, another model kind or the other preview setting are refused,
    each naming its field."""
    with pytest.raises(CheckpointMismatchError, match=r"dims\.condition"):
        load_checkpoint(small_ckpt, dims={"condition": 193})
    with pytest.raises(CheckpointMismatchError, match="'kind'"):
        load_checkpoint(small_ckpt, kind="flow")
    with pytest.raises(CheckpointMismatchError, match="preview"):
        load_checkpoint(small_ckpt, preview=False)


def test_tampered_robot_in_home_frame_is_refused(small_ckpt: Path, tmp_path: Path) -> None:
    """A checkpoint whose home frame belongs to another robot than its header is refused."""
    payload = torch.load(small_ckpt, weights_only=True)
    payload["home"]["robot"] = "g1"
    torch.save(payload, tmp_path / "bad.pt")
    with pytest.raises(CheckpointMismatchError, match=r"home\.robot"):
        load_checkpoint(tmp_path / "bad.pt")


def test_unreadable_file_is_a_checkpoint_error(tmp_path: Path) -> None:
    """A file that is not a checkpoint raises CheckpointError with the path."""
    (tmp_path / "junk.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match=r"junk\.pt"):
        load_checkpoint(tmp_path / "junk.pt")
    with pytest.raises(CheckpointError, match="no such"):
        load_checkpoint(tmp_path / "missing.pt")
