"""`ambit rollout --mode ambit|b1 ...`, run as a user would (real subprocesses)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from ambit_lab.model import load_robot
from ambit_lab.planner import ConstraintSet
from ambit_lab.tasks import save_task_file
from tests.planner.conftest import box_ahead, reach_task

AMBIT = str(Path(sys.executable).parent / "ambit")


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [AMBIT, "rollout", *args],
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, "COLUMNS": "200"},
    )


def test_rollout_ambit_json(tmp_path: Path) -> None:
    """`ambit rollout --mode ambit --json` on a hand-written task file prints validity, the
    planner's counts and latency figures, the strategy chosen at each replan and whether the
    executed trajectory satisfied the constraints (here a file with a keep-out box)."""
    task_file = tmp_path / "reach.json"
    save_task_file(reach_task(), task_file)
    box_file = tmp_path / "box.json"
    ConstraintSet((box_ahead(load_robot("r1"), gap_m=0.3),)).save(box_file)
    out = _run(
        "--mode",
        "ambit",
        "--task-file",
        str(task_file),
        "--k",
        "4",
        "--replan-s",
        "1.0",
        "--latency",
        "0.1",
        "--constraints",
        str(box_file),
        "--json",
    )
    assert out.returncode == 0, out.stderr
    d = json.loads(out.stdout)
    for key in ("switches", "fallbacks", "plans", "plan_latency_ms_median", "plan_latency_ms_p95"):
        assert key in d
    assert d["plans"] == len(d["replans"]) == 3 and d["latency"] == "0.1"
    for e in d["replans"]:
        assert e["chosen"]["source"] in ("sample", "incumbent", "home")
        assert abs(e["t_effect_s"] - e["t_s"] - 0.1) < 1e-9
        assert set(e["counts"]) >= {"sampled", "struck_out", "survivors", "verified", "passed"}
    assert d["constraints"] == {"satisfied": True, "violation": 0.0, "n": 1}
    assert set(d["validity"]) == {"strict", "mild", "loose"} and "success_mild" in d


def test_rollout_b1_with_constraints_and_bad_inputs(tmp_path: Path) -> None:
    """`--mode b1 --constraints` runs B1 with the box as QP bounds; b2 without a checkpoint and
    an unreadable latency are refused, each with exit code 2 and a message."""
    task_file = tmp_path / "reach.json"
    save_task_file(reach_task(), task_file)
    box_file = tmp_path / "box.json"
    ConstraintSet((box_ahead(load_robot("r1")),)).save(box_file)
    out = _run(
        "--mode", "b1", "--task-file", str(task_file), "--constraints", str(box_file), "--json"
    )
    assert out.returncode == 0, out.stderr
    d = json.loads(out.stdout)
    assert d["qp_bounds"] == 1 and d["constraints"]["violation"] < 2e-3
    b2 = _run("--mode", "b2", "--task-file", str(task_file), "--json")
    assert b2.returncode == 2 and "checkpoint" in b2.stderr
    lat = _run("--mode", "ambit", "--task-file", str(task_file), "--latency", "soon")
    assert lat.returncode == 2 and "latency" in lat.stderr
