"""`ambit track` and `ambit tasks stats`, run as a user would (real subprocesses)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from ambit_lab.tasks import TaskSuiteCfg, sample_task, save_task_file

AMBIT = str(Path(sys.executable).parent / "ambit")


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [AMBIT, *args],
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, "COLUMNS": "200"},
    )


def test_track_json(tmp_path: Path) -> None:
    """`ambit track --json` prints worst errors with their times, t_sat, t_rec, pelvis peaks and
    the CoM margin, for b1 and arms_only."""
    task = sample_task(TaskSuiteCfg(), "lateral_asym", np.random.default_rng(5))
    path = tmp_path / "task.json"
    save_task_file(task, path)
    b1 = _run("track", "--robot", "r1", "--task-file", str(path), "--mode", "b1", "--json")
    assert b1.returncode == 0, b1.stderr
    out = json.loads(b1.stdout)
    for key in (
        "worst_pos_err_m",
        "worst_pos_err_t_s",
        "worst_rot_err_deg",
        "t_sat_s",
        "t_rec_s",
        "peak_pelvis_speed_mps",
        "peak_pelvis_accel_mps2",
        "min_com_shrunk_margin_m",
    ):
        assert key in out
    assert out["peak_pelvis_speed_mps"] <= 0.15 + 1e-9
    frozen = _run("track", "--task-file", str(path), "--mode", "arms_only", "--json")
    assert frozen.returncode == 0, frozen.stderr
    fr = json.loads(frozen.stdout)
    assert fr["t_rec_s"] is None and fr["peak_pelvis_speed_mps"] < 1e-9
    assert fr["worst_pos_err_m"] > out["worst_pos_err_m"]


def test_track_needs_a_strategy_for_soft(tmp_path: Path) -> None:
    """Soft mode without a strategy exits 2 with a message saying so."""
    task = sample_task(TaskSuiteCfg(), "forward_reach", np.random.default_rng(5))
    path = tmp_path / "task.json"
    save_task_file(task, path)
    out = _run("track", "--task-file", str(path), "--mode", "soft")
    assert out.returncode == 2 and "needs a strategy" in out.stderr


def test_tasks_stats_json(tmp_path: Path) -> None:
    """`ambit tasks stats --json` reports the frozen-body and B1 figures over a small shard."""
    shard = tmp_path / "shard"
    made = _run(
        "tasks", "make", "--robot", "r1", "--shard", "main", "--count", "5", "--out", str(shard)
    )
    assert made.returncode == 0, made.stderr
    out = _run("tasks", "stats", str(shard), "--json", "--workers", "1")
    assert out.returncode == 0, out.stderr
    stats = json.loads(out.stdout)
    assert stats["episodes"] == 5 and sum(stats["counts"].values()) == 5
    assert 0.0 <= stats["frozen_exceed_strict_frac"] <= 1.0
    assert 0.2 < stats["t_sat_median_s"] < 3.0
    assert 0.0 <= stats["b1_kinematic_mild_frac"] <= 1.0
