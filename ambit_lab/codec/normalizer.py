"""Per-dimension standardisation fitted on the training split and stored with the model."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ambit_lab.codec.exceptions import CodecInputError


@dataclass(frozen=True, kw_only=True)
class NormalizerCfg:
    """Floor of the standard deviation, so that constant dimensions stay finite."""

    min_std: float = 1e-3  # [same unit as the data]; keeps near-constant dims tame


class Normalizer:
    """``(x - mean) / std`` per dimension; ``std`` floored at ``min_std``.

    Attributes:
        mean: (D,) per-dimension mean of the fitted data.
        std: (D,) per-dimension standard deviation, floored.
    """

    def __init__(self, mean: np.ndarray, std: np.ndarray) -> None:
        mean = np.asarray(mean, dtype=np.float64)
        std = np.asarray(std, dtype=np.float64)
        if mean.ndim != 1 or mean.shape != std.shape:
            raise CodecInputError("std", f"mean {mean.shape} and std {std.shape} differ")
        if not (np.all(np.isfinite(mean)) and np.all(std > 0)):
            raise CodecInputError("std", "mean must be finite and std positive")
        self.mean, self.std = mean, std
        self.mean.setflags(write=False)
        self.std.setflags(write=False)

    @classmethod
    def fit(cls, x: np.ndarray, cfg: NormalizerCfg | None = None) -> Normalizer:
        """Fit on data x (n, D), n >= 1."""
        cfg = cfg or NormalizerCfg()
        x = np.asarray(x, dtype=np.float64)
        if x.ndim != 2 or len(x) < 1:
            raise CodecInputError("x", f"expected (n >= 1, D), got {x.shape}")
        return cls(x.mean(axis=0), np.maximum(x.std(axis=0), cfg.min_std))

    @property
    def dims(self) -> int:
        return len(self.mean)

    def normalize(self, x: np.ndarray) -> np.ndarray:
        return (np.asarray(x) - self.mean) / self.std

    def denormalize(self, y: np.ndarray) -> np.ndarray:
        return np.asarray(y) * self.std + self.mean

    def to_dict(self) -> dict[str, Any]:
        """Plain lists (loads under ``torch.load(weights_only=True)``)."""
        return {"mean": self.mean.tolist(), "std": self.std.tolist()}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Normalizer:
        if "mean" not in d or "std" not in d:
            raise CodecInputError("normalizer", f"needs 'mean' and 'std', got {sorted(d)}")
        return cls(np.asarray(d["mean"]), np.asarray(d["std"]))

    def __repr__(self) -> str:
        return f"Normalizer(dims={self.dims})"
