"""The rollout record: everything a full-dynamics execution produced, per control step.

Saved as one ``.npz`` (arrays) with the configuration and metadata as a JSON string inside it,
so a record loads without the code that made it.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from ambit_lab.tasks.atomic import atomic_savez

RECORD_SCHEMA = 2
SLIP_M = 0.02  # foot displacement that counts as slip [m]


@dataclass(kw_only=True)
class RolloutRecord:
    """Per control step (N steps at 100 Hz) of one rollout.

    Attributes:
        t_s: (N,) times [s].
        q, v: (N, 31), (N, 30) measured state, pinocchio layout.
        q_ref, v_ref: (N, 31), (N, 30) the diff-IK reference.
        err_pos_m, err_rot_rad: (N, 2) hand errors against the task targets (left, right).
        p_world_com_m: (N, 3) centre of mass [m].
        com_support_margin_m: (N,) CoM projection margin to the initial support polygon [m]
            (> 0 inside; not shrunk).
        f_corners_n: (N, 8, 3) contact forces planned by the torque QP [N], world axes.
        f_feet_n: (N, 2, 3) contact forces MuJoCo applied on each foot [N], world axes.
        tau_nm: (N, 24) commanded torques [N m], config joint order.
        tau_saturated: (N, 24) torque within 1% of its limit.
        foot_disp_m: (N, 2) displacement of each foot from its initial position [m].
        self_collisions: (N,) robot-robot contacts.
        fell: (N,) the fall detector fired at or before this step.
        qp_status: (N,) torque-QP status (1 solved; PD executor: 1).
        wbik_status: (N,) diff-IK QP status of the step from k (1 solved; negative: fallback).
        wbik_step_s: (N,) wall time of the diff-IK step [s] (0 at the last step).
        exec_step_s: (N,) wall time of the executor's control computation [s].
        meta: robot, task id, mode, executor, configs, strategy, timings, and
            ``self_collision`` (None, or the first contact and every pair of bodies that touched,
            see :meth:`Simulation.self_collision_report`) (JSON-ready dict).
    """

    t_s: np.ndarray
    q: np.ndarray
    v: np.ndarray
    q_ref: np.ndarray
    v_ref: np.ndarray
    err_pos_m: np.ndarray
    err_rot_rad: np.ndarray
    p_world_com_m: np.ndarray
    com_support_margin_m: np.ndarray
    f_corners_n: np.ndarray
    f_feet_n: np.ndarray
    tau_nm: np.ndarray
    tau_saturated: np.ndarray
    foot_disp_m: np.ndarray
    self_collisions: np.ndarray
    fell: np.ndarray
    qp_status: np.ndarray
    wbik_status: np.ndarray
    wbik_step_s: np.ndarray
    exec_step_s: np.ndarray
    meta: dict[str, Any] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.t_s)

    def __repr__(self) -> str:
        return (
            f"RolloutRecord(robot={self.meta.get('robot')!r}, mode={self.meta.get('mode')!r}, "
            f"executor={self.meta.get('executor')!r}, steps={len(self)}, "
            f"fell={bool(self.fell.any())})"
        )

    @property
    def T_world_pelvis(self) -> np.ndarray:
        """Pelvis poses (N, 4, 4)."""
        from scipy.spatial.transform import Rotation

        T = np.tile(np.eye(4), (len(self), 1, 1))
        T[:, :3, 3] = self.q[:, :3]
        T[:, :3, :3] = Rotation.from_quat(self.q[:, 3:7]).as_matrix()  # (x, y, z, w), as pin's
        return T

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the record atomically (temporary file in the same folder, then rename)."""
        path = Path(path)
        arrays = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "meta"}
        meta = {"schema": RECORD_SCHEMA, **self.meta}
        atomic_savez(path, meta, arrays)
        return path

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> RolloutRecord:
        """Read a record written by :meth:`save`; a missing array is an error naming it."""
        with np.load(path, allow_pickle=False) as data:
            names = [f.name for f in fields(cls) if f.name != "meta"]
            missing = [n for n in names if n not in data]
            if missing or "meta_json" not in data:
                raise ValueError(
                    f"{path}: not a rollout record (missing {missing or ['meta_json']})"
                )
            meta = json.loads(str(data["meta_json"]))
            return cls(**{n: data[n] for n in names}, meta=meta)
