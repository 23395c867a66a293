"""The CVAE: min-over-5 reconstruction, overfitting a tiny set, sampling."""

from __future__ import annotations

import numpy as np
import torch

from ambit_lab.learn import Cvae, CvaeCfg, TrainCfg, train_model
from tests.learn.conftest import sample_error

SMALL = CvaeCfg(hidden=64, layers=2)


def test_min_over_5_loss_is_at_most_the_single_sample_loss(
    tiny: tuple[np.ndarray, np.ndarray],
) -> None:
    """For the same posterior samples, the min-over-5 reconstruction is at most the error of
    any one of them, hence at most the single-sample loss."""
    x, c = (torch.tensor(a) for a in tiny)
    model = Cvae(128, 201, SMALL)
    err, kl = model.reconstruction_errors(x, c, 5, torch.Generator().manual_seed(0))
    assert err.shape == (16, 5) and kl.shape == (16,)
    min5 = err.min(dim=1).values.mean()
    for j in range(5):
        assert min5 <= err[:, j].mean()
    assert torch.all(kl >= 0)


def test_loss_is_reconstruction_plus_beta_kl(tiny: tuple[np.ndarray, np.ndarray]) -> None:
    """The total loss is min-over-5 reconstruction + 1e-2 KL (the paper's beta)."""
    x, c = (torch.tensor(a) for a in tiny)
    model = Cvae(128, 201, SMALL)
    assert model.cfg.beta == 1e-2 and model.cfg.latent_dims == 16
    total, parts = model.loss(x, c, torch.Generator().manual_seed(0))
    assert np.isclose(total.item(), parts["rec"] + 1e-2 * parts["kl"], rtol=1e-5)


def test_cvae_overfits_a_tiny_set(tiny: tuple[np.ndarray, np.ndarray]) -> None:
    """On 16 examples the training loss falls by more than 10x and samples land near the
    examples' codes."""
    x, c = tiny
    model = Cvae(128, 201, SMALL)
    before = sample_error(model, x, c)
    res = train_model(model, x, c, cfg=TrainCfg(max_epochs=300, batch_size=16, lr=3e-3))
    assert res.history[-1].train_loss < res.history[0].train_loss / 10
    assert sample_error(model, x, c) < before / 10


def test_sampling_is_deterministic_for_a_generator_seed(
    tiny: tuple[np.ndarray, np.ndarray],
) -> None:
    """The same seed gives the same K samples; another seed other samples."""
    c = torch.tensor(tiny[1][:2])
    model = Cvae(128, 201, SMALL).eval()
    a = model.sample(c, 16, torch.Generator().manual_seed(3))
    b = model.sample(c, 16, torch.Generator().manual_seed(3))
    d = model.sample(c, 16, torch.Generator().manual_seed(4))
    assert a.shape == (2, 16, 128)
    assert torch.equal(a, b) and not torch.equal(a, d)
