"""The second sampler of the paper: a conditional affine-coupling flow (RealNVP).

Built with zuko (``zuko.flows.NICE``, whose default univariate map is the affine
``exp(a) x + b`` of RealNVP, with a bounded log-scale): ``transforms`` coupling layers with
alternating checkered masks, each an MLP of the condition and the untouched half. Trained by
maximum likelihood (the loss is the negative log-likelihood per example [nats], which can be
negative); sampled in one pass by pushing N(0, I) noise through the inverse, with noise drawn
from the caller's generator.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import torch
import zuko

from ambit_lab.learn.base import StrategyModel


@dataclass(frozen=True, kw_only=True)
class FlowCfg:
    """Architecture of the coupling flow."""

    transforms: int = 6  # coupling layers
    hidden: int = 256
    layers: int = 2  # hidden layers of each coupling MLP

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


class CouplingFlow(StrategyModel):
    """Conditional RealNVP over normalised strategy codes."""

    kind = "flow"

    def __init__(self, x_dims: int, c_dims: int, cfg: FlowCfg | None = None) -> None:
        super().__init__(x_dims, c_dims)
        self.cfg = cfg or FlowCfg()
        self.flow = zuko.flows.NICE(
            features=x_dims,
            context=c_dims,
            transforms=self.cfg.transforms,
            hidden_features=[self.cfg.hidden] * self.cfg.layers,
        )

    def log_prob(self, x: torch.Tensor, c: torch.Tensor) -> torch.Tensor:
        """Log-density (B,) [nats] of codes x (B, 128) under conditions c (B, 201)."""
        return self.flow(c).log_prob(x)

    def loss(
        self, x: torch.Tensor, c: torch.Tensor, generator: torch.Generator | None = None
    ) -> tuple[torch.Tensor, dict[str, float]]:
        nll = -self.log_prob(x, c).mean()
        return nll, {"nll": nll.item()}

    def sample(
        self, c: torch.Tensor, k: int, generator: torch.Generator | None = None
    ) -> torch.Tensor:
        B = c.shape[0]
        eps = torch.randn((B * k, self.x_dims), generator=generator, device=c.device, dtype=c.dtype)
        cc = c.repeat_interleave(k, dim=0)  # (B K, C)
        x = self.flow(cc).transform.inv(eps)
        return x.reshape(B, k, self.x_dims)
