"""Atomic file writes: a temporary file in the target's folder, fsync, then ``os.replace``.

A reader sees either the old file or the complete new one, never a partial write; a failed write
leaves no temporary file behind.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_UMASK = _umask()


@contextlib.contextmanager
def _temp_beside(path: Path) -> Iterator[Path]:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes 0600; give the file a normal file's mode
    tmp_path = Path(tmp)
    try:
        yield tmp_path
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise


def _fsync_file(path: Path) -> None:
    with open(path, "rb+") as f:
        os.fsync(f.fileno())


def fsync_dir(path: Path) -> None:
    """Flush a folder's entries (the renames into it) to disk, where the platform allows."""
    with contextlib.suppress(OSError):
        fd = os.open(path, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def atomic_write(path: str | os.PathLike[str], write: Callable[[Path], object]) -> None:
    """Write ``path`` atomically; ``write(tmp_path)`` writes the content to a temporary path."""
    path = Path(path)
    with _temp_beside(path) as tmp:
        write(tmp)
        _fsync_file(tmp)
        os.replace(tmp, path)
    fsync_dir(path.parent)


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    atomic_write(path, lambda tmp: tmp.write_bytes(data))


def atomic_savez(
    path: str | os.PathLike[str], meta: dict[str, Any], arrays: Mapping[str, np.ndarray]
) -> None:
    """Write ``arrays`` and ``meta`` (as the JSON string array ``meta_json``) to one compressed
    ``.npz`` at ``path``, atomically (the records, episodes and evaluations of the project)."""

    def write(tmp: Path) -> None:
        with open(tmp, "wb") as fh:  # a file object: savez would append ".npz" to a path
            payload: dict[str, Any] = {"meta_json": np.array(json.dumps(meta)), **arrays}
            np.savez_compressed(fh, **payload)

    atomic_write(path, write)


def remove_temporaries(root: str | os.PathLike[str], pattern: str) -> int:
    """Delete the temporary files an interrupted atomic write left under ``root`` (``pattern``
    is a glob of their names, e.g. ``"*/*/.*.tmp"``); how many."""
    n = 0
    for tmp in Path(root).glob(pattern):
        tmp.unlink(missing_ok=True)
        n += 1
    return n
