"""A conditional flow-matching sampler (rectified flow) with a few fixed ODE steps.

Training (Lipman et al. 2023, Liu et al. 2023): x0 ~ N(0, I), x1 = the code, t ~ U(0, 1),
x_t = (1 - t) x0 + t x1; an MLP v(x_t, t, c) regresses the straight-line velocity x1 - x0 (mean
squared error, normalised units). Sampling integrates dx/dt = v from t = 0 to 1 with
``n_steps`` explicit midpoint steps (2 network evaluations per step), written out by hand: a
fixed, small number of steps is all the sampler needs, it keeps the noise under the caller's
generator, runs batched under ``torch.no_grad`` with no solver overhead, and needs no extra
dependency (torchdiffeq's fixed-step "midpoint" method computes the same thing).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import torch

from ambit_lab.learn.base import StrategyModel, mlp


@dataclass(frozen=True, kw_only=True)
class FlowMatchingCfg:
    """Architecture of the velocity field and the sampler's ODE steps."""

    hidden: int = 256
    layers: int = 3
    n_steps: int = 8  # midpoint steps from noise to code

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


class FlowMatching(StrategyModel):
    """Velocity field v(x, t, c) over normalised codes."""

    kind = "fm"

    def __init__(self, x_dims: int, c_dims: int, cfg: FlowMatchingCfg | None = None) -> None:
        super().__init__(x_dims, c_dims)
        self.cfg = cfg or FlowMatchingCfg()
        self.net = mlp(x_dims + 1 + c_dims, self.cfg.hidden, self.cfg.layers, x_dims)

    def velocity(self, x: torch.Tensor, t: torch.Tensor, c: torch.Tensor) -> torch.Tensor:
        """v (..., 128) at points x (..., 128), times t (..., 1) in [0, 1], conditions c."""
        return self.net(torch.cat([x, t, c], dim=-1))

    def loss(
        self, x: torch.Tensor, c: torch.Tensor, generator: torch.Generator | None = None
    ) -> tuple[torch.Tensor, dict[str, float]]:
        x0 = torch.randn(x.shape, generator=generator, device=x.device, dtype=x.dtype)
        t = torch.rand((x.shape[0], 1), generator=generator, device=x.device, dtype=x.dtype)
        xt = (1.0 - t) * x0 + t * x
        mse = ((self.velocity(xt, t, c) - (x - x0)) ** 2).mean()
        return mse, {"mse": mse.item()}

    def sample(
        self, c: torch.Tensor, k: int, generator: torch.Generator | None = None
    ) -> torch.Tensor:
        B = c.shape[0]
        x = torch.randn((B, k, self.x_dims), generator=generator, device=c.device, dtype=c.dtype)
        cc = c[:, None, :].expand(-1, k, -1)
        h = 1.0 / self.cfg.n_steps
        for i in range(self.cfg.n_steps):
            t = torch.full((B, k, 1), i * h, device=c.device, dtype=c.dtype)
            x_mid = x + 0.5 * h * self.velocity(x, t, cc)
            x = x + h * self.velocity(x_mid, t + 0.5 * h, cc)
        return x
