"""The E5 runner (tiny scale): outputs with provenance for both simulated robots, a resumed run
that ends with the same table as an uninterrupted one, and `ambit exp run e5`."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from ambit_lab.experiments.e5 import TABLE_CSV, TABLE_MD, E5Cfg, run_e5
from ambit_lab.experiments.exceptions import ResumeMismatchError

AMBIT = shutil.which("ambit") or str(Path(sys.executable).parent / "ambit")
TINY = E5Cfg(scale="tiny")


class _InterruptError(Exception):
    pass


@pytest.fixture(scope="module")
def full_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One uninterrupted tiny run (one file, nominal and mismatched robot, pd and ff)."""
    out = tmp_path_factory.mktemp("e5_full")
    run_e5(out, TINY, progress=False)
    return out


def test_outputs_with_provenance_for_both_robots(full_run: Path) -> None:
    """The run writes the table (a robot column, the comparison with the paper), per-robot
    analyses and figures, and a summary with provenance and the mismatch it used."""
    summary = json.loads((full_run / "summary.json").read_text())
    assert set(summary["robots"]) == {"nominal", "mismatch"}
    assert summary["provenance"]["git_revision"] is not None
    assert summary["robots"]["mismatch"]["draw"]["delay_steps"] in (1, 2)
    assert summary["sim"]["nominal"]["mismatch"] is None
    md = (full_run / TABLE_MD).read_text()
    assert "| figure | paper (robot) | nominal robot (sim) | mismatch robot (sim) |" in md
    for v in ("nominal", "mismatch"):
        assert len(list((full_run / v / "analysis").glob("*.json"))) == 2
        assert (full_run / v / "figures" / "fig_feedforward.html").exists()
    ratio = {v: summary["robots"][v]["ff_median_ratio_range"][0] for v in summary["robots"]}
    assert ratio["nominal"] < ratio["mismatch"] < 1.0


def test_resumed_run_gives_the_same_table(full_run: Path, tmp_path: Path) -> None:
    """A run interrupted after two of its four logs, resumed, writes the same table (CSV and
    Markdown) as the uninterrupted run; the resume does not roll out the episode again."""
    out = tmp_path / "e5"
    done: list[str] = []

    def stop_after_two(variant: str, key: str) -> None:
        done.append(f"{variant}/{key}")
        if len(done) == 2:
            raise _InterruptError

    with pytest.raises(_InterruptError):
        run_e5(out, TINY, progress=False, on_log_done=stop_after_two)
    assert not (out / TABLE_CSV).exists()
    summary = run_e5(out, TINY, progress=False)
    assert not any(k.endswith("_candidates_s") for k in summary["timings_s_this_run"])
    assert len(summary["timings_s_this_run"]) == 2  # only the two missing logs were simulated
    assert (out / TABLE_CSV).read_text() == (full_run / TABLE_CSV).read_text()
    assert (out / TABLE_MD).read_text() == (full_run / TABLE_MD).read_text()


def test_another_config_is_refused(full_run: Path, tmp_path: Path) -> None:
    """An output folder of a run with another configuration is not resumed."""
    out = tmp_path / "e5"
    shutil.copytree(full_run, out, ignore=shutil.ignore_patterns("logs"))
    with pytest.raises(ResumeMismatchError):
        run_e5(out, E5Cfg(scale="tiny", sim_seed=1), progress=False)


def test_cli_resumes_a_finished_run(full_run: Path, tmp_path: Path) -> None:
    """`ambit exp run e5 --robot r1 --scale tiny --out DIR` on a finished folder simulates
    nothing and prints the comparison with the paper."""
    out = tmp_path / "e5"
    shutil.copytree(full_run, out)
    res = subprocess.run(
        [AMBIT, "exp", "run", "e5", "--robot", "r1", "--scale", "tiny", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert res.returncode == 0, res.stderr
    assert "hand error median [mm]" in res.stdout
    summary = json.loads((out / "summary.json").read_text())
    assert summary["timings_s_this_run"] == {}
    assert (out / TABLE_CSV).read_text() == (full_run / TABLE_CSV).read_text()
