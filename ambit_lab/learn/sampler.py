"""Sampling body plans from a checkpoint: condition, K samples, decoded strategies.

:class:`Sampler` wraps a loaded checkpoint: it builds the condition of a task at a replan time
(with the body state there), draws K codes from the model with a seeded generator, undoes the
normalisation and decodes the codes to deviation windows (K, N, 8) in one matrix product.
Turning windows into :class:`~ambit_lab.control.Strategy` objects (a spline each) is a separate
call, for the consumers that need them.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import torch

from ambit_lab.codec import ConditionCodec, StrategyCodec, dct_basis, window_times
from ambit_lab.learn.checkpoint import Checkpoint, load_checkpoint
from ambit_lab.learn.features import strategy_features
from ambit_lab.tasks import Task

if TYPE_CHECKING:
    from ambit_lab.control.strategy import Strategy


@dataclass(frozen=True, kw_only=True)
class PlanBatch:
    """K decoded body plans over one window.

    Attributes:
        t_s: (N,) sample times of the window [s].
        z_dev: (K, N, 8) deviations from home (pelvis position [m], rotation vector [rad],
            waist [rad]).
        codes: (K, 128) the strategy codes (denormalised).
        condition: (201,) the condition they were drawn under.
    """

    t_s: np.ndarray
    z_dev: np.ndarray
    codes: np.ndarray
    condition: np.ndarray

    def __len__(self) -> int:
        return len(self.z_dev)


class Sampler:
    """Draw body plans from a trained model (any kind), robot-free."""

    def __init__(self, ckpt: Checkpoint) -> None:
        self.ckpt = ckpt
        self.model = ckpt.build_model()
        self.home = ckpt.home
        self.condition_codec = ConditionCodec(ckpt.condition_cfg())
        self.strategy_codec = StrategyCodec(ckpt.strategy_cfg())
        self._dt_s = ckpt.condition_cfg().dt_s
        xn, cn = ckpt.x_normalizer, ckpt.c_normalizer
        self._x_mean = torch.tensor(np.array(xn.mean), dtype=torch.float32)
        self._x_std = torch.tensor(np.array(xn.std), dtype=torch.float32)
        self._c_mean = torch.tensor(np.array(cn.mean), dtype=torch.float32)
        self._c_std = torch.tensor(np.array(cn.std), dtype=torch.float32)
        self._n_coeffs = ckpt.dims["n_coeffs"]

    @classmethod
    def from_path(cls, path: str | os.PathLike[str], *, robot: str | None = None) -> Sampler:
        return cls(load_checkpoint(path, robot=robot))

    def condition(
        self, task: Task, t0_s: float = 0.0, body_dev: np.ndarray | None = None
    ) -> np.ndarray:
        """The condition (201,) of ``task`` at ``t0_s`` [s] with the body at ``body_dev`` (8,)
        (default home), preview or not as the model was trained."""
        return self.condition_codec.encode(task, self.home, t0_s, body_dev)

    @torch.no_grad()
    def sample_codes(self, condition: np.ndarray, k: int, seed: int = 0) -> np.ndarray:
        """K strategy codes (K, 128) under one condition (201,), deterministic for a seed."""
        g = torch.Generator().manual_seed(seed)
        c = (torch.as_tensor(condition, dtype=torch.float32) - self._c_mean) / self._c_std
        x = self.model.sample(c[None], k, g)[0]
        return (x * self._x_std + self._x_mean).double().numpy()

    def decode(self, codes: np.ndarray, n_samples: int) -> np.ndarray:
        """Deviation windows (K, n_samples, 8) of codes (K, 128), one matrix product."""
        B = dct_basis(n_samples, self._n_coeffs)  # (n_coeffs, N)
        cc = codes.reshape(len(codes), -1, self._n_coeffs)  # (K, 8, n_coeffs)
        return np.swapaxes(cc @ B, 1, 2)

    def sample(
        self,
        task: Task,
        k: int = 16,
        *,
        t0_s: float = 0.0,
        seed: int = 0,
        body_dev: np.ndarray | None = None,
    ) -> PlanBatch:
        """K body plans for ``task`` over its remaining window [t0, T]."""
        t = window_times(task.duration_s, t0_s, self._dt_s)
        c = self.condition(task, t0_s, body_dev)
        codes = self.sample_codes(c, k, seed)
        return PlanBatch(t_s=t, z_dev=self.decode(codes, len(t)), codes=codes, condition=c)

    def strategies(self, batch: PlanBatch) -> list[Strategy]:
        """One :class:`Strategy` per plan of the batch."""
        return self.strategy_codec.to_strategies(batch.z_dev, batch.t_s, self.home)

    def strategy_dicts(self, batch: PlanBatch) -> list[dict[str, Any]]:
        """``Strategy.to_dict()`` of each plan, without building the strategies."""
        return self.strategy_codec.to_dicts(batch.z_dev, batch.t_s, self.home)

    def features(self, batch: PlanBatch) -> dict[str, np.ndarray]:
        """Strategy-space features (K,) of each plan (see :func:`strategy_features`)."""
        return strategy_features(batch.z_dev, self._dt_s, float(batch.t_s[0]))

    def __repr__(self) -> str:
        return f"Sampler({self.ckpt!r})"
