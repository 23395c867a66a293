"""``ambit train`` and ``ambit sample`` as a user runs them."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from ambit_lab.cli.learn import DEFAULT_CHECKPOINT
from ambit_lab.cli.main import app
from tests.learn.conftest import DEMO

REPO = Path(__file__).resolve().parents[2]
TASK_YAML = """\
family: forward_reach
duration_s: 4.0
frame: initial_hand
task_id: hand_reach
left:
  waypoints:
    - {t: 0.0, p: [0, 0, 0], quat_wxyz: [1, 0, 0, 0]}
    - {t: 2.0, p: [0.30, 0.0, -0.15], quat_wxyz: [0.9962, 0, 0.0872, 0], hold_s: 1.0}
right:
  waypoints:
    - {t: 0.0, p: [0, 0, 0]}
    - {t: 2.0, p: [0.30, 0.0, -0.15]}
"""


@pytest.fixture(scope="module")
def task_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("tasks") / "reach.yaml"
    path.write_text(TASK_YAML)
    return path


def test_train_writes_a_checkpoint_and_its_summary(tmp_path: Path, task_file: Path) -> None:
    """`ambit train` trains on the demo data, reports progress, writes the checkpoint and a
    JSON summary beside it; `ambit sample --ckpt` then prints K strategies from it."""
    out = tmp_path / "reg.pt"
    runner = CliRunner()
    res = runner.invoke(
        app,
        [
            "train", "--model", "regressor", "--data", str(DEMO), "--seed", "1",
            "--out", str(out), "--epochs", "2", "--hidden", "32", "--no-preview",
        ],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    assert "best epoch" in res.output and out.is_file()
    summary = json.loads(out.with_suffix(".json").read_text())
    assert summary["kind"] == "regressor" and summary["data"]["cfg"]["preview"] is False
    assert set(summary["split"]) == {"train", "val", "test", "seed"}
    res = runner.invoke(
        app, ["sample", "--ckpt", str(out), "--task-file", str(task_file), "--k", "3", "--json"]
    )
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert len(data["strategies"]) == 3 and data["preview"] is False


def test_sample_refuses_a_checkpoint_for_another_robot(task_file: Path) -> None:
    """`--robot g1` with the shipped R1 checkpoint exits 2 naming the robot field."""
    res = CliRunner().invoke(
        app, ["sample", "--task-file", str(task_file), "--robot", "g1", "--json"]
    )
    assert res.exit_code == 2
    assert "'robot' is 'r1', expected 'g1'" in res.output


@pytest.mark.slow
def test_sample_with_the_shipped_checkpoint_from_a_cold_start(task_file: Path) -> None:
    """A fresh process prints 16 strategies (Strategy dicts) and their features from the
    shipped R1 CVAE, with no checkpoint given."""
    assert DEFAULT_CHECKPOINT.is_file()
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.run(
        [sys.executable, "-m", "ambit_lab.cli.main", "sample", "--task-file", str(task_file),
         "--k", "16", "--seed", "0", "--json"],
        capture_output=True, text=True, env=env, timeout=60, check=False,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert len(data["strategies"]) == 16 and len(data["features"]) == 16
    first = data["strategies"][0]
    assert set(first) >= {"t_s", "z_dev", "p_world_pelvis_home_m", "waist_home_rad"}
    assert len(first["z_dev"][0]) == 8


def test_sample_at_a_replan_time_with_a_body_state(task_file: Path) -> None:
    """`--t0 1 --body-dev ...` samples over [1, T] with that body state in the condition; a
    body state of the wrong length is refused."""
    runner = CliRunner()
    body = "0,0,-0.02,0,0.05,0,0.1,0"
    res = runner.invoke(
        app,
        ["sample", "--task-file", str(task_file), "--t0", "1", "--body-dev", body, "--k", "2",
         "--json"],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert data["strategies"][0]["t_s"][0] == 1.0 and data["body_dev"][2] == -0.02
    res = runner.invoke(app, ["sample", "--task-file", str(task_file), "--body-dev", "0,0"])
    assert res.exit_code == 2 and "expected 8 numbers" in res.output
