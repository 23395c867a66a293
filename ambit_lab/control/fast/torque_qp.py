"""The torque QP of :mod:`ambit_lab.control.torque_qp`, one compiled call per step."""

from __future__ import annotations

import numpy as np

from ambit_lab.control.fast.extension import check_same_model, extension, model_text
from ambit_lab.control.torque_qp import TorqueCommand, TorqueQP, TorqueQpCfg
from ambit_lab.model import Robot


class FastTorqueQP(TorqueQP):
    """:class:`TorqueQP` with :meth:`reset` and :meth:`solve` in C++ (same solution to
    round-off, same warm start from the previous active set, kept on the C++ side). DAQP runs
    with its equality reduction off (``daqp.solve``'s default is automatic): a quarter of the
    solve time, the same solution to ~1e-11 (benchmarks/qp_solvers)."""

    def __init__(self, robot: Robot, cfg: TorqueQpCfg | None = None) -> None:
        super().__init__(robot, cfg)
        ext = extension()
        c = self.cfg
        p = ext.TorqueParams()
        p.foot_ids = list(self.foot_ids)
        p.corner_ids = [fid for foot in self.corners_of_foot for fid in foot]
        p.G = self.G
        p.tau_max, p.q_lo, p.q_hi = self.tau_max, self.q_lo, self.q_hi
        p.damping = self.damping
        p.diag_w, p.lb, p.ub = self._diag_w, self._lb, self._ub
        p.kp_joint, p.kd_joint = c.kp_joint, c.kd_joint
        p.kp_pelvis, p.kd_pelvis = c.kp_pelvis, c.kd_pelvis
        p.kp_foot, p.kd_foot = c.kp_foot, c.kd_foot
        p.w_joint, p.w_pelvis, p.w_foot = c.w_joint, c.w_pelvis, c.w_foot
        p.limit_horizon, p.hard_feet = c.limit_horizon_s, c.hard_feet
        self._fast = ext.TorqueQp(model_text(self.model), p)
        check_same_model(self._fast, self.model)

    def __repr__(self) -> str:
        return f"FastTorqueQP(robot={self.robot.name!r}, mu={self.cfg.mu})"

    def reset(self, q0: np.ndarray) -> None:
        """Anchor the feet at their poses in ``q0`` (and forget the warm start)."""
        super().reset(q0)
        self._fast.reset([T.homogeneous for T in self.T_world_foot0])

    def solve(
        self,
        q: np.ndarray,
        v: np.ndarray,
        q_ref: np.ndarray,
        v_ref: np.ndarray,
        a_ref: np.ndarray | None = None,
    ) -> TorqueCommand:
        """As :meth:`TorqueQP.solve` (same arguments, same result), in one C++ call."""
        return TorqueCommand(*self._fast.solve(q, v, q_ref, v_ref, a_ref))
