"""The oracle dataset on disk: one file per episode, a manifest, atomic writes, resume.

Layout of a dataset folder::

    manifest.json            robot, task shard (path, content hash), seed, oracle config,
                             provenance; written first, checked on resume
    episodes/ep_000042.npz   one episode (:class:`EpisodeResult` arrays + JSON meta),
                             written to a temporary file, fsynced, then renamed

An episode file exists only complete: a run killed at any point (even ``kill -9``) leaves at
most a temporary file, which the next run removes. Resuming skips the episodes whose files load
and redoes the rest; since every episode is a deterministic function of (task, episode seed,
configuration), a resumed run ends with the same data as an uninterrupted one.
"""

from __future__ import annotations

import json
import os
from dataclasses import fields
from pathlib import Path
from typing import Any

import numpy as np

from ambit_lab.oracle.episode import EpisodeResult
from ambit_lab.oracle.exceptions import OracleError
from ambit_lab.tasks.atomic import atomic_savez, atomic_write_bytes

SCHEMA = 1
MANIFEST = "manifest.json"


class DatasetError(OracleError):
    """A dataset folder that is inconsistent, corrupted or does not match the requested run."""


def episode_seed(seed: int, episode: int) -> int:
    """The seed of one episode, independent of the order episodes run in."""
    return int(np.random.SeedSequence(seed, spawn_key=(episode,)).generate_state(1)[0])


def episode_path(root: Path, episode: int) -> Path:
    return root / "episodes" / f"ep_{episode:06d}.npz"


def write_episode(root: Path, episode: int, result: EpisodeResult) -> Path:
    """Write one episode atomically."""
    arrays = {f.name: getattr(result, f.name) for f in fields(result) if f.name != "meta"}
    meta = {"schema": SCHEMA, "episode": episode, **result.meta}
    path = episode_path(root, episode)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_savez(path, meta, arrays)  # temporary ".ep_*.tmp" beside it: see clean_partial
    return path


def read_episode(path: Path) -> EpisodeResult:
    """Load one episode file; a truncated or corrupted file raises :class:`DatasetError`."""
    names = [f.name for f in fields(EpisodeResult) if f.name != "meta"]
    try:
        with np.load(path, allow_pickle=False) as data:
            missing = [n for n in [*names, "meta_json"] if n not in data]
            if missing:
                raise DatasetError(f"{path}: not an oracle episode (missing {missing})")
            arrays = {n: data[n] for n in names}
            meta = json.loads(str(data["meta_json"]))
    except DatasetError:
        raise
    except Exception as err:  # zipfile.BadZipFile, EOFError, ValueError, OSError ...
        raise DatasetError(
            f"{path}: unreadable episode file ({type(err).__name__}: {err}); "
            "delete it and resume the run to recompute it"
        ) from err
    return EpisodeResult(**arrays, meta=meta)


def clean_partial(root: Path) -> list[Path]:
    """Remove temporary files left by an interrupted run; return what was removed."""
    removed = []
    for tmp in (root / "episodes").glob(".*.tmp"):
        tmp.unlink(missing_ok=True)
        removed.append(tmp)
    return removed


def write_manifest(root: Path, manifest: dict[str, Any]) -> None:
    root.mkdir(parents=True, exist_ok=True)
    text = json.dumps({"schema": SCHEMA, **manifest}, indent=2, sort_keys=True) + "\n"
    atomic_write_bytes(root / MANIFEST, text.encode())


def read_manifest(root: Path) -> dict[str, Any]:
    path = root / MANIFEST
    if not path.is_file():
        raise DatasetError(f"{root}: no {MANIFEST}; is this an oracle dataset folder?")
    return json.loads(path.read_text())


def check_resumable(existing: dict[str, Any], requested: dict[str, Any]) -> None:
    """A resume must be the same run: same robot, shard, seed and configuration (compared in
    their JSON form, as stored)."""
    requested = json.loads(json.dumps(requested))
    for key in ("robot", "shard_sha256", "seed", "cfg"):
        if existing.get(key) != requested.get(key):
            raise DatasetError(
                f"the dataset's manifest differs from this run in {key!r}: resume with the same "
                "robot, shard, seed and configuration, or write to a new folder"
            )


def done_episodes(root: Path) -> dict[int, Path]:
    """Episodes whose files exist (complete by construction), by episode index."""
    out = {}
    for path in sorted((root / "episodes").glob("ep_*.npz")):
        out[int(path.stem.split("_")[1])] = path
    return out


def load_dataset(root: str | os.PathLike[str]) -> tuple[dict[str, Any], dict[int, EpisodeResult]]:
    """The manifest and every episode of a dataset (corrupted files raise)."""
    root = Path(root)
    manifest = read_manifest(root)
    return manifest, {i: read_episode(p) for i, p in done_episodes(root).items()}
