"""Kinematic statistics of a task shard: how often the frozen body fails, when the arms
saturate, and how often the reactive B1 QP tracks (the figures that set the task ranges)."""

from __future__ import annotations

import math
import multiprocessing as mp
import os
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeRemainingColumn

from ambit_lab.control.config import WbikCfg
from ambit_lab.control.tolerance import MILD, STRICT
from ambit_lab.control.track import frozen_body_t_sat_s, track
from ambit_lab.model import Robot, load_robot
from ambit_lab.tasks import Shard, Task

_ROBOT: Robot | None = None


def episode_stats(robot: Robot, task: Task, cfg: WbikCfg | None = None) -> dict[str, Any]:
    """Frozen-body counterfactual and kinematic B1 run of one episode."""
    t_sat, frozen = frozen_body_t_sat_s(robot, task, cfg)
    b1 = track(robot, task, "b1", cfg=cfg)
    return {
        "task_id": task.task_id,
        "family": task.family,
        "t_sat_s": t_sat,
        "frozen_exceeds_strict": math.isfinite(t_sat),
        "frozen_worst_pos_err_m": float(frozen.err_pos_m.max()),
        "b1_within_mild": bool(MILD.within(b1.err_pos_m, b1.err_rot_rad).all()),
        "b1_within_strict": bool(STRICT.within(b1.err_pos_m, b1.err_rot_rad).all()),
        "b1_worst_pos_err_m": float(b1.err_pos_m.max()),
        "b1_t_rec_s": b1.t_rec_s(),
        "b1_peak_pelvis_speed_mps": float(b1.pelvis_speed_mps().max(initial=0.0)),
    }


def _init_worker(robot_name: str) -> None:
    global _ROBOT
    _ROBOT = load_robot(robot_name)


def _run_one(task: Task) -> dict[str, Any]:
    assert _ROBOT is not None
    return episode_stats(_ROBOT, task)


def shard_episode_stats(
    shard: Shard, *, workers: int | None = None, limit: int | None = None, progress: bool = True
) -> list[dict[str, Any]]:
    """``episode_stats`` of every episode (or the first ``limit``), over a process pool."""
    tasks = list(shard.tasks())[:limit]
    workers = workers or os.cpu_count() or 1
    out: list[dict[str, Any]] = []
    with (
        Progress(
            "[progress.description]{task.description}",
            BarColumn(),
            MofNCompleteColumn(),
            TimeRemainingColumn(),
            disable=not progress,
        ) as bar,
        ProcessPoolExecutor(
            workers,
            mp_context=mp.get_context("spawn"),
            initializer=_init_worker,
            initargs=(shard.robot,),
        ) as pool,
    ):
        job = bar.add_task("frozen body + b1", total=len(tasks))
        for row in pool.map(_run_one, tasks, chunksize=4):
            out.append(row)
            bar.advance(job)
    return out


def summarize(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Shard figures: counts per family, ``frozen_exceed_strict_frac``, ``t_sat_median_s``,
    ``b1_kinematic_mild_frac`` (and per family)."""
    fams = sorted({r["family"] for r in rows})
    t_sat = np.array([r["t_sat_s"] for r in rows if math.isfinite(r["t_sat_s"])])

    def frac(key: str, subset: list[dict[str, Any]]) -> float:
        return float(np.mean([r[key] for r in subset])) if subset else math.nan

    per_family = {
        f: {
            "count": len(sub := [r for r in rows if r["family"] == f]),
            "frozen_exceed_strict_frac": frac("frozen_exceeds_strict", sub),
            "b1_kinematic_mild_frac": frac("b1_within_mild", sub),
            "b1_kinematic_strict_frac": frac("b1_within_strict", sub),
        }
        for f in fams
    }
    return {
        "episodes": len(rows),
        "counts": {f: per_family[f]["count"] for f in fams},
        "frozen_exceed_strict_frac": frac("frozen_exceeds_strict", rows),
        "t_sat_median_s": float(np.median(t_sat)) if len(t_sat) else None,
        "b1_kinematic_mild_frac": frac("b1_within_mild", rows),
        "b1_kinematic_strict_frac": frac("b1_within_strict", rows),
        "per_family": per_family,
    }
