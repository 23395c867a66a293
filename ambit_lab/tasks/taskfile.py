"""Hand-written tasks: the task-file schema, its loader (with validation) and its writer.

A task file is JSON (``.json``) or YAML (``.yaml``, ``.yml``) holding one mapping::

    family: forward_reach        # required; one of the five families
    duration_s: 4.0              # required; T in [3, 6] s
    frame: initial_hand          # required; the only frame: offsets from the initial hand poses
    rigid: false                 # optional; default true for transport_arc, else false
    task_id: my_reach            # optional string
    seed: null                   # optional integer (the shard seed, for generated tasks)
    params: {}                   # optional mapping of scalars (a record; not used to build)
    left:                        # required, and likewise right
      pivot_m: [0, 0, 0]         # optional [m]; see ambit_lab.tasks.trajectory
      waypoints:                 # required, at least one; the first is t = 0, zero offset
        - {t: 0.0, p: [0, 0, 0], quat_wxyz: [1, 0, 0, 0]}
        - {t: 2.0, p: [0.3, 0, 0.05], quat_wxyz: [1, 0, 0, 0], hold_s: 1.0}
    right: {...}

Per waypoint: ``t`` arrival time [s] (required), ``p`` position offset [m] in world axes
(required), ``quat_wxyz`` orientation offset R_rel as a unit quaternion (w, x, y, z) applied in
the world frame, ``R_world_hand(t) = R_rel(t) R_world_hand(0)`` (optional, default identity),
``hold_s`` rest after arriving [s] (optional, default 0). Segments between waypoints are
minimum-jerk; after the last waypoint the hand holds until T.

Validation refuses, with a :class:`~ambit_lab.tasks.exceptions.TaskFileError` naming the field
path (e.g. ``left.waypoints[2].quat_wxyz: not a unit quaternion (norm 1.3)``): a missing or
unknown field, a wrong type, NaN or infinity, an unknown family (the valid ones are listed), T
outside [3, 6] s, a quaternion whose norm is off 1 by more than 1e-3 (closer ones are
normalised), waypoint times that do not increase past the previous hold or end after T, a first
waypoint that is not the initial pose, a rigid task whose hands have different waypoints.
The full description is in ``docs/task_file.md``.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from ambit_lab.tasks.atomic import atomic_write_bytes
from ambit_lab.tasks.exceptions import TaskFileError, TaskValidationError
from ambit_lab.tasks.trajectory import FAMILY_NAMES, HandTrajectory, Task

FRAMES = ("initial_hand",)
_TOP_FIELDS = (
    "family",
    "duration_s",
    "frame",
    "rigid",
    "task_id",
    "seed",
    "params",
    "left",
    "right",
)
_HAND_FIELDS = ("waypoints", "pivot_m")
_WAYPOINT_FIELDS = ("t", "p", "quat_wxyz", "hold_s")
_SUFFIXES = (".json", ".yaml", ".yml")


def _check_fields(d: Any, path: str, required: tuple[str, ...], allowed: tuple[str, ...]) -> None:
    if not isinstance(d, Mapping):
        raise TaskValidationError(path, f"expected a mapping, got {type(d).__name__}")
    for key in d:
        if key not in allowed:
            raise TaskValidationError(
                f"{path}.{key}" if path else str(key),
                f"unknown field; valid fields: {', '.join(allowed)}",
            )
    for key in required:
        if key not in d:
            raise TaskValidationError(f"{path}.{key}" if path else key, "missing field")


def _number(x: Any, path: str) -> float:
    if isinstance(x, bool) or not isinstance(x, int | float):
        raise TaskValidationError(path, f"expected a number, got {x!r}")
    if not math.isfinite(x):
        raise TaskValidationError(path, f"not finite: {x!r}")
    return float(x)


def _vector(x: Any, path: str, n: int) -> list[float]:
    if not isinstance(x, list | tuple) or len(x) != n:
        raise TaskValidationError(path, f"expected a list of {n} numbers, got {x!r}")
    return [_number(v, f"{path}[{i}]") for i, v in enumerate(x)]


def _hand_from_dict(d: Any, path: str) -> HandTrajectory:
    _check_fields(d, path, ("waypoints",), _HAND_FIELDS)
    wps = d["waypoints"]
    if not isinstance(wps, list) or not wps:
        raise TaskValidationError(f"{path}.waypoints", "expected a non-empty list of waypoints")
    t, p, q, hold = [], [], [], []
    for k, wp in enumerate(wps):
        wpath = f"{path}.waypoints[{k}]"
        _check_fields(wp, wpath, ("t", "p"), _WAYPOINT_FIELDS)
        t.append(_number(wp["t"], f"{wpath}.t"))
        p.append(_vector(wp["p"], f"{wpath}.p", 3))
        q.append(_vector(wp.get("quat_wxyz", [1.0, 0.0, 0.0, 0.0]), f"{wpath}.quat_wxyz", 4))
        hold.append(_number(wp.get("hold_s", 0.0), f"{wpath}.hold_s"))
    pivot = _vector(d.get("pivot_m", [0.0, 0.0, 0.0]), f"{path}.pivot_m", 3)
    try:
        return HandTrajectory(t_s=t, p_rel_m=p, quat_rel_wxyz=q, hold_s=hold, pivot_m=pivot)
    except TaskValidationError as exc:
        raise exc.prefixed(path) from None


def task_from_dict(d: Any) -> Task:
    """Build a :class:`Task` from a task-file mapping, validating it.

    Raises:
        TaskValidationError: the field path and what is wrong (see the module docstring).
    """
    _check_fields(d, "", ("family", "duration_s", "frame", "left", "right"), _TOP_FIELDS)
    if d["family"] not in FAMILY_NAMES:
        raise TaskValidationError(
            "family", f"unknown family {d['family']!r}; valid families: {', '.join(FAMILY_NAMES)}"
        )
    if d["frame"] not in FRAMES:
        raise TaskValidationError("frame", f"unknown frame {d['frame']!r}; valid: {FRAMES}")
    duration_s = _number(d["duration_s"], "duration_s")
    rigid = d.get("rigid", d["family"] == "transport_arc")
    if not isinstance(rigid, bool):
        raise TaskValidationError("rigid", f"expected true or false, got {rigid!r}")
    task_id = d.get("task_id", "")
    if not isinstance(task_id, str):
        raise TaskValidationError("task_id", f"expected a string, got {task_id!r}")
    seed = d.get("seed")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int)):
        raise TaskValidationError("seed", f"expected an integer or null, got {seed!r}")
    params = d.get("params", {})
    if not isinstance(params, Mapping):
        raise TaskValidationError("params", f"expected a mapping, got {params!r}")
    for key, value in params.items():
        if isinstance(value, float) and not math.isfinite(value):
            raise TaskValidationError(f"params.{key}", f"not finite: {value!r}")
    return Task(
        family=d["family"],
        duration_s=duration_s,
        left=_hand_from_dict(d["left"], "left"),
        right=_hand_from_dict(d["right"], "right"),
        params=params,
        rigid=rigid,
        task_id=task_id,
        seed=seed,
    )


def _hand_to_dict(hand: HandTrajectory) -> dict[str, Any]:
    return {
        "pivot_m": hand.pivot_m.tolist(),
        "waypoints": [
            {
                "t": float(hand.t_s[k]),
                "p": hand.p_rel_m[k].tolist(),
                "quat_wxyz": hand.quat_rel_wxyz[k].tolist(),
                "hold_s": float(hand.hold_s[k]),
            }
            for k in range(len(hand.t_s))
        ],
    }


def task_to_dict(task: Task) -> dict[str, Any]:
    """The task-file mapping of a task (JSON-ready; floats round-trip exactly)."""
    return {
        "family": task.family,
        "duration_s": task.duration_s,
        "frame": FRAMES[0],
        "rigid": task.rigid,
        "task_id": task.task_id,
        "seed": task.seed,
        "params": dict(task.params),
        "left": _hand_to_dict(task.left),
        "right": _hand_to_dict(task.right),
    }


def _suffix(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix not in _SUFFIXES:
        raise TaskFileError(str(path), "", f"unknown suffix {suffix!r}; use {', '.join(_SUFFIXES)}")
    return suffix


def load_task_file(path: str | os.PathLike[str]) -> Task:
    """Load and validate a task file (JSON or YAML, by suffix).

    Raises:
        TaskFileError: the file cannot be read or parsed, or a field is invalid (named by path).
    """
    path = Path(path)
    suffix = _suffix(path)
    try:
        text = path.read_text(encoding="utf-8")
        d = json.loads(text) if suffix == ".json" else yaml.safe_load(text)
    except (OSError, ValueError, yaml.YAMLError) as exc:
        raise TaskFileError(str(path), "", f"cannot read: {exc}") from None
    try:
        return task_from_dict(d)
    except TaskValidationError as exc:
        raise TaskFileError(str(path), exc.field, exc.reason) from None


def save_task_file(task: Task, path: str | os.PathLike[str]) -> None:
    """Write ``task`` as a task file (JSON or YAML, by suffix), atomically."""
    path = Path(path)
    d = task_to_dict(task)
    if _suffix(path) == ".json":
        text = json.dumps(d, indent=2, allow_nan=False) + "\n"
    else:
        text = yaml.safe_dump(d, sort_keys=False, default_flow_style=None)
    atomic_write_bytes(path, text.encode("utf-8"))
