"""Task files: round-trips, and refusal of bad files with a message naming the field."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from ambit_lab.tasks import (
    FAMILY_NAMES,
    TaskFileError,
    TaskSuiteCfg,
    load_task_file,
    sample_task,
    save_task_file,
)

GOOD: dict[str, Any] = {
    "family": "forward_reach",
    "duration_s": 4.0,
    "frame": "initial_hand",
    "left": {
        "waypoints": [
            {"t": 0.0, "p": [0, 0, 0], "quat_wxyz": [1, 0, 0, 0]},
            {"t": 1.5, "p": [0.2, 0.0, 0.0], "hold_s": 0.5},
            {"t": 3.0, "p": [0.3, 0.0, 0.05], "quat_wxyz": [0.9961947, 0.0, 0.0871557, 0.0]},
        ]
    },
    "right": {
        "waypoints": [
            {"t": 0.0, "p": [0, 0, 0]},
            {"t": 3.0, "p": [0.3, 0.0, 0.05]},
        ]
    },
}


def _write(tmp_path: Path, d: dict[str, Any], suffix: str = ".json") -> Path:
    path = tmp_path / f"task{suffix}"
    if suffix == ".json":
        path.write_text(json.dumps(d))
    else:
        path.write_text(yaml.safe_dump(d))
    return path


@pytest.mark.parametrize("suffix", [".json", ".yaml"])
def test_good_file_loads(tmp_path: Path, suffix: str) -> None:
    """A valid hand-written file loads (JSON and YAML), with the defaults filled in."""
    task = load_task_file(_write(tmp_path, GOOD, suffix))
    assert task.family == "forward_reach" and task.duration_s == 4.0 and not task.rigid
    np.testing.assert_array_equal(task.left.hold_s, [0.0, 0.5, 0.0])
    np.testing.assert_allclose(task.sample([3.5]).left.p_m[0], [0.3, 0.0, 0.05])


@pytest.mark.parametrize("family", FAMILY_NAMES)
@pytest.mark.parametrize("suffix", [".json", ".yml"])
def test_round_trip(tmp_path: Path, family: str, suffix: str) -> None:
    """save_task_file then load_task_file gives back the same task, bit for bit."""
    task = sample_task(TaskSuiteCfg(), family, np.random.default_rng(11), task_id="x", seed=4)
    path = tmp_path / f"t{suffix}"
    save_task_file(task, path)
    back = load_task_file(path)
    assert (back.family, back.duration_s, back.rigid) == (task.family, task.duration_s, task.rigid)
    assert (back.task_id, back.seed, dict(back.params)) == ("x", 4, dict(task.params))
    for a, b in ((task.left, back.left), (task.right, back.right)):
        assert a.same_waypoints(b)
        np.testing.assert_array_equal(a.pivot_m, b.pivot_m)
    assert [p.name for p in tmp_path.iterdir()] == [path.name]


def _edit(path: str, value: Any) -> dict[str, Any]:
    """A copy of GOOD with the field at a dotted path set to value (or removed, for _DELETE)."""
    d = copy.deepcopy(GOOD)
    keys: list[Any] = []
    for part in path.split("."):
        name, _, rest = part.partition("[")
        keys.append(name)
        if rest:
            keys.append(int(rest.rstrip("]")))
    node: Any = d
    for key in keys[:-1]:
        node = node[key]
    if value is _DELETE:
        del node[keys[-1]]
    else:
        node[keys[-1]] = value
    return d


_DELETE = object()


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("family", "reach", "family: unknown family 'reach'; valid families: forward_reach"),
        ("duration_s", 7.0, "duration_s: 7.0 s is outside [3.0, 6.0] s"),
        ("duration_s", 2.0, "duration_s: 2.0 s is outside"),
        ("duration_s", "4", "duration_s: expected a number"),
        ("duration_s", _DELETE, "duration_s: missing field"),
        ("frame", "world", "frame: unknown frame 'world'"),
        ("right", _DELETE, "right: missing field"),
        (
            "left.waypoints[2].quat_wxyz",
            [1.3, 0, 0, 0],
            "left.waypoints[2].quat_wxyz: not a unit quaternion (norm 1.3)",
        ),
        (
            "left.waypoints[2].quat_wxyz",
            [1, 0, 0],
            "left.waypoints[2].quat_wxyz: expected a list of 4",
        ),
        ("left.waypoints[1].t", math.nan, "left.waypoints[1].t: not finite"),
        ("right.waypoints[1].p", [0.1, math.inf, 0.0], "right.waypoints[1].p[1]: not finite"),
        ("right.waypoints[1].p", _DELETE, "right.waypoints[1].p: missing field"),
        ("left.waypoints[1].t", 3.5, "left.waypoints[2].t: times must increase"),
        (
            "left.waypoints[2].t",
            1.8,
            "left.waypoints[2].t: times must increase past the previous hold",
        ),
        ("left.waypoints[2].hold_s", 1.5, "left.waypoints[2].t: beyond the duration"),
        ("left.waypoints[0].t", 0.2, "left.waypoints[0].t: the first waypoint is the initial pose"),
        ("left.waypoints[0].p", [0.1, 0, 0], "left.waypoints[0].p: the first waypoint"),
        ("left.waypoints", [], "left.waypoints: expected a non-empty list"),
        ("left.waypoint", [], "left.waypoint: unknown field; valid fields: waypoints, pivot_m"),
        ("right.waypoints[0].quat", [1, 0, 0, 0], "right.waypoints[0].quat: unknown field"),
        ("rigid", True, "right.waypoints: a rigid task needs the same waypoints"),
        ("rigid", "yes", "rigid: expected true or false"),
        ("seed", 1.5, "seed: expected an integer"),
        ("params", {"a": math.nan}, "params.a: not finite"),
    ],
)
def test_bad_file_is_refused(tmp_path: Path, field: str, value: Any, message: str) -> None:
    """A bad file is refused with a TaskFileError naming the file and the field."""
    path = _write(tmp_path, _edit(field, value))
    with pytest.raises(TaskFileError) as info:
        load_task_file(path)
    assert message in str(info.value)
    assert str(info.value).startswith(str(path))


def test_unparsable_and_wrong_suffix_are_refused(tmp_path: Path) -> None:
    """A file that is not JSON, a top level that is not a mapping, and an unknown suffix are
    refused."""
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(TaskFileError, match="cannot read"):
        load_task_file(bad)
    bad.write_text("[1, 2]")
    with pytest.raises(TaskFileError, match="expected a mapping"):
        load_task_file(bad)
    with pytest.raises(TaskFileError, match="unknown suffix"):
        load_task_file(tmp_path / "task.txt")


def test_transport_arc_file_defaults_to_rigid(tmp_path: Path) -> None:
    """A transport_arc file without `rigid` is rigid, and keeps the hands' relative pose."""
    wps = [
        {"t": 0.0, "p": [0, 0, 0]},
        {"t": 3.0, "p": [0, 0, 0.1], "quat_wxyz": [0.9659258, 0, 0, 0.2588190], "hold_s": 1.0},
    ]
    d = {
        "family": "transport_arc",
        "duration_s": 4.0,
        "frame": "initial_hand",
        "left": {"pivot_m": [0.2, -0.15, 0.0], "waypoints": wps},
        "right": {"pivot_m": [0.2, 0.15, 0.0], "waypoints": wps},
    }
    task = load_task_file(_write(tmp_path, d, ".yaml"))
    assert task.rigid
    T_l0, T_r0 = np.eye(4), np.eye(4)
    T_l0[:3, 3], T_r0[:3, 3] = [0.3, 0.15, 0.9], [0.3, -0.15, 0.9]
    T_l, T_r = task.targets_world(T_l0, T_r0, np.linspace(0, 4, 101))
    rel = np.linalg.inv(T_l) @ T_r
    np.testing.assert_allclose(rel, np.broadcast_to(rel[0], rel.shape), atol=1e-9)
