"""The training loop: early stopping on validation, best weights kept, history."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ambit_lab.learn import (
    Regressor,
    RegressorCfg,
    StrategyDataset,
    TrainCfg,
    train_model,
    train_on_dataset,
)
from ambit_lab.learn.train import evaluate


def test_early_stopping_keeps_the_best_validation_epoch(
    tiny: tuple[np.ndarray, np.ndarray],
) -> None:
    """With validation data unrelated to the training data the validation loss stops
    improving: training stops after ``patience`` epochs and the model holds the weights of the
    best validation epoch."""
    import torch

    x, c = tiny
    rng = np.random.default_rng(0)
    xv = rng.normal(size=x.shape).astype(np.float32)
    model = Regressor(128, 201, RegressorCfg(hidden=64, layers=2))
    res = train_model(
        model, x, c, xv, c, TrainCfg(max_epochs=500, batch_size=16, lr=3e-3, patience=5)
    )
    assert res.stopped_early
    assert len(res.history) == res.best_epoch + 1 + 5
    best = min(e.val_loss for e in res.history)
    assert res.best_val_loss == pytest.approx(best)
    assert evaluate(model, torch.tensor(xv), torch.tensor(c), seed=1) == pytest.approx(best)


def test_without_validation_the_train_loss_is_watched(
    tiny: tuple[np.ndarray, np.ndarray],
) -> None:
    """No validation examples: the validation loss is reported as nan, training still runs."""
    x, c = tiny
    res = train_model(
        Regressor(128, 201, RegressorCfg(hidden=16, layers=1)), x, c, cfg=TrainCfg(max_epochs=3)
    )
    assert len(res.history) == 3 and math.isnan(res.best_val_loss)


def test_training_is_reproducible_for_a_seed(demo_dataset: StrategyDataset) -> None:
    """Two runs with the same seed give the same losses and weights."""
    cfg = TrainCfg(max_epochs=2, batch_size=512, seed=7)
    a, ra = train_on_dataset(demo_dataset, "regressor", model_cfg={"hidden": 16}, cfg=cfg)
    b, rb = train_on_dataset(demo_dataset, "regressor", model_cfg={"hidden": 16}, cfg=cfg)
    assert [e.train_loss for e in ra.history] == [e.train_loss for e in rb.history]
    for k in a.state_dict:
        assert np.array_equal(a.state_dict[k].numpy(), b.state_dict[k].numpy())
