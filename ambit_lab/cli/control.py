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
