"""``ambit train`` and ``ambit sample``: train a strategy model on an oracle dataset, and draw
body plans for a task from a checkpoint."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Annotated, Literal

import typer
from rich.table import Table

from ambit_lab.cli.common import JsonFlag, console, err_console, fail, print_json
from ambit_lab.provenance import REPO

#: The small R1 CVAE shipped in the repository (trained on data/r1_demo; see its README).
DEFAULT_CHECKPOINT = REPO / "data" / "models" / "r1_cvae.pt"


def train_cmd(
    model: Annotated[
        Literal["cvae", "flow", "fm", "regressor"], typer.Option("--model", help="Model kind.")
    ],
    data: Annotated[Path, typer.Option("--data", help="An oracle dataset folder.")],
    out: Annotated[Path, typer.Option("--out", help="Checkpoint file to write (.pt).")],
    seed: Annotated[int, typer.Option("--seed", help="Training seed (init, batches).")] = 0,
    no_preview: Annotated[
        bool, typer.Option("--no-preview", help="The no-preview ablation (current target only).")
    ] = False,
    shard: Annotated[
        Path | None,
        typer.Option("--shard", help="The task shard (default: the manifest's shard_path)."),
    ] = None,
    tolerance: Annotated[
        Literal["strict", "mild", "loose"],
        typer.Option("--tolerance", help="Candidates valid at this tolerance become examples."),
    ] = "mild",
    split_seed: Annotated[int, typer.Option("--split-seed", help="Episode split seed.")] = 0,
    epochs: Annotated[int, typer.Option("--epochs", help="Maximum epochs.")] = 300,
    patience: Annotated[int, typer.Option("--patience", help="Early-stopping patience.")] = 30,
    batch_size: Annotated[int, typer.Option("--batch-size")] = 256,
    lr: Annotated[float, typer.Option("--lr", help="Adam learning rate.")] = 1e-3,
    hidden: Annotated[int | None, typer.Option("--hidden", help="Hidden width.")] = None,
    threads: Annotated[int, typer.Option("--threads", help="torch CPU threads.")] = 1,
) -> None:
    """Train a strategy model with early stopping on the validation split; write the checkpoint
    and, beside it, a JSON summary (config, split, losses, provenance)."""
    import dataclasses

    import torch
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    from ambit_lab.codec import ConditionCfg, HomeFrame
    from ambit_lab.learn import (
        DatasetCfg,
        EpochStats,
        LearnError,
        TrainCfg,
        build_dataset,
        find_shard,
        save_checkpoint,
        train_on_dataset,
    )
    from ambit_lab.model import ModelError, load_robot
    from ambit_lab.oracle.dataset import DatasetError, read_manifest
    from ambit_lab.tasks import TaskError

    torch.set_num_threads(threads)
    try:
        manifest = read_manifest(data)
        robot = load_robot(str(manifest["robot"]))
        task_shard = find_shard(data, shard)
        if task_shard is None:
            err_console.print(
                f"note: the manifest's shard {manifest.get('shard_path')!r} was not found; "
                "using the task stored in each episode file (pass --shard to check them)"
            )
        cfg = DatasetCfg(
            tolerance=tolerance,
            condition=ConditionCfg(preview=not no_preview),
            split_seed=split_seed,
        )
        dataset = build_dataset(data, HomeFrame.from_robot(robot), cfg, shard=task_shard)
    except (DatasetError, LearnError, ModelError, TaskError, OSError, KeyError) as err:
        fail(err)
    counts = dataset.summary()["examples"]
    console.print(
        f"{dataset!r}: episodes train {len(dataset.split.train)} / val {len(dataset.split.val)}"
        f" / test {len(dataset.split.test)}, examples {counts}"
    )
    train_cfg = TrainCfg(
        max_epochs=epochs, patience=patience, batch_size=batch_size, lr=lr, seed=seed
    )
    overrides = {"hidden": hidden} if hidden is not None else None
    with Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[losses]}"),
        TimeElapsedColumn(),
        TextColumn("ETA"),
        TimeRemainingColumn(),
        console=console,
    ) as progress:
        bar = progress.add_task(f"train {model}", total=epochs, losses="")

        def on_epoch(e: EpochStats) -> None:
            val = "-" if math.isnan(e.val_loss) else f"{e.val_loss:.4g}"
            progress.update(
                bar, completed=e.epoch + 1, losses=f"loss {e.train_loss:.4g}  val {val}"
            )
            if e.epoch % 25 == 0:
                progress.console.print(
                    f"epoch {e.epoch:4d}  loss {e.train_loss:.4g}  val {val}  "
                    f"({e.elapsed_s:.2f} s/epoch)"
                )

        try:
            ckpt, result = train_on_dataset(
                dataset, model, model_cfg=overrides, cfg=train_cfg, on_epoch=on_epoch
            )
        except LearnError as err:
            fail(err)
        progress.update(bar, total=len(result.history), completed=len(result.history))
    save_checkpoint(ckpt, out)
    summary = {
        "checkpoint": str(out),
        "kind": model,
        "robot": ckpt.robot,
        "dims": ckpt.dims,
        "model_cfg": ckpt.model_cfg,
        "data": ckpt.data,
        "split": ckpt.split.to_dict(),
        "train": ckpt.train,
        "provenance": ckpt.provenance,
        "train_cfg": dataclasses.asdict(train_cfg),
    }
    out.with_suffix(".json").write_text(json.dumps(summary, indent=2) + "\n")
    console.print(
        f"best epoch {result.best_epoch} of {len(result.history)} "
        f"(val {result.best_val_loss:.4g}{', stopped early' if result.stopped_early else ''}), "
        f"{result.elapsed_s:.1f} s -> {out} ({out.stat().st_size / 1e6:.2f} MB)"
    )


def sample_cmd(
    task_file: Annotated[Path, typer.Option("--task-file", help="A task file (.json, .yaml).")],
    ckpt: Annotated[
        Path | None,
        typer.Option("--ckpt", help="A checkpoint (default: the shipped R1 CVAE)."),
    ] = None,
    t0: Annotated[float, typer.Option("--t0", help="Replan time: sample over [t0, T] [s].")] = 0.0,
    k: Annotated[int, typer.Option("--k", help="Number of samples.")] = 16,
    seed: Annotated[int, typer.Option("--seed", help="Sampling seed.")] = 0,
    robot: Annotated[
        str | None, typer.Option("--robot", help="Refuse a checkpoint for another robot.")
    ] = None,
    body_dev: Annotated[
        str | None,
        typer.Option(
            "--body-dev",
            help="Body state at t0 as 8 comma-separated deviations from home: pelvis position "
            "[m] x y z, rotation vector [rad] x y z, waist [rad] 2 (default: at home).",
        ),
    ] = None,
    as_json: JsonFlag = False,
) -> None:
    """Draw K body plans for a task from a checkpoint; print the decoded strategies and their
    strategy-space features."""
    import numpy as np
    import torch

    from ambit_lab.codec import CodecError
    from ambit_lab.learn import LearnError, Sampler, load_checkpoint
    from ambit_lab.tasks import TaskError, load_task_file

    torch.set_num_threads(1)
    path = ckpt or DEFAULT_CHECKPOINT
    body = None
    if body_dev is not None:
        try:
            body = [float(v) for v in body_dev.split(",")]
        except ValueError:
            fail(f"--body-dev: not a list of numbers: {body_dev!r}")
        if len(body) != 8:
            fail(f"--body-dev: expected 8 numbers, got {len(body)}")
    try:
        task = load_task_file(task_file)
        sampler = Sampler(load_checkpoint(path, robot=robot))
        batch = sampler.sample(
            task, k, t0_s=t0, seed=seed, body_dev=None if body is None else np.asarray(body)
        )
        strategies = sampler.strategy_dicts(batch)  # Strategy.to_dict() of each plan
        feats = sampler.features(batch)
    except (TaskError, LearnError, CodecError, OSError, ValueError) as err:
        fail(err)
    per_sample = [{name: float(v[i]) for name, v in feats.items()} for i in range(len(batch))]
    if as_json:
        print_json(
            {
                "checkpoint": str(path),
                "kind": sampler.ckpt.kind,
                "robot": sampler.ckpt.robot,
                "preview": sampler.ckpt.preview,
                "task_file": str(task_file),
                "task_id": task.task_id,
                "t0_s": t0,
                "body_dev": body,
                "k": k,
                "seed": seed,
                "strategies": strategies,
                "features": per_sample,
            }
        )
        return
    table = Table("k", *feats)
    for i, row in enumerate(per_sample):
        table.add_row(str(i), *(f"{v:.3g}" for v in row.values()))
    console.print(
        f"{k} samples from {sampler.ckpt.kind} ({path.name}, robot {sampler.ckpt.robot}) over "
        f"[{t0:.2f}, {task.duration_s:.2f}] s"
    )
    console.print(table)
