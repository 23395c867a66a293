"""The workbench's per-tab state (episode or task, tolerance, selection, ghosts, playback time,
test-time constraints) and its JSON file.

One :class:`WorkbenchState` per browser tab; the server never shares one between tabs. The file
holds the constraints in :meth:`ambit_lab.planner.ConstraintSet.to_dict` form, so the planner
reads the same constraints.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any

from ambit_lab.planner import ConstraintError, ConstraintSet
from ambit_lab.planner.fan import TOLERANCE_NAMES

STATE_SCHEMA = 1


class StateError(ValueError):
    """A workbench state file that cannot be read; the message names the field."""


@dataclasses.dataclass(kw_only=True)
class WorkbenchState:
    """What one workbench tab shows.

    Attributes:
        robot: robot name (``r1`` or ``g1``).
        data_dir: the oracle dataset the episodes come from (None: no dataset).
        episode: dataset episode index (None: a task generated here, see ``task``).
        task: the task as a task dict (``ambit_lab.tasks.task_to_dict``) when it is not a
            dataset episode; ``task_seed`` is its oracle seed.
        task_seed: oracle seed of a generated task.
        tolerance: ``strict``, ``mild`` or ``loose``.
        selected: the selected candidate (None: none).
        ghosts: candidates drawn as ghost robots.
        ghost_t_s: time of the ghost configurations [s].
        playback_t_s: playback time [s].
        constraints: the test-time constraints.
        payload_kg: a test-time payload on each wrist [kg] (0: none); files without it load
            with none.
    """

    robot: str = "r1"
    data_dir: str | None = None
    episode: int | None = None
    task: dict[str, Any] | None = None
    task_seed: int = 0
    tolerance: str = "mild"
    selected: int | None = None
    ghosts: list[int] = dataclasses.field(default_factory=list)
    ghost_t_s: float = 0.0
    playback_t_s: float = 0.0
    constraints: ConstraintSet = dataclasses.field(default_factory=ConstraintSet)
    payload_kg: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (see :meth:`from_dict`)."""
        d = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        d["constraints"] = self.constraints.to_dict()
        d["ghosts"] = list(self.ghosts)
        return {"schema": STATE_SCHEMA, "type": "workbench_state", **d}

    @classmethod
    def from_dict(cls, d: Any) -> WorkbenchState:
        """Inverse of :meth:`to_dict`.

        Raises:
            StateError: a wrong schema, an unknown or ill-typed field, an invalid constraint.
        """
        if not isinstance(d, dict) or d.get("type") != "workbench_state":
            raise StateError("not a workbench state (expected type 'workbench_state')")
        if d.get("schema") != STATE_SCHEMA:
            raise StateError(f"schema: expected {STATE_SCHEMA}; got {d.get('schema')!r}")
        names = {f.name for f in dataclasses.fields(cls)}
        extra = sorted(set(d) - names - {"schema", "type"})
        if extra:
            raise StateError(f"{', '.join(extra)}: unexpected field(s); expected {sorted(names)}")
        kw = {k: v for k, v in d.items() if k in names}
        try:
            kw["constraints"] = ConstraintSet.from_dict(d.get("constraints", {"constraints": []}))
        except ConstraintError as e:
            raise StateError(str(e.prefixed("constraints"))) from None
        if kw.get("tolerance", "mild") not in TOLERANCE_NAMES:
            raise StateError(
                f"tolerance: one of {', '.join(TOLERANCE_NAMES)}; got {kw['tolerance']!r}"
            )
        for key in ("episode", "selected"):
            v = kw.get(key)
            if v is not None and (isinstance(v, bool) or not isinstance(v, int)):
                raise StateError(f"{key}: expected an integer or null; got {v!r}")
        for key in ("ghost_t_s", "playback_t_s", "payload_kg"):
            v = kw.get(key, 0.0)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise StateError(f"{key}: expected a finite number; got {v!r}")
        if kw.get("payload_kg", 0.0) < 0:
            raise StateError(f"payload_kg: expected >= 0 kg; got {kw['payload_kg']!r}")
        ghosts = kw.get("ghosts", [])
        if not isinstance(ghosts, list) or not all(isinstance(g, int) for g in ghosts):
            raise StateError(f"ghosts: expected a list of integers; got {ghosts!r}")
        return cls(**kw)

    def save(self, path: str | Path) -> Path:
        """Write the state as JSON; returns the path."""
        path = Path(path)
        path.write_text(json.dumps(self.to_dict(), indent=2) + "\n")
        return path

    @classmethod
    def load(cls, path: str | Path) -> WorkbenchState:
        """Read a state written by :meth:`save`; errors name the file and the field."""
        try:
            d = json.loads(Path(path).read_text())
        except json.JSONDecodeError as e:
            raise StateError(f"{path}: not valid JSON ({e})") from None
        try:
            return cls.from_dict(d)
        except StateError as e:
            raise StateError(f"{path}: {e}") from None


__all__ = ["STATE_SCHEMA", "StateError", "WorkbenchState"]
