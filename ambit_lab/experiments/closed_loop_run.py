"""Running a closed-loop experiment (E4, E3): its configuration, the checkpoints it uses (the
shipped ones, or a folder of ``ambit exp train-models``), the held-out episodes, the runs
(:mod:`ambit_lab.experiments.closed_loop`) and the table
(:mod:`ambit_lab.experiments.closed_loop_table`), as one result dict with provenance.
"""

from __future__ import annotations

import os
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

from ambit_lab.experiments.closed_loop import (
    Row,
    RunJob,
    execute,
    load_results,
    plan_runs,
    seed_from_export,
    write_runs_jsonl,
)
from ambit_lab.experiments.closed_loop_table import closed_loop_table
from ambit_lab.experiments.e1e2 import MODEL_FILES
from ambit_lab.experiments.exceptions import ExperimentInputError
from ambit_lab.experiments.heldout import HeldoutSet, default_heldout, load_heldout
from ambit_lab.experiments.scale import get_scale
from ambit_lab.parallel import Executor
from ambit_lab.provenance import REPO, provenance

#: Model name -> checkpoint file: the strategy models of ``ambit exp train-models`` and B3
#: (shipped as ``data/models/<robot>_<file>``).
SHIPPED = {**MODEL_FILES, "b3": "b3.pt"}


def shipped_models(robot: str) -> dict[str, Path]:
    """The shipped checkpoints of a robot (those that exist): ``data/models/<robot>_<file>``."""
    root = REPO / "data" / "models"
    out = {n: root / f"{robot}_{f}" for n, f in SHIPPED.items()}
    return {n: p for n, p in out.items() if p.is_file()}


def models_from_dir(ckpt_dir: str | os.PathLike[str]) -> dict[str, Path]:
    """The checkpoints of a folder written by ``ambit exp train-models`` (``<name>.pt``)."""
    root = Path(ckpt_dir)
    return {n: root / f for n, f in SHIPPED.items() if (root / f).is_file()}


def select_rows(all_rows: list[Row], names: tuple[str, ...] | None) -> list[Row]:
    """The rows called ``names`` (all when None); an unknown name lists the rows."""
    if names is None:
        return all_rows
    known = {r.name: r for r in all_rows}
    bad = [n for n in names if n not in known]
    if bad:
        raise ExperimentInputError(f"unknown rows {bad}; rows: {', '.join(known)}")
    return [known[n] for n in names]


@dataclass(frozen=True, kw_only=True)
class ClosedLoopCfg:
    """One closed-loop experiment run (E4, E3).

    Attributes:
        robot: robot name.
        scale: ``tiny``, ``small`` or ``paper`` (episodes, seeds, bootstrap resamples).
        heldout: the held-out file (default: the robot's shipped one).
        ckpt_dir: a folder of ``ambit exp train-models`` checkpoints (default: the shipped ones).
        episodes: held-out test episodes at most (None: the scale's).
        seeds: replicates per episode (None: the scale's).
        rows: row names to run (None: every row of the experiment).
        reference: the row that paired counts are against.
        executor, workers: where the episode-runs run.
        seed: the base seed.
        tuned: a ``tuned.json`` of ``ambit exp tune``: its hyperparameters go into every row of
            the planner (method ``ambit``); None: the defaults.
        from_runs: a ``runs.jsonl`` of an earlier run of the same experiment (the committed
            export): its episode-runs with a job's exact key are taken as finished
            (:func:`~ambit_lab.experiments.closed_loop.seed_from_export`), so a run resumes
            on a new machine; None: only the files under ``out/runs``.
    """

    robot: str = "r1"
    scale: str = "small"
    heldout: str | None = None
    ckpt_dir: str | None = None
    episodes: int | None = None
    seeds: int | None = None
    rows: tuple[str, ...] | None = None
    reference: str = "b1"
    executor: Executor = "local"
    workers: int = 1
    seed: int = 0
    tuned: str | None = None
    from_runs: str | None = None

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def run_closed_loop(
    experiment: str,
    out: str | os.PathLike[str],
    rows: list[Row],
    cfg: ClosedLoopCfg,
    *,
    progress: bool = True,
    on_done: Any = None,
    heldout: HeldoutSet | None = None,
) -> dict[str, Any]:
    """Run (or resume) a closed-loop experiment and return its result dict (not yet written);
    ``heldout`` replaces the configured held-out set (the tuning step runs on its tuning
    episodes)."""
    root = Path(out)
    root.mkdir(parents=True, exist_ok=True)
    scale = get_scale(cfg.scale)
    heldout_path = Path(cfg.heldout) if cfg.heldout else default_heldout(cfg.robot)
    heldout = heldout or load_heldout(heldout_path, cfg.robot)
    tuned: dict[str, float] = {}
    if cfg.tuned:
        from ambit_lab.experiments.tune import load_tuned

        tuned = load_tuned(cfg.tuned)
        rows = [
            replace(r, spec=r.spec | tuned) if r.spec.get("method") == "ambit" else r for r in rows
        ]
    models = models_from_dir(cfg.ckpt_dir) if cfg.ckpt_dir else shipped_models(cfg.robot)
    n_ep = cfg.episodes if cfg.episodes is not None else scale.closed_loop_episodes
    seeds = cfg.seeds if cfg.seeds is not None else scale.closed_loop_seeds
    episodes = list(heldout.test[:n_ep])
    if not episodes:
        raise ExperimentInputError(f"{heldout_path}: no held-out test episode")
    jobs: list[RunJob] = plan_runs(
        experiment, root, rows, heldout, episodes, seeds=seeds, models=models, base_seed=cfg.seed
    )
    if cfg.from_runs:
        n = seed_from_export(jobs, Path(cfg.from_runs))
        if progress:
            from rich.console import Console

            Console(stderr=True).print(f"{cfg.from_runs}: {n} episode-runs taken from the export")
    timing = execute(
        experiment,
        root,
        jobs,
        executor=cfg.executor,
        workers=cfg.workers,
        progress=progress,
        on_done=on_done,
    )
    results = load_results(root, jobs)
    write_runs_jsonl(root, results)
    table = closed_loop_table(
        rows,
        results,
        reference=cfg.reference,
        n_resamples=scale.n_bootstrap,
    )
    return {
        "experiment": experiment,
        "robot": cfg.robot,
        "scale": cfg.scale,
        "episodes": len(episodes),
        "seeds": seeds,
        "config": cfg.to_dict(),
        "heldout": {"path": str(heldout_path), "sha256": heldout.sha256, "episodes": episodes},
        "heldout_data": heldout.data,
        "models": {n: str(p) for n, p in models.items()},
        "tuned": tuned,
        "table": table,
        "timing": timing,
        "provenance": provenance(seed=cfg.seed, scale=scale.to_dict()),
    }


__all__ = [
    "SHIPPED",
    "ClosedLoopCfg",
    "models_from_dir",
    "run_closed_loop",
    "select_rows",
    "shipped_models",
]
