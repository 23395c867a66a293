"""``ambit hw``: seal, verify, gate, simulate, analyse, import, end to end on real files."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from ambit_lab.cli.hardware import app
from ambit_lab.hardware import CommandFile, read_log, save_command_file, write_csv, write_mcap

runner = CliRunner()


@pytest.fixture(scope="module")
def sealed(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``ambit hw seal`` of shard episode 10 planned with hardware margins (passes the gate)."""
    out = tmp_path_factory.mktemp("hw") / "ep10.json"
    res = runner.invoke(
        app,
        ["seal", "--episode", "10", "--com-shrink-m", "0.05", "--joint-limit-margin-rad", "0.2",
         "--strategy-name", "b1-safe", "--out", str(out)],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    return out


def test_seal_verify_gate_pass(sealed: Path) -> None:
    """A freshly sealed file verifies and passes the gate (exit 0, JSON with every margin)."""
    assert runner.invoke(app, ["verify", str(sealed)]).exit_code == 0
    res = runner.invoke(app, ["gate", str(sealed), "--json"])
    assert res.exit_code == 0, res.output
    report = json.loads(res.stdout)
    assert report["passed"] and not report["failures"] and "torque" in report["worst_margin"]


def test_gate_refuses_default_plan_with_reasons(tmp_path: Path) -> None:
    """The same episode planned with the planner's own margins fails the inflated balance
    margin: exit 1, and the failure names the check, the time and the margin."""
    out = tmp_path / "ep10_default.json"
    assert runner.invoke(app, ["seal", "--episode", "10", "--out", str(out)]).exit_code == 0
    res = runner.invoke(app, ["gate", str(out), "--json"])
    assert res.exit_code == 1
    (failure,) = json.loads(res.stdout)["failures"]
    assert failure["check"] == "balance" and failure["margin"] < 0 and failure["time_s"] > 0
    res = runner.invoke(app, ["simulate", str(out), "--out", str(tmp_path / "x.parquet")])
    assert res.exit_code == 1 and not (tmp_path / "x.parquet").exists()


def test_broken_seal_refused_first(sealed: Path, tmp_path: Path) -> None:
    """verify, gate and simulate refuse a tampered file with exit 1 and 'seal broken'."""
    bad = tmp_path / "bad.json"
    bad.write_bytes(sealed.read_bytes().replace(b'"kd_nms_per_rad":[2.0', b'"kd_nms_per_rad":[9.0'))
    for args in (["verify", str(bad)], ["gate", str(bad)], ["simulate", str(bad), "--out", "x"]):
        res = runner.invoke(app, args)
        assert res.exit_code == 1 and "seal broken" in res.output, args


def test_simulate_analyze_import(sealed: Path, tmp_path: Path) -> None:
    """simulate writes a SIMULATED log; analyze reports the Table V figures and a rerun file;
    the log exported to CSV and MCAP imports back unchanged."""
    log_path = tmp_path / "log.parquet"
    res = runner.invoke(app, ["simulate", str(sealed), "--out", str(log_path), "--feedforward"])
    assert res.exit_code == 0, res.output
    assert "SIMULATED" in res.output
    rrd = tmp_path / "log.rrd"
    res = runner.invoke(
        app, ["analyze", str(log_path), "--plan", str(sealed), "--json", "--rrd", str(rrd)]
    )
    assert res.exit_code == 0, res.output
    figures = json.loads(res.stdout)
    assert figures["simulated"] and figures["feedforward"] and rrd.stat().st_size > 0
    assert 0.0 < figures["hand_err_median_m"] < 0.05
    log = read_log(log_path)
    for fmt, writer in (("csv", write_csv), ("mcap", write_mcap)):
        src = writer(log, tmp_path / f"log.{fmt}")
        out = tmp_path / f"from_{fmt}.parquet"
        res = runner.invoke(app, ["import", fmt, str(src), "--out", str(out)])
        assert res.exit_code == 0, res.output
        assert read_log(out).equals(log)


def test_analyze_refuses_mismatched_plan(
    sealed: Path, arm_bump: CommandFile, tmp_path: Path
) -> None:
    """Analysing a log against another plan exits 2 with the reason."""
    log_path = tmp_path / "log.parquet"
    assert runner.invoke(app, ["simulate", str(sealed), "--out", str(log_path)]).exit_code == 0
    other = save_command_file(arm_bump, tmp_path / "other.json")
    res = runner.invoke(app, ["analyze", str(log_path), "--plan", str(other)])
    assert res.exit_code == 2 and "recorded with" in res.output


def test_module_entry_point(sealed: Path) -> None:
    """``python -m ambit_lab.cli.hardware verify FILE`` runs as a program."""
    res = subprocess.run(
        [sys.executable, "-m", "ambit_lab.cli.hardware", "verify", str(sealed)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 0, res.stderr
    assert "seal intact" in res.stdout
