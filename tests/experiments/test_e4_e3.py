"""``ambit exp run e4|e3 --scale tiny`` as a user runs it: every row of the paper's tables
(and ours beyond them) is in the written table, with the paper's figures beside ours."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from ambit_lab.experiments.closed_loop import RUNS_JSONL, read_runs_jsonl
from ambit_lab.experiments.e3 import e3_rows, e3_shifts
from ambit_lab.experiments.e4 import e4_rows
from ambit_lab.model import load_robot

AMBIT = str(Path(sys.executable).with_name("ambit"))


@pytest.mark.slow
def test_e4_tiny_writes_every_row(tmp_path: Path) -> None:
    out = tmp_path / "e4"
    done = subprocess.run(
        [
            AMBIT,
            "exp",
            "run",
            "e4",
            "--robot",
            "r1",
            "--scale",
            "tiny",
            "--episodes",
            "1",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    table = json.loads((out / "table_e4.json").read_text())
    names = [r["name"] for r in table["table"]["rows"]]
    assert names == [r.name for r in e4_rows()]
    md = (out / "table_e4.md").read_text()
    for row in e4_rows():
        assert row.label in md
    assert "| ours (soft) + fallback |" in md and "0.85 / 0.74" in md  # the paper beside ours
    runs = read_runs_jsonl(out / RUNS_JSONL)
    assert sorted(runs) == sorted(names) and all(len(v) == 1 for v in runs.values())
    b3 = next(r for r in table["table"]["rows"] if r["name"] == "b3")
    assert b3["switches"]["mean"] > 0  # the per-pose sampler changes its mind
    assert (out / "fig_e4.html").is_file()


def test_e3_shifts_hold_at_home_and_rows_cover_the_table() -> None:
    """Every shift is satisfied by the home posture (a shift the robot violates standing still
    would fail every method), and E3 has a row per (shift, method) and the payload sweep."""
    import numpy as np
    import pinocchio as pin

    robot = load_robot("r1")
    q = robot.q_home
    R = pin.Quaternion(np.asarray(q[3:7])).toRotationMatrix()[None, None]
    for name, cs in e3_shifts(robot).items():
        v = cs.violation_samples(q[None, None, :3], R, q[None, None, robot.index.waist_q])
        assert float(v[0]) == 0.0, name
    names = {r.name for r in e3_rows(robot)}
    for shift in ("torso", "keepout", "waist", "lean", "payload"):
        for m in ("ours", "flow", "b1", "b4"):
            assert f"{shift}__{m}" in names
    assert {"payload0.5__ours", "payload1__b1", "payload1__b4"} <= names


def test_g1_rows_carry_the_papers_g1_figures() -> None:
    """On the G1 the table sets ours beside Sec. V-E's figures, not the R1's Table IV, and a
    row the paper gives no G1 figure for has none."""
    r1 = {r.name: r.paper for r in e4_rows()}
    g1 = {r.name: r.paper for r in e4_rows(robot="g1")}
    assert r1.keys() == g1.keys()
    assert (r1["ours"]["strict"], g1["ours"]["strict"]) == (0.74, 0.77)
    assert g1["b1"]["mild"] == 0.53 and g1["ours_hard"] == {}
