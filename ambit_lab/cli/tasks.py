"""``ambit tasks``: make and inspect task shards, check hand-written task files."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Literal

import typer
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn
from rich.table import Table

from ambit_lab.cli.common import JsonFlag, console, err_console, fail, print_json
from ambit_lab.tasks import (
    TaskError,
    load_task_file,
    make_shard,
    read_shard,
    shard_spec,
    write_shard,
)

app = typer.Typer(
    help="Task suite: make a shard, show a shard, check a task file.", no_args_is_help=True
)


@app.command("make")
def make(
    out: Annotated[Path, typer.Option("--out", help="Folder to write the shard into.")],
    robot: Annotated[str, typer.Option("--robot", help="Robot name (r1, g1).")] = "r1",
    shard: Annotated[
        Literal["main", "narrow"], typer.Option("--shard", help="Shard kind.")
    ] = "main",
    count: Annotated[
        int | None, typer.Option("--count", min=1, help="Episodes (default: the kind's).")
    ] = None,
    seed: Annotated[int, typer.Option("--seed", min=0, help="Shard seed.")] = 0,
) -> None:
    """Draw a task shard and write episodes.parquet + shard.json into OUT."""
    spec = shard_spec(shard)
    n = spec.count if count is None else count
    try:
        with Progress(
            "[progress.description]{task.description}",
            BarColumn(),
            MofNCompleteColumn(),
            TimeElapsedColumn(),
            console=err_console,
        ) as bar:
            job = bar.add_task(f"{shard} shard, {robot}, seed {seed}", total=n)
            result = make_shard(robot, spec.cfg, seed, n, progress=lambda k: bar.advance(job, k))
        write_shard(result, out)
    except (TaskError, KeyError, ValueError) as err:
        fail(err)
    console.print(f"wrote {n} episodes to {out} (content sha256 {result.content_sha256})")


@app.command("show")
def show(
    shard_dir: Annotated[Path, typer.Argument(help="A folder written by `ambit tasks make`.")],
    as_json: JsonFlag = False,
) -> None:
    """Verify a shard's hashes and print its robot, seed, hash and episodes per family."""
    try:
        s = read_shard(shard_dir)
    except TaskError as err:
        fail(err)
    info: dict[str, Any] = {
        "robot": s.robot,
        "kind": s.kind,
        "seed": s.seed,
        "count": s.count,
        "content_sha256": s.content_sha256,
        "family_counts": s.family_counts(),
        "duration_s": {
            "min": float(s.episodes["duration_s"].min()),
            "max": float(s.episodes["duration_s"].max()),
        },
    }
    if as_json:
        print_json(info)
        return
    console.print(
        f"{s.kind} shard for {s.robot}: {s.count} episodes, seed {s.seed}, "
        f"T in [{info['duration_s']['min']:.2f}, {info['duration_s']['max']:.2f}] s"
    )
    console.print(f"content sha256 {s.content_sha256} (verified)")
    table = Table("family", "episodes")
    for family, n in info["family_counts"].items():
        table.add_row(family, str(n))
    console.print(table)


@app.command("check")
def check(
    task_file: Annotated[Path, typer.Argument(help="A task file (.json, .yaml, .yml).")],
) -> None:
    """Validate a hand-written task file; the error names the offending field."""
    try:
        task = load_task_file(task_file)
    except TaskError as err:
        fail(err)
    console.print(f"ok: {task!r}")


@app.command("stats")
def stats(
    shard_dir: Annotated[Path, typer.Argument(help="A folder written by `ambit tasks make`.")],
    as_json: JsonFlag = False,
    limit: Annotated[int | None, typer.Option(help="Only the first N episodes.")] = None,
    workers: Annotated[int | None, typer.Option(help="Processes (default: all cores).")] = None,
    out: Annotated[
        Path | None, typer.Option("--out", help="Also write the figures, with provenance, as JSON.")
    ] = None,
) -> None:
    """Frozen-body counterfactual and kinematic B1 over the shard: ``frozen_exceed_strict_frac``,
    ``t_sat_median_s``, ``b1_kinematic_mild_frac`` (overall and per family)."""
    from ambit_lab.control.task_stats import shard_episode_stats, summarize

    try:
        shard = read_shard(shard_dir)
    except (TaskError, OSError) as err:
        fail(err)
    rows = shard_episode_stats(shard, workers=workers, limit=limit, progress=not as_json)
    summary = {"shard": str(shard_dir), "robot": shard.robot, "seed": shard.seed, **summarize(rows)}
    if out is not None:
        from ambit_lab.provenance import write_json_with_provenance

        write_json_with_provenance(out, summary, shard_content_sha256=shard.content_sha256)
    if as_json:
        print_json(summary)
        return
    table = Table("family", "episodes", "frozen > strict", "b1 kinematic mild", "b1 strict")
    for fam, f in summary["per_family"].items():
        table.add_row(
            fam,
            str(f["count"]),
            f"{f['frozen_exceed_strict_frac']:.2f}",
            f"{f['b1_kinematic_mild_frac']:.2f}",
            f"{f['b1_kinematic_strict_frac']:.2f}",
        )
    console.print(table)
    console.print(
        f"all: frozen > strict {summary['frozen_exceed_strict_frac']:.3f}, t_sat median "
        f"{summary['t_sat_median_s']} s, b1 kinematic mild {summary['b1_kinematic_mild_frac']:.3f}"
    )
