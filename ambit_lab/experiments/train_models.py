"""The model set of E1/E2: CVAE, conditional flow, flow matching, B2 regressor and the
no-preview CVAE, trained on one oracle dataset with one seed and one episode split, written as
the checkpoint names that ``ambit exp run e1e2 --ckpt-dir`` looks for
(:data:`ambit_lab.experiments.e1e2.MODEL_FILES`).

Training is :func:`ambit_lab.learn.train_on_dataset` (the same as ``ambit train``); the
examples are built twice (with and without preview). A checkpoint already in the folder is
kept (resume), unless ``overwrite``.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ambit_lab.codec import ConditionCfg, HomeFrame
from ambit_lab.experiments.e1e2 import MODEL_FILES
from ambit_lab.experiments.exceptions import ExperimentInputError
from ambit_lab.experiments.scale import get_scale
from ambit_lab.learn import (
    DatasetCfg,
    EpochStats,
    TrainCfg,
    build_dataset,
    find_shard,
    save_checkpoint,
    train_on_dataset,
)
from ambit_lab.model import load_robot
from ambit_lab.oracle.dataset import read_manifest
from ambit_lab.provenance import provenance

#: Model name -> (model kind, preview).
MODEL_SET: dict[str, tuple[str, bool]] = {
    "cvae": ("cvae", True),
    "flow": ("flow", True),
    "fm": ("fm", True),
    "regressor": ("regressor", True),
    "cvae_nopreview": ("cvae", False),
}


def _named(
    on_epoch: Callable[[str, EpochStats], None] | None, name: str
) -> Callable[[EpochStats], None] | None:
    if on_epoch is None:
        return None
    return lambda e: on_epoch(name, e)


def train_model_set(
    data: str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    *,
    seed: int = 0,
    scale: str = "small",
    models: tuple[str, ...] = tuple(MODEL_SET),
    shard: str | os.PathLike[str] | None = None,
    split_seed: int = 0,
    tolerance: str = "mild",
    overwrite: bool = False,
    on_model: Callable[[str, str], None] | None = None,
    on_epoch: Callable[[str, EpochStats], None] | None = None,
) -> dict[str, Path]:
    """Train the E1/E2 models on ``data`` and write ``out_dir/<name>.pt`` (+ ``.json``).

    Args:
        data: an oracle dataset folder.
        out_dir: where the checkpoints go.
        seed: training seed of every model.
        scale: its ``train_max_epochs`` and ``train_patience`` bound training.
        models: names of :data:`MODEL_SET` to train.
        shard: the task shard (default: the manifest's, when found).
        split_seed: episode split seed (one split for every model).
        tolerance: candidates valid at this tolerance become examples.
        overwrite: retrain models whose checkpoint exists.
        on_model: called with (name, "trained" | "kept") per model.
        on_epoch: called with (name, epoch stats) during training.

    Returns:
        The checkpoint path of every requested model.
    """
    unknown = [m for m in models if m not in MODEL_SET]
    if unknown:
        raise ExperimentInputError(f"unknown models {unknown}; models: {', '.join(MODEL_SET)}")
    sc = get_scale(scale)
    root = Path(out_dir)
    root.mkdir(parents=True, exist_ok=True)
    manifest = read_manifest(Path(data))
    home = HomeFrame.from_robot(load_robot(str(manifest["robot"])))
    task_shard = find_shard(data, shard)
    datasets: dict[bool, Any] = {}
    cfg = TrainCfg(max_epochs=sc.train_max_epochs, patience=sc.train_patience, seed=seed)
    paths: dict[str, Path] = {}
    for name in models:
        kind, preview = MODEL_SET[name]
        path = root / MODEL_FILES[name]
        paths[name] = path
        if path.is_file() and not overwrite:
            if on_model is not None:
                on_model(name, "kept")
            continue
        if preview not in datasets:
            dcfg = DatasetCfg(
                tolerance=tolerance,  # type: ignore[arg-type]
                condition=ConditionCfg(preview=preview),
                split_seed=split_seed,
            )
            datasets[preview] = build_dataset(data, home, dcfg, shard=task_shard)
        ckpt, _ = train_on_dataset(
            datasets[preview], kind, cfg=cfg, on_epoch=_named(on_epoch, name)
        )
        save_checkpoint(ckpt, path)
        summary = {
            "checkpoint": str(path),
            "name": name,
            "kind": kind,
            "preview": preview,
            "robot": ckpt.robot,
            "dims": ckpt.dims,
            "model_cfg": ckpt.model_cfg,
            "data": ckpt.data,
            "split": ckpt.split.to_dict(),
            "train": ckpt.train,
            "scale": sc.to_dict(),
            "provenance": provenance(seed=seed),
        }
        path.with_suffix(".json").write_text(json.dumps(summary, indent=2) + "\n")
        if on_model is not None:
            on_model(name, "trained")
    return paths


__all__ = ["MODEL_SET", "train_model_set"]
