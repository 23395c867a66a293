"""The simulation's per-step kinematic measurement in one compiled call."""

from __future__ import annotations

import numpy as np

from ambit_lab.control.fast.extension import check_same_model, extension, model_text
from ambit_lab.model import Robot

#: CoM (3), hand position (2) and orientation (2) errors, foot displacements (2), cos of the
#: pelvis tilt (1), CoM margin to the support polygon (1)
MEASURE_SIZE = 11


class FastMeasure:
    """What ``Simulation._measure`` computes with the Python bindings (its reference), to
    round-off, on the extension's own model and data: the MuJoCo state converted to pinocchio's
    q and v, CoM and its support margin, hand errors, foot displacements, pelvis tilt."""

    def __init__(self, robot: Robot) -> None:
        ext = extension()
        p = ext.MeasureParams()
        p.hand_ids = [robot.frame_id(h) for h in robot.cfg.hand_frames]
        p.foot_ids = [robot.frame_id(f.body) for f in robot.cfg.feet]
        idx = robot.index
        p.mj_qpos, p.mj_dof = [int(i) for i in idx.mj_qpos], [int(i) for i in idx.mj_dof]
        p.pin_q, p.pin_v = [int(i) for i in idx.pin_q], [int(i) for i in idx.pin_v]
        self._fast = ext.Measure(model_text(robot.pin_model), p)
        check_same_model(self._fast, robot.pin_model)
        self.out = np.zeros(MEASURE_SIZE)

    def reset(self, feet0: np.ndarray, A_hull: np.ndarray, b_hull: np.ndarray) -> None:
        """Anchor the feet (2, 3) [m] and the support polygon ``A p <= b`` (K, 2), (K,)."""
        self._fast.reset(np.ascontiguousarray(feet0), np.ascontiguousarray(A_hull), b_hull)

    def from_q(
        self, q: np.ndarray, T_world_hand: np.ndarray, quat_ref_xyzw: np.ndarray
    ) -> np.ndarray:
        """The values (``MEASURE_SIZE``) at q, in a buffer the next call reuses."""
        self._fast.measure(q, T_world_hand, quat_ref_xyzw, self.out)
        return self.out

    def from_mujoco(
        self,
        qpos: np.ndarray,
        qvel: np.ndarray,
        T_world_hand: np.ndarray,
        quat_ref_xyzw: np.ndarray,
        q_out: np.ndarray,
        v_out: np.ndarray,
    ) -> np.ndarray:
        """As :meth:`from_q` from MuJoCo's qpos and qvel; writes pinocchio's q and v too."""
        self._fast.measure_mj(qpos, qvel, T_world_hand, quat_ref_xyzw, q_out, v_out, self.out)
        return self.out
