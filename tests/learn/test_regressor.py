"""The B2 regressor."""

from __future__ import annotations

import numpy as np
import torch

from ambit_lab.learn import Regressor, RegressorCfg, TrainCfg, train_model


def test_regressor_overfits_a_tiny_set(tiny: tuple[np.ndarray, np.ndarray]) -> None:
    """On 16 examples the mean squared error falls by more than 10x."""
    x, c = tiny
    model = Regressor(128, 201, RegressorCfg(hidden=64, layers=2))
    res = train_model(model, x, c, cfg=TrainCfg(max_epochs=200, batch_size=16, lr=3e-3))
    assert res.history[-1].train_loss < res.history[0].train_loss / 10


def test_regressor_samples_are_copies_of_its_prediction(
    tiny: tuple[np.ndarray, np.ndarray],
) -> None:
    """A deterministic model: its K samples are all the same code."""
    model = Regressor(128, 201, RegressorCfg(hidden=32, layers=1)).eval()
    s = model.sample(torch.tensor(tiny[1][:3]), 5)
    assert s.shape == (3, 5, 128)
    assert torch.equal(s[:, 0], s[:, 4])
