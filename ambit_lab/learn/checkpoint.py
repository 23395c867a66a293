"""Checkpoints: weights plus everything needed to use and check them without the training code.

A checkpoint file (``torch.save`` of plain dicts, lists, strings, numbers and tensors, so that
it loads with ``torch.load(weights_only=True)``) holds:

- ``schema``, ``kind`` (cvae, flow, fm, regressor), ``model_cfg``, ``state_dict``;
- ``robot`` and ``home`` (the :class:`~ambit_lab.codec.HomeFrame`: sampling needs no robot);
- ``dims``: strategy and condition lengths and the DCT coefficients per coordinate;
- ``data``: how examples were made (tolerance, windows, preview), the data set id, source and
  example counts; ``split``: the episode split with its seed;
- ``normalizer``: mean / std of codes and conditions (fitted on train);
- ``train``: the training config and history; ``provenance``: git revision, command, time.

:func:`load_checkpoint` refuses a checkpoint for another robot, other dimensions, another model
kind or the other preview setting, naming the field that differs.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch

from ambit_lab.codec import (
    ConditionCfg,
    DctCfg,
    HomeFrame,
    Normalizer,
    StrategyCodecCfg,
    WindowCfg,
)
from ambit_lab.learn.base import StrategyModel
from ambit_lab.learn.exceptions import CheckpointError, CheckpointMismatchError
from ambit_lab.learn.models import MODEL_KINDS, build_model
from ambit_lab.learn.split import Split
from ambit_lab.tasks.atomic import atomic_write

CHECKPOINT_SCHEMA = 1
#: The fields every checkpoint holds (strategy models and B3 alike).
CHECKPOINT_KEYS = (
    "schema",
    "kind",
    "model_cfg",
    "state_dict",
    "robot",
    "home",
    "dims",
    "data",
    "split",
    "normalizer",
    "train",
    "provenance",
)


@dataclass(frozen=True, kw_only=True, eq=False)
class Checkpoint:
    """A trained model and its context (see the module docstring for the fields)."""

    kind: str
    model_cfg: dict[str, Any]
    state_dict: dict[str, torch.Tensor]
    home: HomeFrame
    dims: dict[str, int]
    data: dict[str, Any]
    split: Split
    x_normalizer: Normalizer
    c_normalizer: Normalizer
    train: dict[str, Any]
    provenance: dict[str, Any]

    @property
    def robot(self) -> str:
        return self.home.robot

    @property
    def preview(self) -> bool:
        return bool(self.data["cfg"]["preview"])

    def condition_cfg(self) -> ConditionCfg:
        cfg = self.data["cfg"]
        return ConditionCfg(
            dct=DctCfg(n_coeffs=int(cfg["n_coeffs"])), preview=self.preview, dt_s=cfg["dt_s"]
        )

    def strategy_cfg(self) -> StrategyCodecCfg:
        return StrategyCodecCfg(dct=DctCfg(n_coeffs=int(self.data["cfg"]["n_coeffs"])))

    def window_cfg(self) -> WindowCfg:
        cfg = self.data["cfg"]
        return WindowCfg(
            replan_dt_s=cfg["replan_dt_s"], min_remaining_s=cfg["min_remaining_s"], dt_s=cfg["dt_s"]
        )

    def build_model(self) -> StrategyModel:
        """The model with the stored weights, in eval mode."""
        model = build_model(
            self.kind, self.dims["strategy"], self.dims["condition"], self.model_cfg
        )
        model.load_state_dict(self.state_dict)
        model.eval()
        return model

    def to_payload(self) -> dict[str, Any]:
        """The dict that is saved (plain types and tensors only)."""
        return {
            "schema": CHECKPOINT_SCHEMA,
            "kind": self.kind,
            "model_cfg": dict(self.model_cfg),
            "state_dict": {k: v.detach().cpu().clone() for k, v in self.state_dict.items()},
            "robot": self.robot,
            "home": self.home.to_dict(),
            "dims": dict(self.dims),
            "data": self.data,
            "split": self.split.to_dict(),
            "normalizer": {"x": self.x_normalizer.to_dict(), "c": self.c_normalizer.to_dict()},
            "train": self.train,
            "provenance": self.provenance,
        }

    @classmethod
    def from_payload(cls, p: dict[str, Any]) -> Checkpoint:
        missing = [k for k in CHECKPOINT_KEYS if k not in p]
        if missing:
            raise CheckpointError(f"not an ambit-lab checkpoint: missing {missing}")
        if p["schema"] != CHECKPOINT_SCHEMA:
            raise CheckpointMismatchError("schema", CHECKPOINT_SCHEMA, p["schema"])
        if p["kind"] not in MODEL_KINDS:
            raise CheckpointError(f"unknown model kind {p['kind']!r}; kinds: {MODEL_KINDS}")
        home = HomeFrame.from_dict(p["home"])
        if home.robot != p["robot"]:
            raise CheckpointMismatchError("home.robot", p["robot"], home.robot)
        return cls(
            kind=p["kind"],
            model_cfg=dict(p["model_cfg"]),
            state_dict=p["state_dict"],
            home=home,
            dims={k: int(v) for k, v in p["dims"].items()},
            data=p["data"],
            split=Split.from_dict(p["split"]),
            x_normalizer=Normalizer.from_dict(p["normalizer"]["x"]),
            c_normalizer=Normalizer.from_dict(p["normalizer"]["c"]),
            train=p["train"],
            provenance=p["provenance"],
        )

    def __repr__(self) -> str:
        return (
            f"Checkpoint(kind={self.kind!r}, robot={self.robot!r}, dims={self.dims}, "
            f"preview={self.preview}, data={str(self.data.get('id', ''))[:12]}...)"
        )


def save_checkpoint(ckpt: Checkpoint, path: str | os.PathLike[str]) -> Path:
    """Write the checkpoint atomically (temporary file in the same folder, then rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = ckpt.to_payload()
    atomic_write(path, lambda tmp: torch.save(payload, tmp))
    return path


def load_checkpoint(
    path: str | os.PathLike[str],
    *,
    robot: str | None = None,
    dims: dict[str, int] | None = None,
    kind: str | None = None,
    preview: bool | None = None,
) -> Checkpoint:
    """Read a checkpoint with ``torch.load(weights_only=True)`` and check it.

    Args:
        path: the checkpoint file.
        robot, dims, kind, preview: what the caller needs; a checkpoint that differs in any of
            them raises :class:`CheckpointMismatchError` naming the field (``dims.<name>`` for
            a dimension).

    Raises:
        CheckpointError: an unreadable file or one that is not a checkpoint.
    """
    try:
        payload = torch.load(Path(path), map_location="cpu", weights_only=True)
    except FileNotFoundError:
        raise CheckpointError(f"{path}: no such checkpoint file") from None
    except Exception as err:  # pickle errors, zip errors, weights_only refusals
        raise CheckpointError(
            f"{path}: unreadable checkpoint ({type(err).__name__}: {err})"
        ) from None
    if not isinstance(payload, dict):
        raise CheckpointError(f"{path}: not an ambit-lab checkpoint (a {type(payload).__name__})")
    ckpt = Checkpoint.from_payload(payload)
    if robot is not None and ckpt.robot != robot:
        raise CheckpointMismatchError("robot", robot, ckpt.robot)
    for name, value in (dims or {}).items():
        if ckpt.dims.get(name) != value:
            raise CheckpointMismatchError(f"dims.{name}", value, ckpt.dims.get(name))
    if kind is not None and ckpt.kind != kind:
        raise CheckpointMismatchError("kind", kind, ckpt.kind)
    if preview is not None and ckpt.preview != preview:
        raise CheckpointMismatchError("data.cfg.preview", preview, ckpt.preview)
    return ckpt
