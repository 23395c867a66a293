"""``ambit oracle``: run the oracle over a task shard (resumable; local pool or Ray), E0 stats."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

import typer
from rich.table import Table

from ambit_lab.cli.common import JsonFlag, console, fail, print_json
from ambit_lab.control.tolerance import TOLERANCE_NAMES

app = typer.Typer(
    help="Oracle: validated candidate strategies per episode, and E0.", no_args_is_help=True
)


@app.command("run")
def run(
    shard: Annotated[Path, typer.Option("--shard", help="A task shard (`ambit tasks make`).")],
    out: Annotated[Path, typer.Option("--out", help="Dataset folder (created, or resumed).")],
    robot: Annotated[str, typer.Option("--robot", help="Robot name; must match the shard.")] = "r1",
    episodes: Annotated[int | None, typer.Option("--episodes", help="First N episodes.")] = None,
    only: Annotated[
        str | None,
        typer.Option("--only", help="Only these episode indices, comma-separated (e.g. 0,5,7)."),
    ] = None,
    executor: Annotated[Literal["local", "ray"], typer.Option("--executor")] = "local",
    workers: Annotated[int | None, typer.Option("--workers", help="Local processes.")] = None,
    address: Annotated[str | None, typer.Option("--address", help="Ray cluster address.")] = None,
    seed: Annotated[int, typer.Option("--seed", help="Oracle seed.")] = 0,
    candidates: Annotated[
        Literal["full", "tiny"],
        typer.Option("--candidates", help="full: the 41 of the paper; tiny: 5 (CI)."),
    ] = "full",
) -> None:
    """Generate, execute and label every candidate of each episode; write one file per episode
    atomically. Re-running the same command resumes where it stopped."""
    from ambit_lab.oracle.candidates import CandidateCfg
    from ambit_lab.oracle.dataset import DatasetError
    from ambit_lab.oracle.episode import OracleCfg
    from ambit_lab.oracle.runner import run_oracle
    from ambit_lab.provenance import provenance
    from ambit_lab.tasks import TaskError, read_shard

    try:
        tasks = read_shard(shard)
    except (TaskError, OSError) as err:
        fail(err)
    if tasks.robot != robot:
        fail(f"the shard is for robot {tasks.robot!r}, not {robot!r}")
    n = len(tasks) if episodes is None else min(episodes, len(tasks))
    chosen = list(range(n))
    if only is not None:
        try:
            chosen = sorted({int(e) for e in only.split(",") if e.strip()})
        except ValueError:
            fail(f"--only {only!r}: expected comma-separated episode indices, e.g. 0,5,7")
        bad = [e for e in chosen if not 0 <= e < len(tasks)]
        if bad:
            fail(f"--only: episodes {bad} are outside the shard's 0..{len(tasks) - 1}")
    cand = (
        CandidateCfg()
        if candidates == "full"
        else CandidateCfg(n_warp=1, n_nullspace=1, n_sobol=1, n_offset=1)
    )
    try:
        report = run_oracle(
            tasks,
            out,
            episodes=chosen,
            seed=seed,
            cfg=OracleCfg(candidates=cand),
            executor=executor,
            workers=workers,
            address=address,
            manifest_extra={"shard_path": str(shard), "provenance": provenance(seed=seed)},
        )
    except DatasetError as err:
        fail(err)
    console.print(
        f"{len(report.computed)} episodes computed, {len(report.skipped)} skipped (already done), "
        f"{report.removed_partial} partial files removed, {report.elapsed_s:.1f} s"
    )


@app.command("stats")
def stats(
    data: Annotated[Path, typer.Argument(help="An oracle dataset folder.")],
    as_json: JsonFlag = False,
    out: Annotated[
        Path | None, typer.Option("--out", help="Also write JSON (with provenance).")
    ] = None,
    figures: Annotated[
        Path | None, typer.Option("--figures", help="Write the E0 plotly figures (HTML) here.")
    ] = None,
) -> None:
    """E0 over a dataset: valid per episode, unsolvable share, distinct strategies, multimodal
    share, silhouette at k=2, TwoNN dimension, validity against planned pelvis speed and
    anticipation margin."""

    from ambit_lab.experiments.e0_stats import e0_stats
    from ambit_lab.oracle.dataset import DatasetError, load_dataset
    from ambit_lab.provenance import write_json_with_provenance

    try:
        manifest, episodes = load_dataset(data)
        summary = {
            "dataset": str(data),
            "robot": manifest["robot"],
            **e0_stats(list(episodes.values())),
        }
    except (DatasetError, ValueError) as err:
        fail(err)
    if out is not None:
        write_json_with_provenance(out, summary)
    if figures is not None:
        from ambit_lab.experiments.e0_figures import counts_figure, validity_curves_figure

        figures.mkdir(parents=True, exist_ok=True)
        validity_curves_figure(summary).write_html(
            figures / "e0_validity.html", include_plotlyjs="cdn"
        )
        counts_figure(list(episodes.values())).write_html(
            figures / "e0_counts.html", include_plotlyjs="cdn"
        )
    if as_json:
        print_json(summary)
        return
    table = Table("figure", *TOLERANCE_NAMES)
    for key in (
        "valid_per_episode_mean",
        "unsolvable_share",
        "distinct_per_solvable_mean",
        "multimodal_share_of_solvable",
        "silhouette_k2",
        "twonn_dimension",
    ):
        table.add_row(
            key,
            *(
                f"{summary[t][key]:.3g}" if summary[t][key] is not None else "-"
                for t in TOLERANCE_NAMES
            ),
        )
    console.print(table)
    m = summary["validity_vs_anticipation_margin_strict"]
    console.print(f"strict validity: early recruiters {m['early']}, late {m['late']}")
