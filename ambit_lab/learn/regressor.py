"""The B2 baseline: a deterministic MLP regressor from condition to strategy code (MSE).

Its K "samples" are K copies of its one prediction, so it drops into every place a sampler
goes (and shows the mode averaging of the paper's E1).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import torch

from ambit_lab.learn.base import StrategyModel, mlp


@dataclass(frozen=True, kw_only=True)
class RegressorCfg:
    """Architecture of the regressor (the CVAE decoder's size)."""

    hidden: int = 256
    layers: int = 3

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


class Regressor(StrategyModel):
    """MLP c -> x trained with the mean squared error (normalised units)."""

    kind = "regressor"

    def __init__(self, x_dims: int, c_dims: int, cfg: RegressorCfg | None = None) -> None:
        super().__init__(x_dims, c_dims)
        self.cfg = cfg or RegressorCfg()
        self.net = mlp(c_dims, self.cfg.hidden, self.cfg.layers, x_dims)

    def loss(
        self, x: torch.Tensor, c: torch.Tensor, generator: torch.Generator | None = None
    ) -> tuple[torch.Tensor, dict[str, float]]:
        mse = ((self.net(c) - x) ** 2).mean()
        return mse, {"mse": mse.item()}

    def sample(
        self, c: torch.Tensor, k: int, generator: torch.Generator | None = None
    ) -> torch.Tensor:
        return self.net(c)[:, None, :].expand(-1, k, -1)
