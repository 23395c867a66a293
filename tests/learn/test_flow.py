"""The conditional affine-coupling flow (zuko RealNVP)."""

from __future__ import annotations

import numpy as np
import torch

from ambit_lab.learn import CouplingFlow, FlowCfg, TrainCfg, train_model
from tests.learn.conftest import sample_error

SMALL = FlowCfg(hidden=64, transforms=4)


def test_flow_overfits_a_tiny_set(tiny: tuple[np.ndarray, np.ndarray]) -> None:
    """On 16 examples the negative log-likelihood falls by more than 2 nats per dimension
    (it is not a positive loss, so "10x" does not apply) and samples land 5x closer to the
    examples' codes."""
    x, c = tiny
    model = CouplingFlow(128, 201, SMALL)
    before = sample_error(model, x, c)
    res = train_model(model, x, c, cfg=TrainCfg(max_epochs=250, batch_size=16, lr=3e-3))
    assert res.history[0].train_loss - res.history[-1].train_loss > 2.0 * 128
    assert sample_error(model, x, c) < before / 5


def test_samples_invert_the_flow(tiny: tuple[np.ndarray, np.ndarray]) -> None:
    """A sample pushed forward through the flow returns the noise it came from."""
    c = torch.tensor(tiny[1][:2])
    model = CouplingFlow(128, 201, SMALL).eval()
    g = torch.Generator().manual_seed(0)
    with torch.no_grad():
        x = model.sample(c, 3, g)
        eps = torch.randn((6, 128), generator=torch.Generator().manual_seed(0))
        back = model.flow(c.repeat_interleave(3, dim=0)).transform(x.reshape(6, 128))
    assert x.shape == (2, 3, 128)
    torch.testing.assert_close(back, eps, atol=1e-4, rtol=1e-4)


def test_log_prob_is_finite(tiny: tuple[np.ndarray, np.ndarray]) -> None:
    """The density of training codes is finite before training."""
    x, c = (torch.tensor(a) for a in tiny)
    lp = CouplingFlow(128, 201, SMALL).log_prob(x, c)
    assert lp.shape == (16,) and torch.all(torch.isfinite(lp))
