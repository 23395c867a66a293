"""Running the oracle over a task shard: a local process pool (default) or Ray, one code path.

Workers compute episodes (:func:`ambit_lab.oracle.episode.run_episode`); the parent process
streams each finished episode to its file as it arrives, so whatever finished is on disk when
the run stops. Resuming skips finished episodes (see :mod:`ambit_lab.oracle.dataset`).
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rich.console import Console

from ambit_lab.control.tolerance import tolerance_column
from ambit_lab.model import shared_robot
from ambit_lab.oracle.dataset import (
    check_resumable,
    clean_partial,
    done_episodes,
    episode_seed,
    read_episode,
    read_manifest,
    write_episode,
    write_manifest,
)
from ambit_lab.oracle.episode import EpisodeResult, OracleCfg, run_episode
from ambit_lab.parallel import Executor, job_progress, stream
from ambit_lab.tasks import Shard, Task


def _work(
    robot_name: str, episode: int, task: Task, seed: int, cfg: OracleCfg
) -> tuple[int, EpisodeResult]:
    return episode, run_episode(shared_robot(robot_name), task, seed, cfg)


@dataclass(frozen=True)
class RunReport:
    """What a run did: episodes computed now, skipped (already on disk), requested, seconds."""

    computed: list[int]
    skipped: list[int]
    requested: int
    elapsed_s: float
    removed_partial: int


def run_oracle(
    shard: Shard,
    out: str | os.PathLike[str],
    *,
    episodes: list[int],
    seed: int = 0,
    cfg: OracleCfg | None = None,
    executor: Executor = "local",
    workers: int | None = None,
    address: str | None = None,
    progress: bool = True,
    manifest_extra: dict[str, Any] | None = None,
) -> RunReport:
    """Run (or resume) the oracle on ``episodes`` of ``shard``, writing to ``out``.

    Raises:
        DatasetError: ``out`` holds a dataset of a different run.
    """
    cfg = cfg or OracleCfg()
    root = Path(out)
    t0 = time.perf_counter()
    manifest = {
        "robot": shard.robot,
        "shard_sha256": shard.content_sha256,
        "shard_kind": shard.kind,
        "shard_seed": shard.seed,
        "seed": seed,
        "cfg": cfg.to_dict(),
        **(manifest_extra or {}),
    }
    if (root / "manifest.json").is_file():
        check_resumable(read_manifest(root), manifest)
    else:
        write_manifest(root, manifest)
    removed = clean_partial(root) if (root / "episodes").is_dir() else []
    done = done_episodes(root)
    for path in done.values():  # a damaged file is reported, never silently skipped or reread
        read_episode(path)
    todo = [e for e in episodes if e not in done]
    skipped = [e for e in episodes if e in done]
    jobs = [(shard.robot, e, shard.task(e), episode_seed(seed, e), cfg) for e in todo]
    workers = workers or os.cpu_count() or 1
    results = stream(_work, jobs, executor=executor, workers=workers, address=address)
    computed: list[int] = []
    n_valid = n_cands = 0
    console = Console(stderr=True)
    if skipped and progress:
        console.print(
            f"resuming: {len(skipped)} of {len(episodes)} episodes already on disk, "
            f"skipped; {len(removed)} partial files removed"
        )
    with job_progress("oracle", "ep", console, enabled=progress, extra=("valid",)) as bar:
        job = bar.add_task("oracle", total=len(jobs), rate="-", valid="-")
        for episode, result in results:
            write_episode(root, episode, result)
            computed.append(episode)
            n_valid += int(result.valid[:, tolerance_column("mild")].sum())
            n_cands += result.n_candidates
            minutes = (time.perf_counter() - t0) / 60.0
            bar.update(
                job,
                advance=1,
                rate=f"{len(computed) / minutes:.1f}",
                valid=f"{n_valid / max(n_cands, 1):.2f} (mild)",
            )
    return RunReport(
        sorted(computed), skipped, len(episodes), time.perf_counter() - t0, len(removed)
    )
