"""``ambit hw``: seal, verify and gate command files; simulate, import and analyse encoder logs.

Exit codes: 0 success; 1 refused (a broken seal, a failed gate); 2 bad input.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Literal

import typer
from rich.markup import escape
from rich.table import Table

from ambit_lab.cli.common import JsonFlag, console, err_console, fail, print_json

if TYPE_CHECKING:
    from ambit_lab.hardware import CommandFile

app = typer.Typer(
    help="Hardware: sealed command files, the gate, supported simulation, encoder-log analysis.",
    no_args_is_help=True,
)


def _load_sealed(path: Path) -> CommandFile:
    from ambit_lab.hardware import CommandFileError, SealError, load_command_file

    try:
        return load_command_file(path)
    except SealError as err:
        fail(err, code=1)
    except (CommandFileError, OSError) as err:
        fail(err)


@app.command("seal")
def seal(
    out: Annotated[Path, typer.Option("--out", help="Command file to write (.json).")],
    task_file: Annotated[
        Path | None, typer.Option("--task-file", help="A task file (else a shard episode).")
    ] = None,
    episode: Annotated[int, typer.Option("--episode", min=0, help="Shard episode.")] = 0,
    seed: Annotated[int, typer.Option("--seed", min=0, help="Shard seed.")] = 0,
    count: Annotated[int, typer.Option("--count", min=1, help="Shard episode count.")] = 20,
    robot: Annotated[str, typer.Option("--robot", help="Robot name.")] = "r1",
    mode: Annotated[
        Literal["b1", "soft", "hard", "arms_only"], typer.Option("--mode", help="QP mode.")
    ] = "b1",
    strategy: Annotated[
        Path | None, typer.Option("--strategy", help="Strategy JSON (soft, hard, arms_only).")
    ] = None,
    strategy_name: Annotated[
        str | None, typer.Option("--strategy-name", help="Name in the header (default: mode).")
    ] = None,
    com_shrink_m: Annotated[
        float | None, typer.Option("--com-shrink-m", help="Planner support-polygon shrink [m].")
    ] = None,
    joint_limit_margin_rad: Annotated[
        float | None, typer.Option("--joint-limit-margin-rad", help="Planner limit margin [rad].")
    ] = None,
    kinematic: Annotated[
        bool, typer.Option("--kinematic", help="Execute with the diff-IK QP only (no dynamics).")
    ] = False,
) -> None:
    """Execute a strategy in full dynamics (diff-IK QP + torque QP in MuJoCo; ``--kinematic``:
    the diff-IK QP alone) and write the executed joint trajectory as a sealed command file."""
    from dataclasses import replace

    from ambit_lab.control import MILD, KinematicRun, Strategy, WbikCfg, track
    from ambit_lab.control.record import RolloutRecord
    from ambit_lab.control.rollout import RolloutCfg, rollout
    from ambit_lab.control.validity import validity
    from ambit_lab.hardware import command_file_from_run, save_command_file
    from ambit_lab.model import ModelError, load_robot
    from ambit_lab.tasks import TaskError, TaskSuiteCfg, load_task_file, make_shard

    cfg = WbikCfg()
    if com_shrink_m is not None:
        cfg = replace(cfg, com_shrink_m=com_shrink_m)
    if joint_limit_margin_rad is not None:
        cfg = replace(cfg, joint_limit_margin_rad=joint_limit_margin_rad)
    try:
        rob = load_robot(robot)
        if task_file is not None:
            task = load_task_file(task_file)
            source = str(task_file)
        else:
            if episode >= count:
                fail(f"--episode {episode} is outside the shard's {count} episodes")
            task = make_shard(robot, TaskSuiteCfg(), seed=seed, count=count).task(episode)
            source = f"{robot}/main/seed{seed}/count{count}/ep{episode}"
        plan = Strategy.load(strategy) if strategy is not None else None
        if kinematic:
            run: KinematicRun | RolloutRecord = track(rob, task, mode, strategy=plan, cfg=cfg)
        else:
            run = rollout(rob, task, mode, strategy=plan, cfg=RolloutCfg(wbik=cfg))
            verdict = validity(run, rob, MILD)
            if not verdict.valid:
                err_console.print(
                    f"[yellow]warning:[/yellow] the execution is not valid at the "
                    f"mild tolerance (failed: {', '.join(verdict.failed)})"
                )
        cmd = command_file_from_run(
            rob, run, source_episode=source, source_strategy=strategy_name or mode
        )
        save_command_file(cmd, out)
    except (TaskError, ModelError, ValueError, OSError) as err:
        fail(err)
    console.print(f"sealed {out}: {cmd.n_samples} samples, {cmd.duration_s:.2f} s")
    console.print(f"sha256 {cmd.sha256}")


@app.command("verify")
def verify(
    file: Annotated[Path, typer.Argument(help="A command file.")],
    as_json: JsonFlag = False,
) -> None:
    """Check a command file's seal (exit 1 if broken)."""
    from ambit_lab.hardware import verify_seal

    try:
        report = verify_seal(file)
    except OSError as err:
        fail(err)
    if as_json:
        print_json({"file": str(file), **report.to_dict()})
    elif report.ok:
        console.print(f"seal intact: {report.stored}")
    else:
        err_console.print(f"[red]seal broken:[/red] {report.reason}")
    if not report.ok:
        raise typer.Exit(code=1)


@app.command("gate")
def gate(
    file: Annotated[Path, typer.Argument(help="A command file.")],
    as_json: JsonFlag = False,
) -> None:
    """Re-check a sealed command file against the inflated margins; exit 1 with every failure
    (check, joint, time, margin) if any check fails. A broken seal is refused first."""
    from ambit_lab.hardware import gate_command
    from ambit_lab.model import ModelError, load_robot

    cmd = _load_sealed(file)
    try:
        report = gate_command(load_robot(cmd.header.robot), cmd)
    except ModelError as err:
        fail(err)
    if as_json:
        print_json({"file": str(file), **report.to_dict()})
    else:
        for f in report.failures:
            err_console.print(f"[red]FAIL[/red] {f.message()}")
        table = Table("check", "worst margin", "unit")
        for check, (margin, unit) in report.worst_margin.items():
            table.add_row(check, f"{margin:.4g}", unit)
        console.print(table)
        verdict = "[green]PASS[/green]" if report.passed else "[red]REFUSED[/red]"
        console.print(f"{verdict} {file} ({report.n_samples} samples, sha256 {report.sha256})")
    if not report.passed:
        raise typer.Exit(code=1)


@app.command("simulate")
def simulate(
    file: Annotated[Path, typer.Argument(help="A command file.")],
    out: Annotated[Path, typer.Option("--out", help="Encoder log to write (.parquet).")],
    feedforward: Annotated[
        bool, typer.Option("--feedforward", help="Add the model's waist and arm gravity torque.")
    ] = False,
    seed: Annotated[int, typer.Option("--seed", min=0, help="Encoder-noise seed.")] = 0,
) -> None:
    """Gate the file, then execute it on the supported robot in MuJoCo (joint PD at the
    hardware gains, 500 Hz, encoder noise); write a SIMULATED log."""
    from ambit_lab.hardware import GateRefusedError, SupportedSimCfg, simulate_supported, write_log
    from ambit_lab.model import ModelError, load_robot

    cmd = _load_sealed(file)
    try:
        log = simulate_supported(
            load_robot(cmd.header.robot), cmd, SupportedSimCfg(feedforward=feedforward, seed=seed)
        )
        write_log(log, out)
    except GateRefusedError as err:
        fail(err, code=1)
    except (ModelError, OSError) as err:
        fail(err)
    console.print(f"wrote SIMULATED log {out}: {len(log)} samples, feedforward={feedforward}")


@app.command("analyze")
def analyze_cmd(
    log_file: Annotated[Path, typer.Argument(help="An encoder log (.parquet).")],
    plan: Annotated[Path, typer.Option("--plan", help="The command file the log executed.")],
    as_json: JsonFlag = False,
    rrd: Annotated[
        Path | None, typer.Option("--rrd", help="Also write a rerun recording here.")
    ] = None,
) -> None:
    """Analyse a log against its plan: pelvis excursion, hand and joint errors, correlations,
    the gravity offset tau/kp, the support check (Table V of the paper)."""
    from ambit_lab.hardware import HardwareError, analyze, read_log
    from ambit_lab.hardware.rerun_log import write_rrd
    from ambit_lab.model import ModelError, load_robot

    cmd = _load_sealed(plan)
    try:
        log = read_log(log_file)
        result = analyze(load_robot(cmd.header.robot), log, cmd)
        if rrd is not None:
            write_rrd(log, cmd, result, rrd)
    except (HardwareError, ModelError, OSError) as err:
        fail(err)
    figures = {"log": str(log_file), "plan": str(plan), **result.to_dict()}
    if as_json:
        print_json(figures)
        return
    kind = "SIMULATED" if result.simulated else "robot"
    table = Table("figure", "value", title=f"{kind} log, supported={result.supported}")
    for key, value in result.row().items():
        text = f"{value:.4g}" if isinstance(value, float) and math.isfinite(value) else str(value)
        table.add_row(escape(key), text)
    table.add_row("support carried the weight", str(result.support_carried_weight))
    console.print(table)


@app.command("import")
def import_cmd(
    fmt: Annotated[Literal["csv", "mcap"], typer.Argument(help="Input format.")],
    src: Annotated[Path, typer.Argument(help="Input file.")],
    out: Annotated[Path, typer.Option("--out", help="Encoder log to write (.parquet).")],
    robot: Annotated[str | None, typer.Option("--robot", help="Header: robot.")] = None,
    command_sha256: Annotated[
        str | None, typer.Option("--command-sha256", help="Header: the executed file's seal.")
    ] = None,
    supported: Annotated[
        bool | None, typer.Option("--supported/--not-supported", help="Header: supported?")
    ] = None,
    simulated: Annotated[
        bool | None, typer.Option("--simulated/--real", help="Header: simulated?")
    ] = None,
    layout: Annotated[
        Literal["project", "unitree_hg", "joint_state"] | None,
        typer.Option("--layout", help="MCAP topic layout (default: detected from the topics)."),
    ] = None,
    state_topic: Annotated[
        str | None, typer.Option("--state-topic", help="MCAP: the state topic, if several.")
    ] = None,
    command_topic: Annotated[
        str | None, typer.Option("--command-topic", help="MCAP: the LowCmd topic, if several.")
    ] = None,
    imu_topic: Annotated[
        str | None, typer.Option("--imu-topic", help="MCAP: the Imu topic, if several.")
    ] = None,
) -> None:
    """Import a CSV or MCAP (ROS 2) log into the native parquet format. Header fields given as
    options override (or, for a file without an ambit header, supply) the file's. An MCAP bag
    may be the project's own, Unitree's /lowstate (+ /lowcmd) or a sensor_msgs/JointState
    recording (+ Imu); the layout and the gains' source are printed."""
    from ambit_lab.hardware import LogImportError, LogSchemaError, import_csv, write_log
    from ambit_lab.hardware.importers import read_mcap
    from ambit_lab.model import ModelError, load_robot_cfg

    given: dict[str, object] = {}
    try:
        if robot is not None:
            given["robot"] = robot
            given["joint_names"] = list(load_robot_cfg(robot).joint_names)
        if command_sha256 is not None:
            given["command_sha256"] = command_sha256
        if supported is not None:
            given["supported"] = supported
        if simulated is not None:
            given["simulated"] = simulated
        if fmt == "csv":
            log = import_csv(src, header=given or None)
        else:
            res = read_mcap(
                src,
                header=given or None,
                layout=layout,
                state_topic=state_topic,
                command_topic=command_topic,
                imu_topic=imu_topic,
            )
            log = res.log
            topics = ", ".join(f"{k} {v}" for k, v in res.topics.items())
            console.print(f"layout {res.layout} ({escape(topics)})")
            detail = log.header.meta.get("gains_detail", "the command topics")
            console.print(f"gains from {res.gains_source}: {escape(str(detail))}")
            for note in res.notes:
                err_console.print(f"[yellow]note:[/yellow] {escape(note)}")
        write_log(log, out)
    except (LogImportError, LogSchemaError, ModelError, OSError) as err:
        fail(err)
    console.print(f"imported {src} -> {out}: {escape(repr(log))}")


if __name__ == "__main__":
    app()
