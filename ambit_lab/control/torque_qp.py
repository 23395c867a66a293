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
    hard_feet: bool = True  # feet as equalities (else the weighted task w_foot)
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
        if not np.array_equal(self.joint_v, np.arange(6, self.nv)):
            raise ValueError("TorqueQP expects the joints in pinocchio velocity order 6..nv-1")
        self.joints = slice(6, self.nv)
        corners = robot.cfg.sole_corner_frames
        self.corners_of_foot = [
            [robot.frame_id(c) for c in corners[4 * i : 4 * i + 4]] for i in range(2)
        ]
        self.G4 = np.tile(self.G, (1, 4))  # (3, 16)
        self._K_cross = _cross_operator(self.G)  # (12, 3)
        c = self.cfg
        self._diag = np.arange(self.nz)
        self._diag_w = np.concatenate(
            [
                np.full(6, c.w_pelvis + c.w_acc_reg),
                np.full(self.nv - 6, c.w_joint + c.w_acc_reg),
                np.full(4 * self.nc, c.w_force_reg),
            ]
        )
        self._lb = np.concatenate([np.full(self.nv, -1e6), np.zeros(4 * self.nc)])
        self._ub = np.concatenate([np.full(self.nv, 1e6), np.full(4 * self.nc, c.f_max_n)])
        self._sense = np.zeros(self.nz + 30, dtype=np.int32)
        self._sense[self.nz : self.nz + 6] = 5
        self._active: np.ndarray | None = None
        self._tril = np.tril_indices(self.nv, -1)

    def __repr__(self) -> str:
        return f"TorqueQP(robot={self.robot.name!r}, mu={self.cfg.mu})"

    def reset(self, q0: np.ndarray) -> None:
        """Anchor the feet at their poses in ``q0``."""
        pin.framesForwardKinematics(self.model, self.data, q0)
        self.T_world_foot0 = [self.data.oMf[f].copy() for f in self.foot_ids]
        self._active = None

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
        M = pin.crba(model, data, q)  # upper triangle filled
        M[self._tril] = M.T[self._tril]  # data.M holds the upper triangle only
        h = pin.nonLinearEffects(model, data, q, v) + self.damping * v
        a_ff = np.zeros(nv) if a_ref is None else a_ref
        nz, jv = self.nz, self.joints

        # contact generalised forces through the pyramid edges, per foot: the corner force
        # f_c = G lambda_c acts at p_c, so J_c^T f_c = J_lin^T f_c + J_ang^T ((p_c - p_foot) x f_c)
        JcT_G = np.empty((nv, 4 * self.nc))
        foot_rows = np.zeros((12, nz))
        foot_b = np.zeros(12)
        H = np.zeros((nz, nz))
        g = np.zeros(nz)
        for i, (fid, T0) in enumerate(zip(self.foot_ids, self.T_world_foot0, strict=True)):
            J = pin.getFrameJacobian(model, data, fid, LWA)
            p_foot = data.oMf[fid].translation
            r = np.array([data.oMf[c].translation for c in self.corners_of_foot[i]]) - p_foot
            C = _cross_columns(r, self._K_cross)  # (3, 16): r_k x g_j at column 4 k + j
            cols = slice(16 * i, 16 * i + 16)
            JcT_G[:, cols] = J[:3].T @ self.G4 + J[3:].T @ C
            # foot task: stay on the initial pose (6-D, local frame)
            Jl = pin.getFrameJacobian(model, data, fid, LOCAL)
            drift = pin.getFrameAcceleration(model, data, fid, LOCAL).vector
            vel = pin.getFrameVelocity(model, data, fid, LOCAL).vector
            e_f = pin.log6(data.oMf[fid].actInv(T0)).vector
            b = cfg.kp_foot * e_f - cfg.kd_foot * vel - drift
            if cfg.hard_feet:
                foot_rows[6 * i : 6 * i + 6, :nv] = Jl
                foot_b[6 * i : 6 * i + 6] = b
            else:
                H[:nv, :nv] += cfg.w_foot * (Jl.T @ Jl)
                g[:nv] -= cfg.w_foot * (Jl.T @ b)

        # joints: PD toward the reference; pelvis: PD on the pose in the local frame
        a_j = a_ff[jv] + cfg.kp_joint * (q_ref[7:] - q[7:]) + cfg.kd_joint * (v_ref[jv] - v[jv])
        M_b = pin.XYZQUATToSE3(q[:7])
        M_rel = M_b.actInv(pin.XYZQUATToSE3(q_ref[:7]))
        e_b = pin.log6(M_rel).vector
        v_ref_b = M_rel.act(pin.Motion(v_ref[:6])).vector
        a_b = a_ff[:6] + cfg.kp_pelvis * e_b + cfg.kd_pelvis * (v_ref_b - v[:6])
        H[self._diag, self._diag] += self._diag_w
        g[:6] -= cfg.w_pelvis * a_b
        g[jv] -= cfg.w_joint * a_j

        # rows: base equations (equalities), joint torque bounds
        A = np.empty((30, nz))
        A[:, :nv] = M
        A[:, nv:] = -JcT_G
        lo = np.empty(30)
        hi = np.empty(30)
        lo[:6] = hi[:6] = -h[:6]
        lo[6:] = -self.tau_max - h[jv]
        hi[6:] = self.tau_max - h[jv]
        lb, ub = self._lb.copy(), self._ub.copy()
        # joint position limits at the acceleration level over one control period
        T = cfg.limit_horizon_s
        qj, vj = q[7:], v[jv]
        a_hi = 2.0 * (self.q_hi - qj - vj * T) / T**2
        a_lo = 2.0 * (self.q_lo - qj - vj * T) / T**2
        lb[jv] = np.minimum(a_lo, a_hi)
        ub[jv] = a_hi
        sense = self._sense.copy()
        if cfg.hard_feet:
            A = np.vstack([A, foot_rows])
            lo = np.concatenate([lo, foot_b])
            hi = np.concatenate([hi, foot_b])
            sense = np.concatenate([sense, np.full(12, 5, dtype=np.int32)])
        if self._active is not None:  # warm start from the previous active set
            sense[self._active] |= 1
        z, _, status, info = daqp.solve(
            H, g, A, np.concatenate([ub, hi]), np.concatenate([lb, lo]), sense
        )
        z = np.asarray(z)
        if status < 1:
            self._active = None
            return TorqueCommand(np.zeros(24), np.zeros(nv), np.zeros((self.nc, 3)), int(status))
        lam_dual = np.asarray(info["lam"])
        self._active = np.flatnonzero((lam_dual != 0.0) & (sense != 5) & (sense != 6))
        a, lam = z[:nv], z[nv:]
        tau = M[jv] @ a + h[jv] - JcT_G[jv] @ lam
        f = (self.G @ lam.reshape(self.nc, 4).T).T
        return TorqueCommand(np.clip(tau, -self.tau_max, self.tau_max), a, f, int(status))


def _cross_operator(G: np.ndarray) -> np.ndarray:
    """K (3 J, 3) with ``(K r)[3 j : 3 j + 3] = r x g_j`` for the J columns of G (3, J)."""
    return np.vstack([-pin.skew(g) for g in G.T])


def _cross_columns(r: np.ndarray, K: np.ndarray) -> np.ndarray:
    """Cross products ``r_k x g_j`` (3, K * J) of K points (K, 3) with the J vectors behind the
    operator ``K`` (:func:`_cross_operator`), column ``J k + j``: one small matmul
    (``np.cross`` costs ~50 us of overhead at this size)."""
    n_gen = K.shape[0] // 3
    prod = (K @ r.T).reshape(n_gen, 3, len(r))  # [j, axis, k]
    return prod.transpose(1, 2, 0).reshape(3, -1)
