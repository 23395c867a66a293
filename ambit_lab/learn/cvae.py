"""The conditional VAE of the paper (Sec. IV-B): 16-D latent, min-over-5 reconstruction, beta.

Encoder q(z | x, c) = N(mu, diag sigma^2) and decoder x_hat = f(z, c) are MLPs; the prior is
N(0, I). The reconstruction term is the *minimum* over ``n_recon_samples`` posterior samples of
the per-example mean squared error (normalised units), which lets one latent sample explain an
example well without forcing every sample to, and resists posterior collapse; the KL term
(nats per example) is weighted by ``beta`` = 1e-2.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import torch

from ambit_lab.learn.base import StrategyModel, mlp


@dataclass(frozen=True, kw_only=True)
class CvaeCfg:
    """Architecture and loss of the CVAE (defaults: the paper's)."""

    latent_dims: int = 16
    hidden: int = 256
    layers: int = 3
    beta: float = 1e-2  # weight of the KL term [-]
    n_recon_samples: int = 5  # posterior samples of the min-over-n reconstruction loss

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


class Cvae(StrategyModel):
    """CVAE over normalised strategy codes."""

    kind = "cvae"

    def __init__(self, x_dims: int, c_dims: int, cfg: CvaeCfg | None = None) -> None:
        super().__init__(x_dims, c_dims)
        self.cfg = cfg or CvaeCfg()
        L = self.cfg.latent_dims
        self.encoder = mlp(x_dims + c_dims, self.cfg.hidden, self.cfg.layers, 2 * L)
        self.decoder = mlp(L + c_dims, self.cfg.hidden, self.cfg.layers, x_dims)

    def posterior(self, x: torch.Tensor, c: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Mean and log-variance (B, L) of q(z | x, c)."""
        mu, logvar = self.encoder(torch.cat([x, c], dim=-1)).chunk(2, dim=-1)
        return mu, logvar.clamp(-12.0, 8.0)

    def decode(self, z: torch.Tensor, c: torch.Tensor) -> torch.Tensor:
        """Codes (..., 128) of latents z (..., L) under conditions c (..., 201)."""
        return self.decoder(torch.cat([z, c], dim=-1))

    def reconstruction_errors(
        self,
        x: torch.Tensor,
        c: torch.Tensor,
        n: int,
        generator: torch.Generator | None = None,
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Per-sample reconstruction errors (B, n) (mean squared, normalised units) of n
        posterior samples each, and the KL divergence (B,) [nats] of q(z | x, c) from N(0, I)."""
        mu, logvar = self.posterior(x, c)
        eps = torch.randn(
            (n, *mu.shape), generator=generator, device=mu.device, dtype=mu.dtype
        )  # (n, B, L)
        z = mu + torch.exp(0.5 * logvar) * eps
        x_hat = self.decode(z, c.expand(n, *c.shape))  # (n, B, X)
        err = ((x_hat - x) ** 2).mean(dim=-1).T  # (B, n)
        kl = 0.5 * (mu**2 + logvar.exp() - 1.0 - logvar).sum(dim=-1)
        return err, kl

    def loss(
        self, x: torch.Tensor, c: torch.Tensor, generator: torch.Generator | None = None
    ) -> tuple[torch.Tensor, dict[str, float]]:
        err, kl = self.reconstruction_errors(x, c, self.cfg.n_recon_samples, generator)
        rec = err.min(dim=1).values.mean()
        kl_m = kl.mean()
        total = rec + self.cfg.beta * kl_m
        return total, {"rec": rec.item(), "kl": kl_m.item()}

    def sample(
        self, c: torch.Tensor, k: int, generator: torch.Generator | None = None
    ) -> torch.Tensor:
        z = torch.randn(
            (c.shape[0], k, self.cfg.latent_dims),
            generator=generator,
            device=c.device,
            dtype=c.dtype,
        )
        return self.decode(z, c[:, None, :].expand(-1, k, -1))
