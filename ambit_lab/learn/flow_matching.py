"""A conditional flow-matching sampler (rectified flow) with a few fixed ODE steps.

Training (Lipman et al. 2023, Liu et al. 2023): x0 ~ N(0, I), x1 = the code, t ~ U(0, 1),
x_t = (1 - t) x0 + t x1. The marginal velocity field is v(x_t, t, c) = E[x1 - x0 | x_t, t, c]
= (E[x1 | x_t, t, c] - x_t) / (1 - t). With ``prediction="velocity"`` an MLP regresses x1 - x0
directly (the usual loss); with ``prediction="data"`` (the default) it regresses x1 and the
velocity is formed from it. Both losses have the same minimiser (the data loss is the velocity
loss weighted by (1 - t)^2); on these small data sets the data form trains several times faster
(the velocity form must learn the 1 / (1 - t) scaling of x_t itself). Losses are mean squared
errors in normalised units. Sampling integrates dx/dt = v from t = 0 to 1 with
``n_steps`` explicit midpoint steps (2 network evaluations per step), written out by hand: a
fixed, small number of steps is all the sampler needs, it keeps the noise under the caller's
generator, runs batched under ``torch.no_grad`` with no solver overhead, and needs no extra
dependency (torchdiffeq's fixed-step "midpoint" method computes the same thing).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, Literal

import torch

from ambit_lab.learn.base import StrategyModel, mlp


@dataclass(frozen=True, kw_only=True)
class FlowMatchingCfg:
    """Architecture of the velocity field and the sampler's ODE steps."""

    hidden: int = 256
    layers: int = 3
    n_steps: int = 8  # midpoint steps from noise to code
    prediction: Literal["data", "velocity"] = "data"  # what the network outputs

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
        """v (..., 128) at points x (..., 128), times t (..., 1) in [0, 1), conditions c."""
        out = self.net(torch.cat([x, t, c], dim=-1))
        if self.cfg.prediction == "velocity":
            return out
        return (out - x) / (1.0 - t).clamp_min(1e-3)

    def loss(
        self, x: torch.Tensor, c: torch.Tensor, generator: torch.Generator | None = None
    ) -> tuple[torch.Tensor, dict[str, float]]:
        x0 = torch.randn(x.shape, generator=generator, device=x.device, dtype=x.dtype)
        t = torch.rand((x.shape[0], 1), generator=generator, device=x.device, dtype=x.dtype)
        xt = (1.0 - t) * x0 + t * x
        out = self.net(torch.cat([xt, t, c], dim=-1))
        target = x - x0 if self.cfg.prediction == "velocity" else x
        mse = ((out - target) ** 2).mean()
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
