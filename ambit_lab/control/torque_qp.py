"""The whole-body torque QP (paper Sec. IV-E): floating-base inverse dynamics with eight
sole-corner contact forces in friction pyramids.

Decision variables ``z = (a, lambda)``: generalised accelerations a (nv = 30, pinocchio layout)
and, per sole corner, the 4 non-negative coefficients of the edges of its friction pyramid
(mu = 0.7), so that the corner force is ``f_c = G lambda_c`` (world axes) and the pyramid is
exactly the bound ``lambda >= 0``. Joint torques are eliminated: ``tau = M_j a + h_j + d v -
J_cj^T f`` (``d``: the joints' viscous damping, which MuJoCo applies); their bounds become
linear rows. Rows: the 6 base equations as equalities, ``M_b a + h_b = J_cb^T f``; 24 two-sided
torque rows. Costs (weighted least squares): acceleration-level PD on the 24 joints toward the
diff-IK reference, on the pelvis pose toward the planned pelvis pose, a stiff 6-D task per foot
keeping it on its initial pose, and small regularisers on a and lambda. Joint position limits
enter as bounds on the joint accelerations (the state one control period ahead stays inside).

pinocchio + DAQP rather than placo's DynamicsSolver: the formulation above is exact here (hard
base rows, exact pyramids, torque bounds on eliminated torques), with no hidden task scaling,
and one 62-variable QP with 30 rows solves in tens of microseconds.

Torques are applied by zero-order hold: the QP runs at 100 Hz and its torques stay on the
motors for the 5 physics steps of 2 ms that follow.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import daqp
import numpy as np
import pinocchio as pin

from ambit_lab.model import Robot

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
LOCAL = pin.ReferenceFrame.LOCAL


@dataclass(frozen=True, kw_only=True)
class TorqueQpCfg:
    """Gains [1/s^2, 1/s], weights and friction of the torque QP."""

    mu: float = 0.7  # friction coefficient of the pyramids [-]
    kp_joint: float = 400.0  # joint PD stiffness [1/s^2]
    kd_joint: float = 40.0  # joint PD damping [1/s]
    kp_pelvis: float = 400.0
    kd_pelvis: float = 40.0
    kp_foot: float = 400.0
    kd_foot: float = 40.0
    w_joint: float = 1.0
    w_pelvis: float = 10.0
    w_foot: float = 1000.0
    w_acc_reg: float = 1e-6
    w_force_reg: float = 1e-6
    f_max_n: float = 1000.0  # upper bound on each pyramid coefficient [N]
    limit_horizon_s: float = 0.01  # joint limits are enforced on the state this far ahead [s]


class TorqueCommand(NamedTuple):
    """Solution of one step: torques (24,) [N m] in config joint order, accelerations (nv,),
    corner forces (8, 3) [N] world axes, status (1 solved)."""

    tau_nm: np.ndarray
    a: np.ndarray
    f_corners_n: np.ndarray
    status: int


class TorqueQP:
    """The torque QP of one robot; call :meth:`reset` with the initial configuration (feet
    anchored there) and :meth:`solve` every control step."""

    def __init__(self, robot: Robot, cfg: TorqueQpCfg | None = None) -> None:
        self.robot = robot
        self.cfg = cfg or TorqueQpCfg()
        self.model = robot.pin_model
        self.data = self.model.createData()
        self.nv = self.model.nv
        self.corner_ids = [robot.frame_id(f) for f in robot.cfg.sole_corner_frames]
        self.foot_ids = [robot.frame_id(f.body) for f in robot.cfg.feet]
        self.nc = len(self.corner_ids)
        mu = self.cfg.mu
        edges = np.array([[mu, 0, 1], [-mu, 0, 1], [0, mu, 1], [0, -mu, 1]], dtype=float)
        self.G = (edges / np.linalg.norm(edges, axis=1, keepdims=True)).T  # (3, 4)
        self.nz = self.nv + 4 * self.nc
        idx = robot.index
        self.joint_v = idx.pin_v  # (24,) config order -> v index
        self.tau_max = np.array([j.tau_max_nm for j in robot.cfg.joints])
        self.damping = self.model.damping.copy()
        self.q_lo = self.model.lowerPositionLimit[7:].copy()
        self.q_hi = self.model.upperPositionLimit[7:].copy()
        self.T_world_foot0: list[pin.SE3] = []

    def __repr__(self) -> str:
        return f"TorqueQP(robot={self.robot.name!r}, mu={self.cfg.mu})"

    def reset(self, q0: np.ndarray) -> None:
        """Anchor the feet at their poses in ``q0``."""
        pin.framesForwardKinematics(self.model, self.data, q0)
        self.T_world_foot0 = [self.data.oMf[f].copy() for f in self.foot_ids]

    def solve(
        self,
        q: np.ndarray,
        v: np.ndarray,
        q_ref: np.ndarray,
        v_ref: np.ndarray,
        a_ref: np.ndarray | None = None,
    ) -> TorqueCommand:
        """One step: accelerations, contact forces and torques that track (q_ref, v_ref).

        Args:
            q, v: measured state, pinocchio layout (nq,), (nv,).
            q_ref, v_ref: reference state (the diff-IK output), pinocchio layout.
            a_ref: feed-forward reference acceleration (nv,), default zero.
        """
        cfg, model, data, nv = self.cfg, self.model, self.data, self.nv
        pin.forwardKinematics(model, data, q, v, np.zeros(nv))
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        h = pin.nonLinearEffects(model, data, q, v) + self.damping * v
        a_ff = np.zeros(nv) if a_ref is None else a_ref

        # contact Jacobians (linear, world axes) mapped through the pyramid edges
        JcT_G = np.zeros((nv, 4 * self.nc))
        Jc = np.zeros((3 * self.nc, nv))
        for i, fid in enumerate(self.corner_ids):
            J = pin.getFrameJacobian(model, data, fid, LWA)[:3]
            Jc[3 * i : 3 * i + 3] = J
            JcT_G[:, 4 * i : 4 * i + 4] = J.T @ self.G

        H = np.zeros((self.nz, self.nz))
        g = np.zeros(self.nz)

        def add(A: np.ndarray, b: np.ndarray, w: float) -> None:
            H[:nv, :nv] += w * (A.T @ A)
            g[:nv] -= w * (A.T @ b)

        # joints: PD toward the reference
        jv = self.joint_v
        a_j = a_ff[jv] + cfg.kp_joint * (q_ref[7:] - q[7:]) + cfg.kd_joint * (v_ref[jv] - v[jv])
        H[jv, jv] += cfg.w_joint
        g[jv] -= cfg.w_joint * a_j
        # pelvis: PD on the pose in the local frame (pinocchio's base acceleration coordinates)
        M_b = pin.XYZQUATToSE3(q[:7])
        M_ref = pin.XYZQUATToSE3(q_ref[:7])
        e_b = pin.log6(M_b.actInv(M_ref)).vector
        v_ref_b = (M_b.actInv(M_ref)).act(pin.Motion(v_ref[:6])).vector
        a_b = a_ff[:6] + cfg.kp_pelvis * e_b + cfg.kd_pelvis * (v_ref_b - v[:6])
        H[np.arange(6), np.arange(6)] += cfg.w_pelvis
        g[:6] -= cfg.w_pelvis * a_b
        # feet: stay on their initial poses (6-D, local frame)
        for fid, T0 in zip(self.foot_ids, self.T_world_foot0, strict=True):
            J = pin.getFrameJacobian(model, data, fid, LOCAL)
            drift = pin.getFrameAcceleration(model, data, fid, LOCAL).vector
            vel = pin.getFrameVelocity(model, data, fid, LOCAL).vector
            e_f = pin.log6(data.oMf[fid].actInv(T0)).vector
            add(J, cfg.kp_foot * e_f - cfg.kd_foot * vel - drift, cfg.w_foot)
        H[np.arange(nv), np.arange(nv)] += cfg.w_acc_reg
        H[np.arange(nv, self.nz), np.arange(nv, self.nz)] += cfg.w_force_reg

        # rows: base equations (equalities), joint torque bounds
        A = np.zeros((6 + 24, self.nz))
        A[:6, :nv] = M[:6]
        A[:6, nv:] = -JcT_G[:6]
        A[6:, :nv] = M[jv]
        A[6:, nv:] = -JcT_G[jv]
        lo = np.concatenate([-h[:6], -self.tau_max - h[jv]])
        hi = np.concatenate([-h[:6], self.tau_max - h[jv]])
        lb = np.concatenate([np.full(nv, -1e6), np.zeros(4 * self.nc)])
        ub = np.concatenate([np.full(nv, 1e6), np.full(4 * self.nc, cfg.f_max_n)])
        # joint position limits at the acceleration level over one control period
        T = cfg.limit_horizon_s
        qj, vj = q[7:], v[jv]
        a_hi = 2.0 * (self.q_hi - qj - vj * T) / T**2
        a_lo = 2.0 * (self.q_lo - qj - vj * T) / T**2
        lb[jv] = np.minimum(a_lo, a_hi)
        ub[jv] = a_hi
        sense = np.zeros(self.nz + len(lo), dtype=np.int32)
        sense[self.nz : self.nz + 6] = 5
        z, _, status, _ = daqp.solve(
            H, g, A, np.concatenate([ub, hi]), np.concatenate([lb, lo]), sense
        )
        z = np.asarray(z)
        if status < 1:
            return TorqueCommand(np.zeros(24), np.zeros(nv), np.zeros((self.nc, 3)), int(status))
        a, lam = z[:nv], z[nv:]
        tau = M[jv] @ a + h[jv] - JcT_G[jv] @ lam
        f = (self.G @ lam.reshape(self.nc, 4).T).T
        return TorqueCommand(np.clip(tau, -self.tau_max, self.tau_max), a, f, int(status))
