"""The held-out episodes of the closed-loop experiments (E4, E3; paper Sec. V protocol), as one
small committed file, so that E4 and E3 run from a fresh clone without the oracle data set.

The file holds the *solvable* episodes (at least one oracle candidate valid at the tolerance)
of the model's test split (never seen in training) and, as the tuning set on which runtime
hyperparameters may be chosen, the first ``n_tuning`` solvable episodes of its validation
split; for each, the task (a task-file dict), its family and the oracle's t_sat and valid
count. Made by ``ambit exp heldout``; read by :func:`load_heldout`.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ambit_lab.control.tolerance import tolerance_column
from ambit_lab.experiments.exceptions import ExperimentInputError
from ambit_lab.learn import load_checkpoint
from ambit_lab.oracle.dataset import done_episodes, read_episode, read_manifest
from ambit_lab.provenance import REPO, provenance
from ambit_lab.tasks import Task, task_from_dict
from ambit_lab.tasks.atomic import atomic_write

HELDOUT_SCHEMA = 1
#: Where the shipped held-out sets live (``<robot>_main.json``).
HELDOUT_DIR = REPO / "data" / "heldout"


def default_heldout(robot: str) -> Path:
    """The shipped held-out set of a robot."""
    return HELDOUT_DIR / f"{robot}_main.json"


@dataclass(frozen=True, kw_only=True)
class HeldoutSet:
    """Held-out test and tuning episodes with their tasks.

    Attributes:
        robot: robot name.
        test: solvable test-split episode indices, in index order.
        tuning: solvable validation-split episode indices (hyperparameter choice only).
        tasks: episode -> task-file dict.
        info: episode -> {family, t_sat_s, n_valid}.
        sha256: digest of the file's content (results record it).
        data: the oracle data set it was made from (a path on the machine that made it).
    """

    robot: str
    test: tuple[int, ...]
    tuning: tuple[int, ...]
    tasks: dict[int, dict[str, Any]]
    info: dict[int, dict[str, Any]]
    sha256: str
    data: str = ""

    def task(self, episode: int) -> Task:
        return task_from_dict(self.tasks[episode])


def make_heldout(
    data: str | os.PathLike[str],
    ckpt: str | os.PathLike[str],
    *,
    tolerance: str = "mild",
    n_tuning: int = 24,
) -> dict[str, Any]:
    """The held-out file's content for the test split of ``ckpt`` over the oracle data ``data``.

    Raises:
        ExperimentInputError: a split episode has no file in ``data`` (another data set).
    """
    ck = load_checkpoint(ckpt)
    files = done_episodes(Path(data))
    col = tolerance_column(tolerance)
    tasks: dict[str, Any] = {}
    info: dict[str, Any] = {}

    def solvable(split: tuple[int, ...], name: str, limit: int | None) -> list[int]:
        missing = [e for e in split if e not in files]
        if missing:
            raise ExperimentInputError(
                f"{data}: {name} episodes {missing[:5]} of {ckpt} have no file: give the data "
                "set the checkpoint was trained on"
            )
        out: list[int] = []
        for e in sorted(split):
            if limit is not None and len(out) >= limit:
                break
            ep = read_episode(files[e])
            n_valid = int(ep.valid[:, col].sum())
            if n_valid:
                out.append(e)
                tasks[str(e)] = ep.meta["task"]
                info[str(e)] = {
                    "family": ep.meta["family"],
                    "t_sat_s": ep.meta["t_sat_s"],
                    "n_valid": n_valid,
                }
        return out

    test = solvable(tuple(ck.split.test), "test", None)
    tuning = solvable(tuple(ck.split.val), "validation", n_tuning)
    manifest = read_manifest(Path(data))
    return {
        "schema": HELDOUT_SCHEMA,
        "robot": ck.robot,
        "tolerance": tolerance,
        "data_id": ck.data.get("id"),
        "shard_sha256": manifest.get("shard_sha256"),
        "split": {"test": list(ck.split.test), "val": list(ck.split.val)},
        "test": test,
        "tuning": tuning,
        "tasks": tasks,
        "info": info,
        "provenance": provenance(ckpt=str(ckpt), data=str(data)),
    }


def write_heldout(path: str | os.PathLike[str], content: dict[str, Any]) -> Path:
    """Write a held-out file atomically."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    text = json.dumps(content, indent=1) + "\n"
    atomic_write(p, lambda tmp: tmp.write_text(text))
    return p


def load_heldout(path: str | os.PathLike[str], robot: str | None = None) -> HeldoutSet:
    """Read a held-out file.

    Raises:
        ExperimentInputError: missing, unreadable, of another schema or another robot.
    """
    p = Path(path)
    if not p.is_file():
        raise ExperimentInputError(
            f"{p}: no held-out file; make one with `ambit exp heldout --data DATA --ckpt C --out "
            f"{p}`"
        )
    raw = p.read_bytes()
    try:
        d = json.loads(raw)
    except json.JSONDecodeError as err:
        raise ExperimentInputError(f"{p}: not JSON ({err})") from err
    if d.get("schema") != HELDOUT_SCHEMA:
        raise ExperimentInputError(
            f"{p}: held-out schema {d.get('schema')!r}, this version reads {HELDOUT_SCHEMA}"
        )
    if robot is not None and d.get("robot") != robot:
        raise ExperimentInputError(f"{p}: a held-out set of {d.get('robot')!r}, not {robot!r}")
    return HeldoutSet(
        robot=d["robot"],
        test=tuple(int(e) for e in d["test"]),
        tuning=tuple(int(e) for e in d["tuning"]),
        tasks={int(k): v for k, v in d["tasks"].items()},
        info={int(k): v for k, v in d["info"].items()},
        sha256=hashlib.sha256(raw).hexdigest(),
        data=str(d.get("provenance", {}).get("data", "")),
    )


__all__ = [
    "HELDOUT_DIR",
    "HeldoutSet",
    "default_heldout",
    "load_heldout",
    "make_heldout",
    "write_heldout",
]
