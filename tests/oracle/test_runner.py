"""The oracle run: per-episode files written atomically, resume after kill -9 with identical
data, corrupted files reported, the Ray executor equal to the local pool."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from ambit_lab.oracle.candidates import CandidateCfg
from ambit_lab.oracle.dataset import DatasetError, done_episodes, load_dataset, read_episode
from ambit_lab.oracle.episode import OracleCfg
from ambit_lab.oracle.runner import run_oracle
from ambit_lab.tasks import TaskSuiteCfg, make_shard, write_shard

TINY = OracleCfg(candidates=CandidateCfg(n_warp=1, n_nullspace=1, n_sobol=1, n_offset=1))
AMBIT = str(Path(sys.executable).parent / "ambit")


@pytest.fixture(scope="module")
def shard_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("shard")
    write_shard(make_shard("r1", TaskSuiteCfg(duration_range_s=(3.0, 3.0)), seed=0, count=6), path)
    return path


@pytest.fixture(scope="module")
def reference(shard_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """An uninterrupted tiny run over episodes 0-2 (local, one process)."""
    from ambit_lab.tasks import read_shard

    out = tmp_path_factory.mktemp("ref")
    run_oracle(read_shard(shard_dir), out, episodes=[0, 1, 2], cfg=TINY, workers=1, progress=False)
    return out


def _assert_same(a: Path, b: Path) -> None:
    ea, eb = load_dataset(a)[1], load_dataset(b)[1]
    assert sorted(ea) == sorted(eb)
    for i in ea:
        for name in (
            "valid",
            "failed",
            "z_dev",
            "descriptors",
            "representatives",
            "worst_pos_err_m",
        ):
            np.testing.assert_array_equal(getattr(ea[i], name), getattr(eb[i], name), err_msg=name)
        np.testing.assert_array_equal(ea[i].exec_q, eb[i].exec_q)
        assert ea[i].meta["task"] == eb[i].meta["task"]


def test_episode_contents(reference: Path) -> None:
    """Each episode file holds every candidate with labels at three tolerances, descriptors,
    the executed motion and the dedup representatives among the valid ones."""
    _, eps = load_dataset(reference)
    assert sorted(eps) == [0, 1, 2]
    for e in eps.values():
        assert e.n_candidates == 5 and e.valid.shape == (5, 3)
        assert np.all(e.valid[:, 0] <= e.valid[:, 1]) and np.all(e.valid[:, 1] <= e.valid[:, 2])
        assert np.all(e.representatives <= e.valid.T)  # representatives are valid candidates
        for i in range(3):
            assert (e.representatives[i].sum() > 0) == e.valid[:, i].any()
        assert e.exec_q.shape[0] == 5 and e.descriptors.shape == (5, 11)


@pytest.mark.slow
def test_resume_after_kill_is_identical(shard_dir: Path, reference: Path, tmp_path: Path) -> None:
    """`ambit oracle run` killed with SIGKILL after its first episode, then resumed, ends with
    exactly the data of an uninterrupted run; the resume says what it skipped."""
    out = tmp_path / "data"
    cmd = [
        AMBIT,
        "oracle",
        "run",
        "--shard",
        str(shard_dir),
        "--out",
        str(out),
        "--episodes",
        "3",
        "--workers",
        "1",
        "--candidates",
        "tiny",
    ]
    proc = subprocess.Popen(
        cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True
    )
    deadline = time.time() + 300
    while (time.time() < deadline and not (out / "episodes").is_dir()) or not done_episodes(out):
        time.sleep(0.2)
        assert proc.poll() is None, "the run ended before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    partial = done_episodes(out)
    assert 1 <= len(partial) < 3
    resumed = subprocess.run(
        cmd, capture_output=True, text=True, timeout=600, env={**os.environ, "COLUMNS": "200"}
    )
    assert resumed.returncode == 0, resumed.stderr
    assert f"{len(partial)} skipped" in resumed.stdout
    assert not list((out / "episodes").glob(".*.tmp"))
    _assert_same(out, reference)


def test_corrupted_episode_is_reported(reference: Path, tmp_path: Path, shard_dir: Path) -> None:
    """A truncated episode file is reported by name, both by the loader and by a resume."""
    import shutil

    from ambit_lab.tasks import read_shard

    copy = tmp_path / "copy"
    shutil.copytree(reference, copy)
    victim = copy / "episodes" / "ep_000001.npz"
    victim.write_bytes(victim.read_bytes()[:200])
    with pytest.raises(DatasetError, match=r"ep_000001\.npz"):
        read_episode(victim)
    with pytest.raises(DatasetError, match=r"ep_000001\.npz"):
        run_oracle(
            read_shard(shard_dir), copy, episodes=[0, 1, 2], cfg=TINY, workers=1, progress=False
        )
    out = subprocess.run(
        [AMBIT, "oracle", "stats", str(copy)], capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 2 and "ep_000001.npz" in out.stderr


def test_resume_of_a_different_run_is_refused(reference: Path, shard_dir: Path) -> None:
    """Resuming into a dataset made with another seed or configuration is refused."""
    from ambit_lab.tasks import read_shard

    with pytest.raises(DatasetError, match="seed"):
        run_oracle(
            read_shard(shard_dir),
            reference,
            episodes=[0],
            seed=1,
            cfg=TINY,
            workers=1,
            progress=False,
        )


@pytest.mark.slow
def test_ray_matches_local(shard_dir: Path, reference: Path, tmp_path: Path) -> None:
    """The Ray executor on a local Ray instance gives the same episodes as the local pool."""
    pytest.importorskip("ray")
    from ambit_lab.tasks import read_shard

    out = tmp_path / "ray"
    report = run_oracle(
        read_shard(shard_dir), out, episodes=[0, 1], cfg=TINY, executor="ray", progress=False
    )
    assert report.computed == [0, 1]
    ref = load_dataset(reference)[1]
    got = load_dataset(out)[1]
    for i in (0, 1):
        np.testing.assert_array_equal(got[i].valid, ref[i].valid)
        np.testing.assert_array_equal(got[i].z_dev, ref[i].z_dev)
        np.testing.assert_array_equal(got[i].descriptors, ref[i].descriptors)


def test_stats_cli(reference: Path) -> None:
    """`ambit oracle stats --json` prints the E0 figures per tolerance."""
    import json

    out = subprocess.run(
        [AMBIT, "oracle", "stats", str(reference), "--json"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 0, out.stderr
    s = json.loads(out.stdout)
    assert s["episodes"] == 3
    for tol in ("strict", "mild", "loose"):
        assert 0.0 <= s[tol]["unsolvable_share"] <= 1.0
        assert s[tol]["valid_per_episode_mean"] <= 5
    assert "early" in s["validity_vs_anticipation_margin_strict"]
