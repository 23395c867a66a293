"""``ambit exp``: the experiment runners (resumable) and the model set they need."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

import typer

from ambit_lab.cli.common import console, err_console, fail

app = typer.Typer(
    help="Experiments of the paper (Sec. V): run, resume, tables.", no_args_is_help=True
)


@app.command("run")
def run_cmd(
    experiment: Annotated[
        Literal["e0", "e1e2", "e4", "e3", "e5"], typer.Argument(help="Which experiment.")
    ],
    out: Annotated[Path, typer.Option("--out", help="Output folder (created, or resumed).")],
    data: Annotated[
        Path | None,
        typer.Option("--data", help="e1e2: oracle dataset the models were trained on."),
    ] = None,
    ckpt_dir: Annotated[
        list[Path] | None,
        typer.Option(
            "--ckpt-dir",
            help="e1e2: folder with cvae.pt, flow.pt, fm.pt, regressor.pt, cvae_nopreview.pt "
            "(missing ones are skipped); repeat it for models trained with other seeds. "
            "e4/e3: one folder (with b3.pt for B3); default: the shipped data/models/<robot>_*.pt.",
        ),
    ] = None,
    robot: Annotated[str, typer.Option("--robot", help="Robot; checkpoints must match.")] = "r1",
    scale: Annotated[
        Literal["tiny", "small", "paper"], typer.Option("--scale", help="Episodes, K, resamples.")
    ] = "small",
    narrow_data: Annotated[
        Path | None,
        typer.Option("--narrow-data", help="Oracle dataset of the narrow shard (second set)."),
    ] = None,
    k: Annotated[
        int | None, typer.Option("--k", help="Samples per episode (default: scale).")
    ] = None,
    episodes: Annotated[
        int | None, typer.Option("--episodes", help="Episodes per set at most (default: scale).")
    ] = None,
    seed: Annotated[
        int, typer.Option("--seed", help="e1e2: sampling and bootstrap seed; e5: encoder noise.")
    ] = 0,
    mismatch_seed: Annotated[
        int, typer.Option("--mismatch-seed", help="e5: seed of the mismatched simulated robot.")
    ] = 0,
    workers: Annotated[int, typer.Option("--workers", help="Rollout processes.")] = 1,
    executor: Annotated[
        Literal["local", "ray"],
        typer.Option("--executor", help="e4/e3: local process pool or a Ray cluster."),
    ] = "local",
    seeds: Annotated[
        int | None, typer.Option("--seeds", help="e4/e3: seeds per episode (default: scale).")
    ] = None,
    rows: Annotated[
        str | None,
        typer.Option("--rows", help="e4/e3: comma-separated row names (default: every row)."),
    ] = None,
    heldout: Annotated[
        Path | None,
        typer.Option(
            "--heldout", help="e4/e3: held-out file (default: data/heldout/<robot>_main.json)."
        ),
    ] = None,
    tuned: Annotated[
        Path | None,
        typer.Option("--tuned", help="e4/e3: tuned.json of `ambit exp tune` (planner rows)."),
    ] = None,
    from_runs: Annotated[
        Path | None,
        typer.Option(
            "--from-runs",
            help="e4/e3: an earlier run's runs.jsonl (committed under results/): episode-runs "
            "with the same key are taken from it instead of run again.",
        ),
    ] = None,
) -> None:
    """Run an experiment; re-running the same command resumes.

    e1e2: precision, P(>=1 valid of K), coverage, MMD^2, with 95% bootstrap CIs, on the
    checkpoints' held-out test split, and on the narrow shard when given; writes
    OUT/table_e1e2.json, OUT/table_e1e2.md and OUT/fig_e1.html (needs --data, --ckpt-dir).

    e5: hardware execution (Sec. V-F) on the SIMULATED supported robot, nominal and mismatched
    (link masses and CoMs, friction, armature, encoder offsets, control delay); writes
    OUT/table_e5.md, OUT/table_e5.csv, OUT/summary.json and figures (tiny: one file, small and
    paper: five).

    e0: the valid strategy set (Sec. V-A): the main shard (OUT/shard), the oracle on the
    scale's episodes (OUT/oracle, or --data), E0's figures beside the paper's (OUT/table_e0.md,
    OUT/e0_<robot>_main.json, two figures).

    e4 / e3: the closed loop (Table IV / Table V) on held-out solvable episodes: every row,
    success at mild and strict with CIs, paired counts against B1, failure breakdown, per
    family and per tercile; writes OUT/table_<exp>.json, OUT/table_<exp>.md, OUT/fig_<exp>.html
    and one file per episode-run under OUT/runs/."""
    if experiment == "e5":
        _run_e5(out, robot, scale, seed, mismatch_seed)
        return
    if experiment == "e0":
        _run_e0(out, robot, scale, data, episodes, workers, executor)
        return
    if experiment in ("e4", "e3"):
        from ambit_lab.experiments.closed_loop_run import ClosedLoopCfg

        cl = ClosedLoopCfg(
            robot=robot,
            scale=scale,
            heldout=None if heldout is None else str(heldout),
            ckpt_dir=None if not ckpt_dir else str(ckpt_dir[0]),
            episodes=episodes,
            seeds=seeds,
            rows=None if rows is None else tuple(x.strip() for x in rows.split(",") if x.strip()),
            executor=executor,
            workers=workers,
            seed=seed,
            tuned=None if tuned is None else str(tuned),
            from_runs=None if from_runs is None else str(from_runs),
        )
        _run_closed_loop(experiment, out, cl)
        return
    if data is None or not ckpt_dir:
        fail("e1e2 needs --data and --ckpt-dir")
    from ambit_lab.experiments.e1e2 import TABLE_MD, E1E2Cfg, models_in_dir, run_e1e2
    from ambit_lab.experiments.exceptions import ExperimentError
    from ambit_lab.learn import LearnError
    from ambit_lab.oracle.dataset import DatasetError

    models: list[tuple[str, str]] = []
    for folder in ckpt_dir:
        found, missing = models_in_dir(folder)
        for name in missing:
            err_console.print(f"note: {folder}: no checkpoint for {name}, skipped")
        if not found:
            fail(f"{folder}: none of the model checkpoints is there (`ambit exp train-models`)")
        models += found
    try:
        cfg = E1E2Cfg(
            robot=robot,
            data=str(data),
            narrow_data=None if narrow_data is None else str(narrow_data),
            models=tuple(models),
            scale=scale,
            k=k,
            n_episodes=episodes,
            seed=seed,
            workers=workers,
        )
        result = run_e1e2(out, cfg)
    except (ExperimentError, LearnError, DatasetError, OSError) as err:
        fail(err)
    console.print((out / TABLE_MD).read_text().split("## Definitions")[0].rstrip())
    t = result["timing"]
    console.print(
        f"{t['rollouts_this_run']} rollouts this run in {t['jobs_s']:.1f} s -> {out}/table_e1e2.*, "
        f"{out}/fig_e1.html"
    )


def _run_e0(
    out: Path,
    robot: str,
    scale: str,
    data: Path | None,
    episodes: int | None,
    workers: int,
    executor: str,
) -> None:
    from ambit_lab.experiments import e0
    from ambit_lab.model import ModelError
    from ambit_lab.oracle.dataset import DatasetError
    from ambit_lab.oracle.exceptions import OracleError
    from ambit_lab.tasks import TaskError

    try:
        e0.run(
            out,
            robot=robot,
            scale=scale,
            data=data,
            episodes=episodes,
            workers=workers,
            executor=executor,  # type: ignore[arg-type]
        )
    except (DatasetError, OracleError, ModelError, TaskError, OSError) as err:
        fail(err)
    console.print((out / e0.TABLE_MD).read_text(), markup=False, soft_wrap=True)


def _run_closed_loop(experiment: str, out: Path, cfg: object) -> None:
    from ambit_lab.experiments import e3, e4
    from ambit_lab.experiments.exceptions import ExperimentError
    from ambit_lab.learn import LearnError
    from ambit_lab.planner import PlannerError

    mod = e4 if experiment == "e4" else e3
    try:
        result = mod.run(out, cfg)
    except (ExperimentError, LearnError, PlannerError, OSError) as err:
        fail(err)
    md = (out / mod.TABLE_MD).read_text()
    console.print(md.split("## Paired")[0].rstrip(), markup=False, soft_wrap=True)
    t = result["timing"]
    console.print(
        f"{t['runs_this_session']} episode-runs this session in {t['runs_s']:.1f} s -> "
        f"{out}/{mod.TABLE_MD}, {out}/{mod.FIGURE}"
    )


def _run_e5(out: Path, robot: str, scale: str, seed: int, mismatch_seed: int) -> None:
    from ambit_lab.experiments.e5 import TABLE_MD, E5Cfg, run_e5
    from ambit_lab.experiments.exceptions import ExperimentError
    from ambit_lab.hardware import HardwareError
    from ambit_lab.hardware.mismatch import RobotMismatch
    from ambit_lab.model import ModelError

    try:
        cfg = E5Cfg(
            robot=robot, scale=scale, sim_seed=seed, mismatch=RobotMismatch(seed=mismatch_seed)
        )
        summary = run_e5(out, cfg)
    except (ExperimentError, HardwareError, ModelError, OSError) as err:
        fail(err)
    md = (out / TABLE_MD).read_text()
    console.print(md.split("## One row per log")[0].rstrip(), markup=False, soft_wrap=True)
    n = sum(c["executed"] for c in summary["candidates"])
    console.print(f"{n} files executed, {summary['n_refused']} refused -> {out}/table_e5.*")


@app.command("tune")
def tune_cmd(
    out: Annotated[Path, typer.Option("--out", help="Output folder (created, or resumed).")],
    robot: Annotated[str, typer.Option("--robot", help="Robot.")] = "r1",
    scale: Annotated[
        Literal["tiny", "small", "paper"], typer.Option("--scale", help="Bootstrap resamples.")
    ] = "small",
    episodes: Annotated[
        int | None, typer.Option("--episodes", help="Tuning episodes at most (default: all).")
    ] = None,
    ckpt_dir: Annotated[
        Path | None, typer.Option("--ckpt-dir", help="Checkpoints (default: the shipped).")
    ] = None,
    workers: Annotated[int, typer.Option("--workers", help="Rollout processes.")] = 1,
) -> None:
    """The protocol's tuning step: verification tolerance x reference weight on the held-out
    tuning episodes, chosen by the rule fixed in ambit_lab/experiments/tune.py; writes
    OUT/tuned.json for `ambit exp run e4|e3 --tuned`."""
    from ambit_lab.experiments import tune
    from ambit_lab.experiments.closed_loop_run import ClosedLoopCfg
    from ambit_lab.experiments.exceptions import ExperimentError
    from ambit_lab.learn import LearnError

    cfg = ClosedLoopCfg(
        robot=robot,
        scale=scale,
        episodes=episodes,
        seeds=1,
        ckpt_dir=None if ckpt_dir is None else str(ckpt_dir),
        workers=workers,
    )
    try:
        result = tune.run(out, cfg)
    except (ExperimentError, LearnError, OSError) as err:
        fail(err)
    for r in result["table"]["rows"]:
        console.print(
            f"{r['name']:16s} mild {r['success_mild']['mean']:.2f}  "
            f"strict {r['success_strict']['mean']:.2f}"
        )
    console.print(f"rule: {tune.RULE}")
    console.print(f"chosen: {result['chosen']} -> {out / tune.TUNED_JSON}")


@app.command("report")
def report_cmd(
    results: Annotated[Path, typer.Option("--results", help="The results folder.")] = Path(
        "results"
    ),
    out: Annotated[Path | None, typer.Option("--out", help="Default: RESULTS/REPORT.md.")] = None,
) -> None:
    """Write REPORT.md: the paper's headline figures beside ours (read from the result files)
    and a verdict per claim H1-H4 by a stated rule."""
    from ambit_lab.experiments.report import build_report

    target = out or results / "REPORT.md"
    target.write_text(build_report(results))
    console.print(f"-> {target}")


@app.command("heldout")
def heldout_cmd(
    data: Annotated[Path, typer.Option("--data", help="The oracle dataset the model saw.")],
    ckpt: Annotated[Path, typer.Option("--ckpt", help="A checkpoint: its test split.")],
    out: Annotated[Path, typer.Option("--out", help="The held-out file (.json).")],
    n_tuning: Annotated[
        int, typer.Option("--n-tuning", help="Solvable validation episodes for tuning.")
    ] = 24,
) -> None:
    """Write the held-out episodes of E4/E3 (the checkpoint's solvable test episodes, with
    their tasks, and a tuning set from its validation split) as one small file."""
    from ambit_lab.experiments.exceptions import ExperimentError
    from ambit_lab.experiments.heldout import make_heldout, write_heldout
    from ambit_lab.learn import LearnError
    from ambit_lab.oracle.dataset import DatasetError

    try:
        content = make_heldout(data, ckpt, n_tuning=n_tuning)
    except (ExperimentError, LearnError, DatasetError, OSError) as err:
        fail(err)
    write_heldout(out, content)
    console.print(
        f"{len(content['test'])} test and {len(content['tuning'])} tuning episodes -> {out}"
    )


@app.command("train-models")
def train_models_cmd(
    data: Annotated[Path, typer.Option("--data", help="An oracle dataset folder.")],
    out: Annotated[Path, typer.Option("--out", help="Folder for the checkpoints.")],
    seed: Annotated[int, typer.Option("--seed", help="Training seed.")] = 0,
    scale: Annotated[
        Literal["tiny", "small", "paper"],
        typer.Option(
            "--scale", help="tiny: 5 epochs (a smoke test); small/paper: 300, patience 30."
        ),
    ] = "small",
    shard: Annotated[
        Path | None, typer.Option("--shard", help="The task shard (default: the manifest's).")
    ] = None,
    overwrite: Annotated[bool, typer.Option("--overwrite", help="Retrain existing ones.")] = False,
    threads: Annotated[int, typer.Option("--threads", help="torch CPU threads.")] = 1,
) -> None:
    """Train the five E1/E2 models (CVAE, flow, flow matching, regressor, no-preview CVAE) on
    one dataset, seed and split; write OUT/<name>.pt and OUT/<name>.json. Existing checkpoints
    are kept unless --overwrite."""
    import math
    import time

    import torch

    from ambit_lab.experiments.exceptions import ExperimentError
    from ambit_lab.experiments.train_models import train_model_set
    from ambit_lab.learn import EpochStats, LearnError
    from ambit_lab.model import ModelError
    from ambit_lab.oracle.dataset import DatasetError

    torch.set_num_threads(threads)
    t0 = time.perf_counter()

    def on_model(name: str, what: str) -> None:
        console.print(f"{name}: {what} ({time.perf_counter() - t0:.1f} s)")

    def on_epoch(name: str, e: EpochStats) -> None:
        if e.epoch % 25 == 0:
            val = "-" if math.isnan(e.val_loss) else f"{e.val_loss:.4g}"
            console.print(f"  {name} epoch {e.epoch:4d}  loss {e.train_loss:.4g}  val {val}")

    try:
        paths = train_model_set(
            data,
            out,
            seed=seed,
            scale=scale,
            shard=shard,
            overwrite=overwrite,
            on_model=on_model,
            on_epoch=on_epoch,
        )
    except (ExperimentError, LearnError, DatasetError, ModelError, OSError, KeyError) as err:
        fail(err)
    console.print(f"{len(paths)} checkpoints in {out}: {', '.join(p.name for p in paths.values())}")
