"""Authoring a task in the workbench, as data: the Author task panel's state
(:class:`AuthoringState`) and the edits it makes to a task-file mapping (move a waypoint, retime
it, change the duration), each validated like a task file (:func:`~ambit_lab.tasks.task_from_dict`).

A waypoint is addressed by ``(side, k)``: the hand (``"left"`` or ``"right"``) and its index
(k >= 1; waypoint 0 is the initial pose and cannot move). In a rigid task (the transport arc)
both hands share their waypoints, so an edit of one hand's waypoint edits both.

Moving a waypoint's hand target by ``delta`` [m] (world axes) adds ``delta`` to the waypoint's
``p``: the target is ``p_world_hand(0) + d + (I - R_rel) pivot``, so it moves by exactly
``delta`` whatever the pivot (see :mod:`ambit_lab.tasks.trajectory`).
"""

from __future__ import annotations

import copy
import math
import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from ambit_lab.tasks import Task, task_from_dict

SIDES: tuple[str, str] = ("left", "right")
WaypointKey = tuple[str, int]  # (side, waypoint index k >= 1)


@dataclass(kw_only=True)
class AuthoringState:
    """The Author task panel.

    Attributes:
        editing: the waypoint gizmos and time sliders are shown ("Edit waypoints").
        task: the edited task as a task-file mapping (``task_to_dict`` form; None: not
            authoring yet).
        active: the tab shows the edited task, which has no oracle fan.
        dirty: edited since it was opened or saved.
        revision: edits applied so far (the edited task's id ends in ``-edit<revision>``).
        t_sat_s: frozen-body t_sat of the edited task [s] (``inf``: the frozen body never
            exceeds the strict tolerance; None: not computed yet).
        busy: t_sat is being computed (the tab's job thread).
        error: the message of the last refused edit ("" when the last edit was applied).
        path: the task file that "Save task" writes and "Open task for editing" reads.
        note: the last save or open ("" when none).
    """

    editing: bool = False
    task: dict[str, Any] | None = None
    active: bool = False
    dirty: bool = False
    revision: int = 0
    t_sat_s: float | None = None
    busy: bool = False
    error: str = ""
    path: str = "authored_task.json"
    note: str = ""

    def markdown(self) -> str:
        """The panel's status: the task, t_sat, dirty, the last error or note."""
        if self.task is None:
            return "not authoring: tick *Edit waypoints* to edit the current task"
        t_sat = (
            "computing ..."
            if self.busy or self.t_sat_s is None
            else ("never" if math.isinf(self.t_sat_s) else f"{self.t_sat_s:.2f} s")
        )
        lines = [
            f"**`{self.task['task_id']}`**{' (edited, unsaved)' if self.dirty else ''}, "
            f"T = {float(self.task['duration_s']):.2f} s",
            f"**frozen-body t_sat: {t_sat}**",
        ]
        if self.error:
            lines.append(f"**edit refused:** {self.error}")
        elif self.note:
            lines.append(self.note)
        return "  \n".join(lines)


def waypoint_keys(task: dict[str, Any]) -> list[WaypointKey]:
    """The movable waypoints of a task mapping: (side, k) for k >= 1, left then right (a rigid
    task's right hand shares the left's, so only the left's are listed)."""
    sides = SIDES[:1] if task.get("rigid") else SIDES
    return [(s, k) for s in sides for k in range(1, len(task[s]["waypoints"]))]


def waypoint_time_s(task: dict[str, Any], key: WaypointKey) -> float:
    """Arrival time [s] of waypoint ``key``."""
    side, k = key
    return float(task[side]["waypoints"][k]["t"])


def _edited(task: dict[str, Any], key: WaypointKey, edit: Any) -> dict[str, Any]:
    """A deep copy of ``task`` with ``edit(waypoint)`` applied to waypoint ``key`` (to both
    hands' in a rigid task)."""
    out = copy.deepcopy(task)
    side, k = key
    for s in SIDES if out.get("rigid") else (side,):
        edit(out[s]["waypoints"][k])
    return out


def moved_waypoint(
    task: dict[str, Any], key: WaypointKey, delta_m: np.ndarray | tuple[float, ...]
) -> dict[str, Any]:
    """``task`` with waypoint ``key``'s hand target moved by ``delta_m`` (3,) [m], world axes."""
    d = np.asarray(delta_m, dtype=float)

    def move(wp: dict[str, Any]) -> None:
        wp["p"] = [float(x) for x in np.asarray(wp["p"], dtype=float) + d]

    return _edited(task, key, move)


def retimed_waypoint(task: dict[str, Any], key: WaypointKey, t_s: float) -> dict[str, Any]:
    """``task`` with waypoint ``key`` arriving at ``t_s`` [s]."""

    def retime(wp: dict[str, Any]) -> None:
        wp["t"] = float(t_s)

    return _edited(task, key, retime)


def with_duration(task: dict[str, Any], duration_s: float) -> dict[str, Any]:
    """``task`` lasting ``duration_s`` [s]."""
    return copy.deepcopy(task) | {"duration_s": float(duration_s)}


def renamed(task: dict[str, Any], revision: int) -> dict[str, Any]:
    """``task`` with its id ending in ``-edit<revision>`` (an earlier suffix replaced)."""
    base = re.sub(r"-edit\d+$", "", str(task.get("task_id") or "authored"))
    return task | {"task_id": f"{base}-edit{revision}"}


def validated(task: dict[str, Any]) -> Task:
    """The task of a mapping, validated like a task file.

    Raises:
        TaskValidationError: the field path and what is wrong (the task library's message).
    """
    return task_from_dict(task)


def waypoint_targets_world(
    task: Task, T_world_hand0: np.ndarray, keys: list[WaypointKey]
) -> dict[WaypointKey, np.ndarray]:
    """World hand-target positions (3,) [m] at each waypoint's arrival, from the initial hand
    poses ``T_world_hand0`` (2, 4, 4) (left, right)."""
    out: dict[WaypointKey, np.ndarray] = {}
    for side, k in keys:
        t = np.array([getattr(task, side).t_s[k]])
        T = task.targets_world(T_world_hand0[0], T_world_hand0[1], t)[SIDES.index(side)]
        out[(side, k)] = T[0, :3, 3].copy()
    return out


__all__ = [
    "SIDES",
    "AuthoringState",
    "WaypointKey",
    "moved_waypoint",
    "renamed",
    "retimed_waypoint",
    "validated",
    "waypoint_keys",
    "waypoint_targets_world",
    "waypoint_time_s",
    "with_duration",
]
