"""Task shards: many sampled episodes, one table row each, with a content hash.

A shard is a deterministic function of (robot, suite config, seed, count). The family of each
episode comes from the config's mix: exact counts by largest remainder, in an order shuffled by
``SeedSequence(seed, spawn_key=(0,))``; episode i is drawn from its own stream
``SeedSequence(seed, spawn_key=(1, i))``, so any episode regenerates alone. The episodes do not
depend on the robot (the same ranges serve the R1 and the G1; targets are relative to the
robot's initial hand poses); the robot is part of the metadata and of the hash.

On disk a shard is a folder with ``episodes.parquet`` (columns below) and ``shard.json``
(metadata, the content hash and the parquet file's sha256), both written atomically.

Columns: ``episode`` (int), ``task_id`` (str), ``family`` (str), ``duration_s`` (float [s]),
``rigid`` (bool), ``params_json`` (the family parameters, JSON), ``waypoints_json`` (both hands'
waypoints, ``{"left": ..., "right": ...}`` in the task-file schema of
:mod:`ambit_lab.tasks.taskfile`). Trajectories regenerate from the waypoints (:meth:`Shard.task`)
and equally from the parameters (:func:`ambit_lab.tasks.families.build_task`).
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ambit_lab.tasks.atomic import atomic_write, atomic_write_bytes
from ambit_lab.tasks.exceptions import ShardIntegrityError
from ambit_lab.tasks.families import TaskSuiteCfg, sample_task
from ambit_lab.tasks.taskfile import task_from_dict, task_to_dict
from ambit_lab.tasks.trajectory import FAMILY_NAMES, Task

SCHEMA_VERSION = 1
EPISODES_FILE = "episodes.parquet"
META_FILE = "shard.json"
COLUMNS = ("episode", "task_id", "family", "duration_s", "rigid", "params_json", "waypoints_json")


@dataclass(frozen=True, kw_only=True)
class ShardSpec:
    """A named shard kind: its suite config and its episode count."""

    kind: str
    cfg: TaskSuiteCfg
    count: int


#: The paper's two shards: the main one and the narrow-range one (generalisation only).
SHARD_KINDS: dict[str, ShardSpec] = {
    "main": ShardSpec(kind="main", cfg=TaskSuiteCfg(), count=3000),
    "narrow": ShardSpec(kind="narrow", cfg=TaskSuiteCfg().narrow(), count=2000),
}


def shard_spec(kind: str) -> ShardSpec:
    """The spec of a shard kind ("main" or "narrow")."""
    if kind not in SHARD_KINDS:
        raise KeyError(f"unknown shard kind {kind!r}; valid kinds: {', '.join(SHARD_KINDS)}")
    return SHARD_KINDS[kind]


def _kind_of(cfg: TaskSuiteCfg) -> str:
    return next((s.kind for s in SHARD_KINDS.values() if s.cfg == cfg), "custom")


def _canonical_json(x: Any) -> str:
    return json.dumps(x, sort_keys=True, separators=(",", ":"), allow_nan=False)


def content_hash(episodes: pd.DataFrame, metadata: dict[str, Any]) -> str:
    """sha256 (hex) of a canonical JSON of the metadata and the rows, column by column."""
    missing = [c for c in COLUMNS if c not in episodes.columns]
    if missing:
        raise ShardIntegrityError(f"episodes table lacks columns {missing}; expected {COLUMNS}")
    payload = {
        "metadata": metadata,
        "columns": list(COLUMNS),
        "rows": [list(r) for r in zip(*(episodes[c].tolist() for c in COLUMNS), strict=True)],
    }
    return hashlib.sha256(_canonical_json(payload).encode("utf-8")).hexdigest()


def _file_sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


@dataclass(frozen=True, kw_only=True, eq=False)
class Shard:
    """Episodes of a task shard and the metadata that determines them.

    Attributes:
        episodes: one row per episode, columns :data:`COLUMNS`.
        robot: robot name, e.g. "r1".
        kind: "main", "narrow" (the cfg is that kind's) or "custom".
        cfg: the suite config the episodes were drawn from.
        seed: the shard seed (>= 0).
        count: number of episodes.
        content_sha256: hash of the metadata and the rows (:func:`content_hash`).
    """

    episodes: pd.DataFrame
    robot: str
    kind: str
    cfg: TaskSuiteCfg
    seed: int
    count: int
    content_sha256: str

    def metadata(self) -> dict[str, Any]:
        """The hashed metadata: schema version, robot, kind, seed, count, cfg."""
        return _metadata(self.robot, self.kind, self.cfg, self.seed, self.count)

    def __len__(self) -> int:
        return self.count

    def task(self, i: int) -> Task:
        """Episode ``i`` as a :class:`Task`, rebuilt from its stored waypoints."""
        row = self.episodes.iloc[i]
        return task_from_dict(
            {
                "family": str(row["family"]),
                "duration_s": float(row["duration_s"]),
                "frame": "initial_hand",
                "rigid": bool(row["rigid"]),
                "task_id": str(row["task_id"]),
                "seed": self.seed,
                "params": json.loads(row["params_json"]),
                **json.loads(row["waypoints_json"]),
            }
        )

    def tasks(self) -> Iterator[Task]:
        """All episodes as tasks, in order."""
        return (self.task(i) for i in range(self.count))

    def family_counts(self) -> dict[str, int]:
        """Episodes per family, in :data:`FAMILY_NAMES` order."""
        counts = self.episodes["family"].value_counts()
        return {name: int(counts.get(name, 0)) for name in FAMILY_NAMES}

    def __repr__(self) -> str:
        return (
            f"Shard(robot={self.robot!r}, kind={self.kind!r}, seed={self.seed}, "
            f"count={self.count}, content_sha256={self.content_sha256[:12]}...)"
        )


def _metadata(robot: str, kind: str, cfg: TaskSuiteCfg, seed: int, count: int) -> dict[str, Any]:
    return {
        "schema_version": SCHEMA_VERSION,
        "robot": robot,
        "kind": kind,
        "seed": seed,
        "count": count,
        "cfg": cfg.to_dict(),
    }


def family_counts_for(cfg: TaskSuiteCfg, count: int) -> dict[str, int]:
    """Exact per-family counts of a shard: weights times count, by largest remainder."""
    w = cfg.mix.weights()
    exact = {k: v * count for k, v in w.items()}
    counts = {k: int(np.floor(v)) for k, v in exact.items()}
    by_remainder = sorted(FAMILY_NAMES, key=lambda k: (-(exact[k] - counts[k]), k))
    for k in by_remainder[: count - sum(counts.values())]:
        counts[k] += 1
    return counts


def _check_robot(robot_name: str) -> None:
    # Downward imports, deferred: importing ambit_lab.model loads MuJoCo and pinocchio.
    from ambit_lab.model.config import robot_names
    from ambit_lab.model.exceptions import UnknownRobotError

    valid = robot_names()
    if robot_name not in valid:
        raise UnknownRobotError(robot_name, valid)


def make_shard(
    robot_name: str,
    cfg: TaskSuiteCfg,
    seed: int,
    count: int,
    *,
    progress: Callable[[int], None] | None = None,
) -> Shard:
    """Draw a shard of ``count`` episodes (see the module docstring for the randomness).

    Args:
        robot_name: a robot with a config in ``robots/`` ("r1", "g1"); else
            :class:`ambit_lab.model.UnknownRobotError` (a ``KeyError``) lists the valid ones.
        cfg: the suite config (``shard_spec(kind).cfg`` for the paper's shards).
        seed: shard seed, >= 0.
        count: number of episodes, >= 1.
        progress: called with 1 after each episode (for a progress bar).
    """
    _check_robot(robot_name)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise ValueError(f"count must be an integer >= 1, got {count!r}")
    kind = _kind_of(cfg)
    counts = family_counts_for(cfg, count)
    families = np.repeat(np.array(FAMILY_NAMES), [counts[k] for k in FAMILY_NAMES])
    order_rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(0,)))
    families = families[order_rng.permutation(count)]

    rows: dict[str, list[Any]] = {c: [] for c in COLUMNS}
    for i, family in enumerate(families.tolist()):
        rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(1, i)))
        task_id = f"{kind}-s{seed}-{i:06d}"
        task = sample_task(cfg, family, rng, task_id=task_id, seed=seed)
        d = task_to_dict(task)
        rows["episode"].append(i)
        rows["task_id"].append(task_id)
        rows["family"].append(family)
        rows["duration_s"].append(task.duration_s)
        rows["rigid"].append(task.rigid)
        rows["params_json"].append(_canonical_json(d["params"]))
        rows["waypoints_json"].append(_canonical_json({"left": d["left"], "right": d["right"]}))
        if progress is not None:
            progress(1)
    episodes = pd.DataFrame(rows, columns=list(COLUMNS))
    metadata = _metadata(robot_name, kind, cfg, seed, count)
    return Shard(
        episodes=episodes,
        robot=robot_name,
        kind=kind,
        cfg=cfg,
        seed=seed,
        count=count,
        content_sha256=content_hash(episodes, metadata),
    )


def write_shard(shard: Shard, out_dir: str | os.PathLike[str]) -> Path:
    """Write ``episodes.parquet`` then ``shard.json`` into ``out_dir`` (created), atomically.

    Returns:
        The folder written.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    episodes_path = out / EPISODES_FILE
    atomic_write(episodes_path, lambda tmp: shard.episodes.to_parquet(tmp, index=False))
    meta = {
        "format": "ambit-task-shard",
        **shard.metadata(),
        "content_sha256": shard.content_sha256,
        "parquet_sha256": _file_sha256(episodes_path),
        "family_counts": shard.family_counts(),
    }
    text = json.dumps(meta, indent=2, sort_keys=True, allow_nan=False) + "\n"
    atomic_write_bytes(out / META_FILE, text.encode("utf-8"))
    return out


def read_shard(shard_dir: str | os.PathLike[str]) -> Shard:
    """Load a shard written by :func:`write_shard` and verify both of its hashes.

    Raises:
        ShardIntegrityError: a file is missing or unreadable, or a hash does not match.
    """
    d = Path(shard_dir)
    meta_path, episodes_path = d / META_FILE, d / EPISODES_FILE
    for p in (meta_path, episodes_path):
        if not p.is_file():
            raise ShardIntegrityError(f"{d}: missing {p.name}")
    try:
        meta = json.loads(meta_path.read_text(encoding="utf-8"))
        keys = ("schema_version", "robot", "kind", "seed", "count", "cfg", "content_sha256")
        missing = [k for k in keys if k not in meta]
        if missing:
            raise ShardIntegrityError(f"{meta_path}: missing fields {missing}")
        if meta["schema_version"] != SCHEMA_VERSION:
            raise ShardIntegrityError(
                f"{meta_path}: schema_version {meta['schema_version']}, expected {SCHEMA_VERSION}"
            )
        cfg = TaskSuiteCfg.from_dict(meta["cfg"])
    except (ValueError, TypeError, KeyError) as exc:
        raise ShardIntegrityError(f"{meta_path}: unreadable metadata ({exc})") from None
    file_hash = _file_sha256(episodes_path)
    if "parquet_sha256" in meta and meta["parquet_sha256"] != file_hash:
        raise ShardIntegrityError(
            f"{episodes_path}: sha256 {file_hash} differs from {meta['parquet_sha256']} in "
            f"{META_FILE}: the file is corrupted or was changed"
        )
    try:
        episodes = pd.read_parquet(episodes_path)
    except Exception as exc:  # pyarrow raises several types for a damaged file
        raise ShardIntegrityError(f"{episodes_path}: unreadable parquet ({exc})") from None
    metadata = _metadata(meta["robot"], meta["kind"], cfg, meta["seed"], meta["count"])
    if metadata["cfg"] != meta["cfg"]:
        raise ShardIntegrityError(f"{meta_path}: cfg does not round-trip; written by other code?")
    if len(episodes) != meta["count"]:
        raise ShardIntegrityError(f"{episodes_path}: {len(episodes)} rows, count {meta['count']}")
    actual = content_hash(episodes, metadata)
    if actual != meta["content_sha256"]:
        raise ShardIntegrityError(
            f"{d}: content hash {actual} differs from {meta['content_sha256']} in {META_FILE}"
        )
    return Shard(
        episodes=episodes,
        robot=meta["robot"],
        kind=meta["kind"],
        cfg=cfg,
        seed=meta["seed"],
        count=meta["count"],
        content_sha256=actual,
    )
