"""``ambit tasks``: make, show and check run end to end on a small shard."""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from ambit_lab.cli.tasks import app
from ambit_lab.tasks import read_shard

runner = CliRunner()


def test_make_and_show(tmp_path: Path) -> None:
    """`make` writes a readable shard; `show --json` prints its counts, hash and seed."""
    out = tmp_path / "narrow"
    args = ["make", "--robot", "g1", "--shard", "narrow", "--count", "20", "--seed", "2"]
    result = runner.invoke(app, [*args, "--out", str(out)])
    assert result.exit_code == 0, result.output
    shard = read_shard(out)
    assert (shard.robot, shard.kind, shard.seed, shard.count) == ("g1", "narrow", 2, 20)
    result = runner.invoke(app, ["show", str(out), "--json"])
    assert result.exit_code == 0, result.output
    info = json.loads(result.stdout)
    assert info["content_sha256"] == shard.content_sha256 and info["seed"] == 2
    assert sum(info["family_counts"].values()) == 20
    result = runner.invoke(app, ["show", str(out)])
    assert result.exit_code == 0 and "transport_arc" in result.stdout


def test_errors_exit_2(tmp_path: Path) -> None:
    """An unknown robot, a missing shard and a bad task file exit with code 2 and a message."""
    result = runner.invoke(app, ["make", "--robot", "h1", "--count", "3", "--out", str(tmp_path)])
    assert result.exit_code == 2 and "unknown robot" in result.output
    result = runner.invoke(app, ["show", str(tmp_path / "none")])
    assert result.exit_code == 2 and "missing" in result.output
    bad = tmp_path / "t.json"
    bad.write_text(json.dumps({"family": "x"}))
    result = runner.invoke(app, ["check", str(bad)])
    assert result.exit_code == 2 and "duration_s" in result.output and "missing" in result.output
