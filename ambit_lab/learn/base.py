"""What every strategy model provides: a training loss and conditional samples.

All models work in *normalised* code and condition space (see
:class:`~ambit_lab.codec.Normalizer`): ``x`` (B, 128) strategy codes, ``c`` (B, 201)
conditions. Randomness comes from an explicit ``torch.Generator`` so that sampling and
validation are reproducible without touching the global RNG.
"""

from __future__ import annotations

import abc
from typing import Any

import torch
from torch import nn


def mlp(d_in: int, hidden: int, layers: int, d_out: int) -> nn.Sequential:
    """``layers`` hidden layers of width ``hidden`` with SiLU, then a linear output."""
    mods: list[nn.Module] = []
    d = d_in
    for _ in range(layers):
        mods += [nn.Linear(d, hidden), nn.SiLU()]
        d = hidden
    mods.append(nn.Linear(d, d_out))
    return nn.Sequential(*mods)


class StrategyModel(nn.Module, abc.ABC):
    """A conditional model of strategy codes.

    Attributes:
        x_dims: length of a strategy code (128).
        c_dims: length of a condition (201).
    """

    #: Registry name of the model kind ("cvae", "flow", "fm", "regressor").
    kind: str = ""
    #: The model's frozen config (a ``XxxCfg`` with ``to_dict()``), set by each subclass.
    cfg: Any

    def __init__(self, x_dims: int, c_dims: int) -> None:
        super().__init__()
        self.x_dims = x_dims
        self.c_dims = c_dims

    @abc.abstractmethod
    def loss(
        self, x: torch.Tensor, c: torch.Tensor, generator: torch.Generator | None = None
    ) -> tuple[torch.Tensor, dict[str, float]]:
        """Scalar training loss of a batch and its named parts (floats, for logging)."""

    @abc.abstractmethod
    def sample(
        self, c: torch.Tensor, k: int, generator: torch.Generator | None = None
    ) -> torch.Tensor:
        """K codes per condition: c (B, 201) -> (B, K, 128), normalised."""
