"""Training loop: minibatch Adam, validation every epoch, early stopping on validation loss.

The loop is a plain function over normalised arrays so that tests can train on a handful of
examples and the CLI can report progress through a callback (loss per epoch, validation loss,
time per epoch). The returned model holds the weights of the best validation epoch.
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
import torch

from ambit_lab.learn.base import StrategyModel
from ambit_lab.learn.checkpoint import Checkpoint
from ambit_lab.learn.dataset import StrategyDataset
from ambit_lab.learn.models import build_model
from ambit_lab.provenance import provenance


@dataclass(frozen=True, kw_only=True)
class TrainCfg:
    """Optimisation and early stopping."""

    max_epochs: int = 300
    batch_size: int = 256
    lr: float = 1e-3  # Adam learning rate
    weight_decay: float = 0.0
    grad_clip: float = 1.0  # max gradient norm
    patience: int = 30  # epochs without a better validation loss before stopping
    min_delta: float = 0.0  # improvement that counts as better
    seed: int = 0  # initialisation, shuffling and the losses' noise

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True, kw_only=True)
class EpochStats:
    """One epoch: mean train loss, validation loss (nan without a validation set), time [s]."""

    epoch: int
    train_loss: float
    val_loss: float
    elapsed_s: float
    parts: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True, kw_only=True)
class TrainResult:
    """The history and where training stopped."""

    history: tuple[EpochStats, ...]
    best_epoch: int
    best_val_loss: float
    stopped_early: bool
    elapsed_s: float

    def to_dict(self) -> dict[str, Any]:
        def f(x: float) -> float | None:
            return x if math.isfinite(x) else None

        return {
            "epochs": len(self.history),
            "best_epoch": self.best_epoch,
            "best_val_loss": f(self.best_val_loss),
            "stopped_early": self.stopped_early,
            "elapsed_s": self.elapsed_s,
            "train_loss": [f(e.train_loss) for e in self.history],
            "val_loss": [f(e.val_loss) for e in self.history],
        }


@torch.no_grad()
def evaluate(
    model: StrategyModel, x: torch.Tensor, c: torch.Tensor, seed: int, batch_size: int = 4096
) -> float:
    """Mean loss over (x, c) with a fixed noise seed (comparable across epochs)."""
    model.eval()
    g = torch.Generator().manual_seed(seed)
    total, n = 0.0, 0
    for i in range(0, len(x), batch_size):
        loss, _ = model.loss(x[i : i + batch_size], c[i : i + batch_size], g)
        total += float(loss) * len(x[i : i + batch_size])
        n += len(x[i : i + batch_size])
    return total / max(n, 1)


def train_model(
    model: StrategyModel,
    x_train: np.ndarray,
    c_train: np.ndarray,
    x_val: np.ndarray | None = None,
    c_val: np.ndarray | None = None,
    cfg: TrainCfg | None = None,
    on_epoch: Callable[[EpochStats], None] | None = None,
) -> TrainResult:
    """Train ``model`` in place on normalised arrays (n, 128), (n, 201).

    Early stopping watches the validation loss (the train loss when there is no validation
    example); at the end the model holds the weights of its best epoch.
    """
    cfg = cfg or TrainCfg()
    torch.manual_seed(cfg.seed)
    g = torch.Generator().manual_seed(cfg.seed)
    xt = torch.as_tensor(x_train, dtype=torch.float32)
    ct = torch.as_tensor(c_train, dtype=torch.float32)
    has_val = x_val is not None and c_val is not None and len(x_val) > 0
    xv = torch.as_tensor(x_val, dtype=torch.float32) if has_val else xt
    cv = torch.as_tensor(c_val, dtype=torch.float32) if has_val else ct
    opt = torch.optim.Adam(model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    best, best_epoch, best_state = math.inf, -1, copy.deepcopy(model.state_dict())
    history: list[EpochStats] = []
    t_start = time.perf_counter()
    stopped = False
    n = len(xt)
    for epoch in range(cfg.max_epochs):
        t0 = time.perf_counter()
        model.train()
        perm = torch.randperm(n, generator=g)
        total, parts_sum = 0.0, dict[str, float]()
        for i in range(0, n, cfg.batch_size):
            idx = perm[i : i + cfg.batch_size]
            loss, parts = model.loss(xt[idx], ct[idx], g)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            if cfg.grad_clip > 0:
                torch.nn.utils.clip_grad_norm_(model.parameters(), cfg.grad_clip)
            opt.step()
            total += loss.item() * len(idx)
            for k, v in parts.items():
                parts_sum[k] = parts_sum.get(k, 0.0) + v * len(idx)
        val = evaluate(model, xv, cv, seed=cfg.seed + 1)
        stats = EpochStats(
            epoch=epoch,
            train_loss=total / n,
            val_loss=val if has_val else math.nan,
            elapsed_s=time.perf_counter() - t0,
            parts={k: v / n for k, v in parts_sum.items()},
        )
        history.append(stats)
        if on_epoch is not None:
            on_epoch(stats)
        if val < best - cfg.min_delta:
            best, best_epoch = val, epoch
            best_state = copy.deepcopy(model.state_dict())
        elif epoch - best_epoch >= cfg.patience:
            stopped = True
            break
    model.load_state_dict(best_state)
    model.eval()
    return TrainResult(
        history=tuple(history),
        best_epoch=best_epoch,
        best_val_loss=best if has_val else math.nan,
        stopped_early=stopped,
        elapsed_s=time.perf_counter() - t_start,
    )


def train_on_dataset(
    dataset: StrategyDataset,
    kind: str,
    *,
    model_cfg: dict[str, Any] | None = None,
    cfg: TrainCfg | None = None,
    on_epoch: Callable[[EpochStats], None] | None = None,
) -> tuple[Checkpoint, TrainResult]:
    """Normalise with train statistics, build a model of ``kind``, train it with early stopping
    on the validation split, and return its checkpoint (not yet written) and the history."""
    cfg = cfg or TrainCfg()
    torch.manual_seed(cfg.seed)
    x_norm, c_norm = dataset.normalizers()
    x_tr, c_tr = dataset.arrays("train")
    x_va, c_va = dataset.arrays("val")
    model = build_model(kind, dataset.x.shape[1], dataset.c.shape[1], model_cfg)
    result = train_model(
        model,
        x_norm.normalize(x_tr),
        c_norm.normalize(c_tr),
        x_norm.normalize(x_va),
        c_norm.normalize(c_va),
        cfg,
        on_epoch,
    )
    ckpt = Checkpoint(
        kind=kind,
        model_cfg=model.cfg.to_dict(),
        state_dict=model.state_dict(),
        home=dataset.home,
        dims={
            "strategy": int(dataset.x.shape[1]),
            "condition": int(dataset.c.shape[1]),
            "n_coeffs": dataset.cfg.strategy.dct.n_coeffs,
        },
        data={**dataset.summary(), "cfg": dataset.cfg.to_dict()},
        split=dataset.split,
        x_normalizer=x_norm,
        c_normalizer=c_norm,
        train={"cfg": cfg.to_dict(), **result.to_dict()},
        provenance=provenance(seed=cfg.seed),
    )
    return ckpt, result
