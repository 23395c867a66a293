"""Experiment sizes: ``tiny`` (CI and notebooks, minutes), ``small`` (a workstation, an hour or
two), ``paper`` (the paper's sizes, a cluster). DESIGN "Experiments".

Each scale is a frozen config; a runner reads the fields it needs. ``AMBIT_SCALE`` selects the
scale of notebooks (tests/test_notebooks.py sets it to ``tiny``).
"""

from __future__ import annotations

import os
from dataclasses import asdict, dataclass
from typing import Any, Literal

from ambit_lab.experiments.exceptions import ExperimentInputError

ScaleName = Literal["tiny", "small", "paper"]


@dataclass(frozen=True, kw_only=True)
class Scale:
    """Sizes of the experiments at one scale.

    Attributes:
        name: the scale's name.
        e1e2_episodes: held-out episodes per evaluation set at most (paper: 60).
        e1e2_k: samples per model per episode (paper: 16).
        n_bootstrap: bootstrap resamples of every CI.
        train_max_epochs: the training epoch cap of ``ambit exp train-models``.
        train_patience: its early-stopping patience.
        e5_episodes: E5 (episode, strategies to execute) pairs (the paper: five strategies
            over two commands).
        e5_body_scales: E5 body-path scales of the extra hard-mode candidates.
        closed_loop_episodes: held-out test episodes of E4 / E3 (paper: 160).
        closed_loop_seeds: seeds per episode of E4 / E3 (paper: 3).
        e0_episodes: oracle episodes of E0 (paper: 3000).
    """

    name: ScaleName
    e1e2_episodes: int
    e1e2_k: int
    n_bootstrap: int
    train_max_epochs: int
    train_patience: int
    e5_episodes: tuple[tuple[int, int], ...]
    e5_body_scales: tuple[float, ...]
    closed_loop_episodes: int = 2
    closed_loop_seeds: int = 1
    e0_episodes: int = 3

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


TINY = Scale(
    name="tiny",
    e1e2_episodes=2,
    e1e2_k=2,
    n_bootstrap=999,
    train_max_epochs=5,
    train_patience=5,
    e5_episodes=((5, 1),),
    e5_body_scales=(),
)
SMALL = Scale(
    name="small",
    e1e2_episodes=60,
    e1e2_k=16,
    n_bootstrap=4999,
    train_max_epochs=300,
    train_patience=30,
    e5_episodes=((10, 3), (5, 2)),
    e5_body_scales=(0.6, 1.2, 0.8),
    closed_loop_episodes=40,
    closed_loop_seeds=1,
    e0_episodes=1000,
)
PAPER = Scale(
    name="paper",
    e1e2_episodes=60,
    e1e2_k=16,
    n_bootstrap=9999,
    train_max_epochs=300,
    train_patience=30,
    e5_episodes=((10, 3), (5, 2)),
    e5_body_scales=(0.6, 1.2, 0.8),
    closed_loop_episodes=160,
    closed_loop_seeds=3,
    e0_episodes=3000,
)
SCALES: dict[str, Scale] = {s.name: s for s in (TINY, SMALL, PAPER)}


def get_scale(name: str) -> Scale:
    """The scale called ``name``; an unknown name lists the scales."""
    if name not in SCALES:
        raise ExperimentInputError(f"unknown scale {name!r}; scales: {', '.join(SCALES)}")
    return SCALES[name]


def scale_from_env(default: str = "small") -> Scale:
    """The scale named by ``AMBIT_SCALE`` (``default`` when unset)."""
    return get_scale(os.environ.get("AMBIT_SCALE", default))


__all__ = ["PAPER", "SCALES", "SMALL", "TINY", "Scale", "ScaleName", "get_scale", "scale_from_env"]
