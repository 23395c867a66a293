"""``ambit track``: run the whole-body diff-IK QP kinematically over a task."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

import typer
from rich.table import Table

from ambit_lab.cli.common import JsonFlag, console, fail, print_json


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
        Literal["b1", "soft", "hard", "arms_only"], typer.Option("--mode", help="QP mode.")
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
    record: Annotated[Path | None, typer.Option("--record", help="Save the record (.npz).")] = None,
    rrd: Annotated[Path | None, typer.Option("--rrd", help="Export a rerun recording.")] = None,
    as_json: JsonFlag = False,
) -> None:
    """Execute a task in full MuJoCo dynamics; print validity per tolerance with the failing
    criteria, worst hand errors, t_sat, t_rec, the anticipation margin, torque saturation and
    the wall time against bare physics."""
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
        rec = rollout(rob, task, mode, strategy=plan, executor=executor, changes=changes)
    except (TaskError, ModelError, ValueError, OSError) as err:
        fail(err)
    summary = {"task_file": str(task_file), **rollout_summary(rec, rob, t_sat)}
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
