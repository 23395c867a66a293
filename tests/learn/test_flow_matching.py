"""The conditional flow-matching sampler."""

from __future__ import annotations

import numpy as np
import torch

from ambit_lab.learn import FlowMatching, FlowMatchingCfg, TrainCfg, train_model
from tests.learn.conftest import sample_error


def test_flow_matching_overfits_a_tiny_set(tiny: tuple[np.ndarray, np.ndarray]) -> None:
    """On 16 examples the flow-matching loss falls by more than 10x and 8 midpoint steps carry
    noise to within a tenth of the untrained distance of the examples' codes."""
    x, c = tiny
    model = FlowMatching(128, 201, FlowMatchingCfg(hidden=64, layers=2))
    before = sample_error(model, x, c)
    res = train_model(model, x, c, cfg=TrainCfg(max_epochs=300, batch_size=16, lr=3e-3))
    assert res.history[-1].train_loss < res.history[0].train_loss / 10
    assert sample_error(model, x, c) < before / 10


def test_velocity_prediction_loss_decreases(tiny: tuple[np.ndarray, np.ndarray]) -> None:
    """The velocity-regression form trains too (more slowly: the loss decreases)."""
    x, c = tiny
    model = FlowMatching(128, 201, FlowMatchingCfg(hidden=64, layers=2, prediction="velocity"))
    res = train_model(model, x, c, cfg=TrainCfg(max_epochs=60, batch_size=16, lr=3e-3))
    assert res.history[-1].train_loss < 0.8 * res.history[0].train_loss


def test_sampling_is_deterministic_and_uses_n_steps(tiny: tuple[np.ndarray, np.ndarray]) -> None:
    """The same seed gives the same samples; one step differs from eight."""
    c = torch.tensor(tiny[1][:2])
    model = FlowMatching(128, 201, FlowMatchingCfg(hidden=32, layers=1)).eval()
    with torch.no_grad():
        a = model.sample(c, 4, torch.Generator().manual_seed(1))
        b = model.sample(c, 4, torch.Generator().manual_seed(1))
        one = FlowMatching(128, 201, FlowMatchingCfg(hidden=32, layers=1, n_steps=1))
        one.load_state_dict(model.state_dict())
        d = one.sample(c, 4, torch.Generator().manual_seed(1))
    assert a.shape == (2, 4, 128)
    assert torch.equal(a, b) and not torch.allclose(a, d)
