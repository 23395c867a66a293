"""Task shards: determinism and hashes, atomic writes, and refusal of corrupted shards."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pytest

from ambit_lab.model import UnknownRobotError
from ambit_lab.tasks import (
    FAMILY_NAMES,
    SHARD_KINDS,
    Shard,
    ShardIntegrityError,
    TaskSuiteCfg,
    build_task,
    make_shard,
    read_shard,
    shard_spec,
    write_shard,
)
from ambit_lab.tasks.shard import family_counts_for

CFG = TaskSuiteCfg()
COUNT = 50


@pytest.fixture(scope="module")
def shard() -> Shard:
    return make_shard("r1", CFG, 0, COUNT)


def test_same_inputs_same_hash(shard: Shard) -> None:
    """The same (robot, cfg, seed, count) gives the same rows and the same hash."""
    again = make_shard("r1", CFG, 0, COUNT)
    assert again.content_sha256 == shard.content_sha256
    pd.testing.assert_frame_equal(again.episodes, shard.episodes)


def test_different_inputs_different_hash(shard: Shard) -> None:
    """A different seed, robot, cfg or count gives a different hash."""
    others = [
        make_shard("r1", CFG, 1, COUNT),
        make_shard("g1", CFG, 0, COUNT),
        make_shard("r1", CFG.narrow(), 0, COUNT),
        make_shard("r1", CFG, 0, COUNT - 1),
    ]
    hashes = {shard.content_sha256} | {o.content_sha256 for o in others}
    assert len(hashes) == 5
    assert not others[0].episodes["params_json"].equals(shard.episodes["params_json"])


def test_episodes_do_not_depend_on_robot(shard: Shard) -> None:
    """The R1 and G1 shards of one seed hold the same episodes (only metadata differs)."""
    g1 = make_shard("g1", CFG, 0, COUNT)
    pd.testing.assert_frame_equal(g1.episodes, shard.episodes)


def test_prefix_stability() -> None:
    """Episode i of a larger shard is episode i of a smaller one with the same family."""
    small, large = make_shard("r1", CFG, 3, 10), make_shard("r1", CFG, 3, 20)
    for i in range(10):
        a, b = small.episodes.iloc[i], large.episodes.iloc[i]
        if a["family"] == b["family"]:
            assert a["params_json"] == b["params_json"]


def test_family_counts_follow_mix(shard: Shard) -> None:
    """Family counts are exact (largest remainder) and sum to the count."""
    assert shard.family_counts() == family_counts_for(CFG, COUNT) == dict.fromkeys(FAMILY_NAMES, 10)
    counts = family_counts_for(CFG, 3001)
    assert sum(counts.values()) == 3001 and max(counts.values()) - min(counts.values()) == 1


def test_kinds() -> None:
    """The main shard has 3000 episodes of the default ranges, the narrow one 2000, narrower."""
    assert shard_spec("main").count == 3000 and shard_spec("main").cfg == TaskSuiteCfg()
    assert shard_spec("narrow").count == 2000 and shard_spec("narrow").cfg == CFG.narrow()
    assert make_shard("r1", SHARD_KINDS["narrow"].cfg, 0, 5).kind == "narrow"
    with pytest.raises(KeyError, match="main, narrow"):
        shard_spec("wide")


def test_unknown_robot_is_refused() -> None:
    """An unknown robot name is refused, listing the valid ones."""
    with pytest.raises(UnknownRobotError, match="g1, r1"):
        make_shard("h1", CFG, 0, 5)


def test_task_regenerates_from_row(shard: Shard) -> None:
    """Shard.task(i) rebuilds episode i from its waypoints, and its parameters rebuild it too."""
    for i in (0, 7, COUNT - 1):
        task = shard.task(i)
        row = shard.episodes.iloc[i]
        assert task.family == row["family"] and task.duration_s == row["duration_s"]
        assert task.task_id == f"main-s0-{i:06d}" and task.seed == 0
        again = build_task(task.family, json.loads(row["params_json"]), duration_s=task.duration_s)
        assert again.left.same_waypoints(task.left) and again.right.same_waypoints(task.right)
        assert again.rigid == task.rigid == (task.family == "transport_arc")


def test_write_then_read(shard: Shard, tmp_path: Path) -> None:
    """A written shard reads back with the same hash and rows; the folder holds exactly the
    two files, also after overwriting."""
    out = tmp_path / "shard"
    write_shard(shard, out)
    write_shard(shard, out)
    assert sorted(p.name for p in out.iterdir()) == ["episodes.parquet", "shard.json"]
    back = read_shard(out)
    assert back.content_sha256 == shard.content_sha256
    assert (back.robot, back.kind, back.seed, back.count, back.cfg) == ("r1", "main", 0, COUNT, CFG)
    pd.testing.assert_frame_equal(back.episodes, shard.episodes)
    assert back.task(3).left.same_waypoints(shard.task(3).left)


def test_failed_write_leaves_no_partial_files(shard: Shard, tmp_path: Path) -> None:
    """A write that fails half-way (a table pyarrow cannot store) leaves the previous shard
    intact and no temporary file behind."""
    out = tmp_path / "shard"
    write_shard(shard, out)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    bad_rows = shard.episodes.copy()
    bad_rows["params_json"] = [object()] * len(bad_rows)
    bad = Shard(
        episodes=bad_rows,
        robot="r1",
        kind="main",
        cfg=CFG,
        seed=0,
        count=COUNT,
        content_sha256="0" * 64,
    )
    with pytest.raises(pa.ArrowInvalid):
        write_shard(bad, out)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert read_shard(out).content_sha256 == shard.content_sha256


def test_corrupted_parquet_is_refused(shard: Shard, tmp_path: Path) -> None:
    """Flipped bytes in episodes.parquet are refused."""
    write_shard(shard, tmp_path)
    path = tmp_path / "episodes.parquet"
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))
    with pytest.raises(ShardIntegrityError, match="sha256"):
        read_shard(tmp_path)


def test_edited_rows_are_refused(shard: Shard, tmp_path: Path) -> None:
    """An edited row is refused by the content hash, even with the file hash updated."""
    write_shard(shard, tmp_path)
    df = pd.read_parquet(tmp_path / "episodes.parquet")
    df.loc[3, "duration_s"] = 5.0
    df.to_parquet(tmp_path / "episodes.parquet", index=False)
    meta = json.loads((tmp_path / "shard.json").read_text())
    del meta["parquet_sha256"]
    (tmp_path / "shard.json").write_text(json.dumps(meta))
    with pytest.raises(ShardIntegrityError, match="content hash"):
        read_shard(tmp_path)


@pytest.mark.parametrize("edit", ["hash", "seed", "missing"])
def test_bad_metadata_is_refused(shard: Shard, tmp_path: Path, edit: str) -> None:
    """A changed hash or seed in shard.json, or a missing file, is refused."""
    write_shard(shard, tmp_path)
    meta_path = tmp_path / "shard.json"
    meta = json.loads(meta_path.read_text())
    if edit == "hash":
        meta["content_sha256"] = "f" * 64
    elif edit == "seed":
        meta["seed"] = 1
    meta_path.write_text(json.dumps(meta))
    if edit == "missing":
        (tmp_path / "episodes.parquet").unlink()
    with pytest.raises(ShardIntegrityError):
        read_shard(tmp_path)


def test_shard_durations_in_range(shard: Shard) -> None:
    """Every episode's T lies in [3, 6] s."""
    d = shard.episodes["duration_s"].to_numpy()
    assert np.all((d >= 3.0) & (d <= 6.0))
