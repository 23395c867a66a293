"""Splits by episode, never by window: train / validation / held-out test, fixed by a seed."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True, kw_only=True)
class Split:
    """Episode indices of each split (sorted), and the seed that drew them."""

    train: tuple[int, ...]
    val: tuple[int, ...]
    test: tuple[int, ...]
    seed: int

    def to_dict(self) -> dict[str, Any]:
        return {
            "train": list(self.train),
            "val": list(self.val),
            "test": list(self.test),
            "seed": self.seed,
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Split:
        return cls(
            train=tuple(int(i) for i in d["train"]),
            val=tuple(int(i) for i in d["val"]),
            test=tuple(int(i) for i in d["test"]),
            seed=int(d["seed"]),
        )


def split_episodes(
    episodes: Sequence[int], fractions: tuple[float, float, float] = (0.8, 0.1, 0.1), seed: int = 0
) -> Split:
    """Shuffle episode indices with ``seed`` and cut them into train / val / test.

    Validation and test each get at least one episode when there are three or more episodes
    and their share is positive; train gets the rest. The result depends only on the set of
    indices, the fractions and the seed (not on their order).
    """
    eps = np.array(sorted(set(int(e) for e in episodes)), dtype=int)
    n = len(eps)
    perm = eps[np.random.default_rng(seed).permutation(n)]
    n_val = round(fractions[1] * n)
    n_test = round(fractions[2] * n)
    if n >= 3:
        n_val = max(n_val, 1 if fractions[1] > 0 else 0)
        n_test = max(n_test, 1 if fractions[2] > 0 else 0)
    n_val, n_test = min(n_val, n), min(n_test, max(n - n_val, 0))
    n_train = n - n_val - n_test
    parts = np.split(perm, [n_train, n_train + n_val])
    return Split(
        train=tuple(sorted(parts[0].tolist())),
        val=tuple(sorted(parts[1].tolist())),
        test=tuple(sorted(parts[2].tolist())),
        seed=seed,
    )
