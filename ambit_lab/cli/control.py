"""``ambit track``: run the whole-body diff-IK QP kinematically over a task."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Literal, cast

import typer
from rich.table import Table

from ambit_lab.cli.common import JsonFlag, console, err_console, fail, print_json
from ambit_lab.cli.learn import DEFAULT_CHECKPOINT


def track_cmd(
    task_file: Annotated[Path, typer.Option("--task-file", help="A task file (.json, .yaml).")],
    robot: Annotated[str, typer.Option("--robot", help="Robot name (r1, g1).")] = "r1",
    mode: Annotated[
        Literal["b1", "soft", "hard", "arms_only"], typer.Option("--mode", help="QP mode.")
    ] = "b1",
    strategy: Annotated[
        Path | None, typer.Option("--strategy", help="A strategy JSON (soft, hard, arms_only).")
    ] = None,
    as_json: JsonFlag = False,
) -> None:
    """Track a task kinematically; print the worst hand errors and when they occur, t_sat,
    t_rec, the peak pelvis speed and acceleration and the minimum CoM margin."""
    from ambit_lab.control.strategy import Strategy
    from ambit_lab.control.track import frozen_body_t_sat_s, track
    from ambit_lab.model import ModelError, load_robot
    from ambit_lab.tasks import TaskError, load_task_file

    try:
        task = load_task_file(task_file)
        rob = load_robot(robot)
        plan = Strategy.load(strategy) if strategy is not None else None
        t_sat, _ = frozen_body_t_sat_s(rob, task)
        run = track(rob, task, mode, strategy=plan)
    except (TaskError, ModelError, ValueError, OSError) as err:
        fail(err)
    summary = {"robot": robot, "task_file": str(task_file), **run.summary(t_sat)}
    if as_json:
        print_json(summary)
        return
    table = Table("figure", "value")
    for key, value in summary.items():
        table.add_row(key, f"{value:.4g}" if isinstance(value, float) else str(value))
    console.print(table)


def rollout_cmd(
    task_file: Annotated[Path, typer.Option("--task-file", help="A task file (.json, .yaml).")],
    robot: Annotated[str, typer.Option("--robot", help="Robot name (r1, g1).")] = "r1",
    mode: Annotated[
        Literal["b1", "soft", "hard", "arms_only", "ambit", "b2", "b3", "b4"],
        typer.Option(
            "--mode",
            help="QP mode with a fixed plan (b1, soft, hard, arms_only), the planner (ambit) "
            "or a baseline (b2 regressor, b3 per-pose CVAE at 50 ms, b4 re-optimisation).",
        ),
    ] = "b1",
    executor: Annotated[
        Literal["torque", "pd"], typer.Option("--executor", help="Torque QP or joint PD.")
    ] = "torque",
    strategy: Annotated[
        Path | None, typer.Option("--strategy", help="A strategy JSON (soft, hard, arms_only).")
    ] = None,
    payload_kg: Annotated[
        float | None, typer.Option("--payload-kg", help="Wrist payload on both hands [kg].")
    ] = None,
    ckpt: Annotated[
        Path | None,
        typer.Option(
            "--ckpt",
            help="Model checkpoint (ambit: default the shipped R1 CVAE; "
            "b2: a regressor; b3: a per-pose CVAE from train-b3).",
        ),
    ] = None,
    sampler: Annotated[
        Literal["cvae", "flow", "fm", "any"],
        typer.Option("--sampler", help="Refuse a checkpoint of another kind (ambit)."),
    ] = "any",
    k: Annotated[int, typer.Option("--k", help="Samples per replan (ambit).")] = 16,
    replan_s: Annotated[
        float,
        typer.Option("--replan-s", help="Replan period [s]; 0: a single plan at t = 0."),
    ] = 0.5,
    latency: Annotated[
        str,
        typer.Option("--latency", help="Planning latency: zero, measured or SECONDS."),
    ] = "zero",
    execution: Annotated[
        Literal["soft", "hard"], typer.Option("--execution", help="Plan execution (ambit, b2).")
    ] = "soft",
    no_fallback: Annotated[
        bool, typer.Option("--no-fallback", help="No home fallback when nothing passes.")
    ] = False,
    constraints: Annotated[
        Path | None,
        typer.Option("--constraints", help="A constraint-set JSON (the planner's registry)."),
    ] = None,
    seed: Annotated[
        int, typer.Option("--seed", help="Seed of the run (ambit, b3: sampling; b4: restarts).")
    ] = 0,
    record: Annotated[Path | None, typer.Option("--record", help="Save the record (.npz).")] = None,
    rrd: Annotated[Path | None, typer.Option("--rrd", help="Export a rerun recording.")] = None,
    as_json: JsonFlag = False,
) -> None:
    """Execute a task in full MuJoCo dynamics; print validity per tolerance with the failing
    criteria, worst hand errors, t_sat, t_rec, the anticipation margin, torque saturation and
    the wall time against bare physics. With ``--mode ambit|b2|b3|b4`` (or b1 with
    ``--constraints``) also the planner's counts (plans, switches, fallbacks), its latency
    figures, the strategy chosen at each replan and whether the executed trajectory satisfied
    the constraints."""
    if mode in ("ambit", "b2", "b3", "b4") or (mode == "b1" and constraints is not None):
        summary, rec, rob, task = _planned_rollout(
            task_file,
            robot,
            mode,
            ckpt,
            sampler,
            k,
            replan_s,
            latency,
            execution,
            no_fallback,
            constraints,
            payload_kg,
            seed,
        )
        _finish(summary, rec, rob, task, record, rrd, as_json)
        return
    from ambit_lab.control.config import Mode
    from ambit_lab.control.model_changes import WristPayload
    from ambit_lab.control.rollout import rollout
    from ambit_lab.control.strategy import Strategy
    from ambit_lab.control.track import frozen_body_t_sat_s
    from ambit_lab.control.validity import rollout_summary
    from ambit_lab.model import ModelError, load_robot
    from ambit_lab.tasks import TaskError, load_task_file

    try:
        task = load_task_file(task_file)
        rob = load_robot(robot)
        plan = Strategy.load(strategy) if strategy is not None else None
        changes = (WristPayload(mass_kg=payload_kg),) if payload_kg else ()
        t_sat, _ = frozen_body_t_sat_s(rob, task)
        rec = rollout(
            rob, task, cast(Mode, mode), strategy=plan, executor=executor, changes=changes
        )
    except (TaskError, ModelError, ValueError, OSError) as err:
        fail(err)
    summary = {"task_file": str(task_file), **rollout_summary(rec, rob, t_sat)}
    _finish(summary, rec, rob, task, record, rrd, as_json)


def _planned_rollout(
    task_file: Path,
    robot: str,
    mode: str,
    ckpt: Path | None,
    sampler: str,
    k: int,
    replan_s: float,
    latency: str,
    execution: str,
    no_fallback: bool,
    constraints: Path | None,
    payload_kg: float | None,
    seed: int,
) -> tuple[dict[str, Any], Any, Any, Any]:
    from ambit_lab.learn import LearnError
    from ambit_lab.model import ModelError, load_robot
    from ambit_lab.planner import ConstraintSet, PlannerError
    from ambit_lab.planner.latency import LatencyCfg
    from ambit_lab.planner.methods import MethodCfg, run_method
    from ambit_lab.tasks import TaskError, load_task_file

    try:
        lat = LatencyCfg.parse(latency)
        shift = ConstraintSet.load(constraints) if constraints else ConstraintSet()
        task = load_task_file(task_file)
        cfg = MethodCfg(
            method=mode,  # type: ignore[arg-type]
            ckpt=ckpt if ckpt is not None or mode != "ambit" else DEFAULT_CHECKPOINT,
            sampler_kind=None if sampler == "any" else sampler,
            k=k,
            replan_s=replan_s if replan_s > 0 else None,
            latency=lat,
            execution=execution,  # type: ignore[arg-type]
            fallback=not no_fallback,
            constraints=shift,
            payload_kg=payload_kg or 0.0,
            seed=seed,
        )
        if mode in ("b2", "b3") and ckpt is None:
            raise PlannerError(f"--mode {mode} needs a checkpoint (--ckpt)")
        rob = load_robot(robot)
        rec, summary = run_method(rob, task, cfg)
    except (TaskError, ModelError, PlannerError, LearnError, ValueError, OSError) as err:
        fail(err)
    return {"task_file": str(task_file), **summary}, rec, rob, task


def _finish(
    summary: dict[str, Any],
    rec: Any,
    rob: Any,
    task: Any,
    record: Path | None,
    rrd: Path | None,
    as_json: bool,
) -> None:
    if record is not None:
        rec.save(record)
        summary["record"] = str(record)
    if rrd is not None:
        from ambit_lab.viz.rerun_rollout import export_rollout_rrd

        export_rollout_rrd(rec, rob, rrd, task=task)
        summary["rrd"] = str(rrd)
    if as_json:
        print_json(summary)
        return
    table = Table("tolerance", "valid", "failed criteria (first failure)")
    for name, v in summary["validity"].items():
        failed = ", ".join(f"{c} ({v['criteria'][c]['first_fail_s']:.2f} s)" for c in v["failed"])
        table.add_row(name, "yes" if v["valid"] else "no", failed or "-")
    console.print(table)
    for key in (
        "plans",
        "switches",
        "fallbacks",
        "plan_latency_ms_median",
        "plan_latency_ms_p95",
        "worst_pos_err_m",
        "worst_rot_err_deg",
        "t_sat_s",
        "t_rec_s",
        "anticipation_margin_s",
        "torque_saturation_share",
        "wall_time_s",
        "bare_physics_s",
        "ratio_to_bare_physics",
    ):
        if key in summary:
            console.print(f"{key}: {summary[key]}")
    contact = summary["self_collision"]
    if contact is not None:
        first = contact["first"]
        console.print(
            f"self-collision: first at {first['t_s']:.2f} s, {' - '.join(first['bodies'])} "
            f"({1e3 * first['depth_m']:.1f} mm deep)"
        )
        for p in contact["pairs"]:
            console.print(
                f"  {' - '.join(p['bodies'])}: from {p['first_t_s']:.2f} s, {p['steps']} steps, "
                f"max {1e3 * p['max_depth_m']:.1f} mm"
            )


def train_b3_cmd(
    data: Annotated[Path, typer.Option("--data", help="An oracle data set (folder).")],
    out: Annotated[Path, typer.Option("--out", help="Where to write the B3 checkpoint (.pt).")],
    robot: Annotated[str, typer.Option("--robot", help="Robot name (r1, g1).")] = "r1",
    shard: Annotated[
        Path | None,
        typer.Option("--shard", help="The task shard (default: the manifest's shard_path)."),
    ] = None,
    tolerance: Annotated[
        Literal["strict", "mild", "loose"],
        typer.Option("--tolerance", help="Candidates valid at this tolerance give the pairs."),
    ] = "mild",
    stride: Annotated[
        int, typer.Option("--stride", help="Every stride-th 50 ms sample of each rollout.")
    ] = 2,
    epochs: Annotated[int, typer.Option("--epochs", help="Maximum epochs.")] = 200,
    patience: Annotated[int, typer.Option("--patience", help="Early-stopping patience.")] = 20,
    batch_size: Annotated[int, typer.Option("--batch-size", help="Pairs per minibatch.")] = 512,
    lr: Annotated[float, typer.Option("--lr", help="Adam learning rate.")] = 1e-3,
    latent: Annotated[int, typer.Option("--latent", help="Latent dimensions of the CVAE.")] = 4,
    seed: Annotated[int, typer.Option("--seed", help="Training seed (init, batches).")] = 0,
    split_seed: Annotated[int, typer.Option("--split-seed", help="Episode split seed.")] = 0,
    threads: Annotated[int, typer.Option("--threads", help="torch CPU threads.")] = 1,
    as_json: JsonFlag = False,
) -> None:
    """Train B3's per-pose CVAE (current hand target -> pelvis and waist state) on the executed
    states of an oracle data set's valid candidates, split by episode, with early stopping on
    the validation split; write the checkpoint and, beside it, a JSON summary (config, split,
    losses, provenance). Progress goes to stderr, one line per epoch."""
    import dataclasses
    import json
    import math

    import torch

    from ambit_lab.codec import HomeFrame
    from ambit_lab.learn import EpochStats, LearnError, TrainCfg, find_shard
    from ambit_lab.model import ModelError, load_robot
    from ambit_lab.oracle.exceptions import OracleError
    from ambit_lab.planner import PlannerError
    from ambit_lab.planner.baselines.b3 import B3TrainCfg, b3_pairs, fit_b3

    torch.set_num_threads(threads)

    def on_epoch(e: EpochStats) -> None:
        val = "-" if math.isnan(e.val_loss) else f"{e.val_loss:.4g}"
        parts = "  ".join(f"{k} {v:.4g}" for k, v in e.parts.items())
        err_console.print(
            f"epoch {e.epoch:4d}  loss {e.train_loss:.4g}  val {val}  {parts}  "
            f"({e.elapsed_s:.2f} s/epoch)"
        )

    try:
        defaults = B3TrainCfg()
        cfg = B3TrainCfg(
            tolerance=tolerance,
            stride=stride,
            model=dataclasses.replace(defaults.model, latent_dims=latent),
            train=TrainCfg(
                max_epochs=epochs, patience=patience, batch_size=batch_size, lr=lr, seed=seed
            ),
            split_seed=split_seed,
        )
        rob = load_robot(robot)
        task_shard = find_shard(data, shard)
        pairs = b3_pairs(rob, data, cfg.tolerance, cfg.stride, task_shard)
        err_console.print(
            f"{len(pairs)} pairs from {len(set(pairs.episode.tolist()))} episodes "
            f"(stride {stride}, shard {'checked' if task_shard is not None else 'not found'})"
        )
        model = fit_b3(pairs, HomeFrame.from_robot(rob), cfg, on_epoch)
        model.save(out)
    except (ModelError, OracleError, PlannerError, LearnError, ValueError, OSError) as err:
        fail(err)
    p = model.payload
    summary = {k: p[k] for k in ("kind", "robot", "model_cfg", "dims", "data", "split")}
    summary |= {"checkpoint": str(out), "train": p["train"], "provenance": p["provenance"]}
    out.with_suffix(".json").write_text(json.dumps(summary, indent=2) + "\n")
    tr = p["train"]
    info = {
        "out": str(out),
        "pairs": p["data"]["pairs"],
        "examples": p["data"]["examples"],
        "episodes": {k: len(v) for k, v in p["split"].items() if k != "seed"},
        "epochs": tr["epochs"],
        "best_epoch": tr["best_epoch"],
        "best_val_loss": tr["best_val_loss"],
        "first_train_loss": tr["train_loss"][0],
        "last_train_loss": tr["train_loss"][-1],
        "stopped_early": tr["stopped_early"],
        "elapsed_s": tr["elapsed_s"],
    }
    if as_json:
        print_json(info)
        return
    console.print(info)
