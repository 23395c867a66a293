"""Joint torques of a planned motion: inverse dynamics with the floating base, the base wrench
distributed over the sole corners.

The motion is the file's joint trajectory with the pelvis placed by the feet (see
:mod:`ambit_lab.hardware.feet_frame`); velocities and accelerations are finite differences on
the configuration manifold (``pinocchio.difference``). ``pinocchio.rnea`` gives the generalised
force ``tau = M a + h`` (30,); its first six entries are the wrench the ground must supply.

Contact wrench distribution: the eight sole corners (four per foot) each take a world-frame
force ``f_i`` (3,), unilateral (``f_z >= 0``) inside a friction pyramid (``|f_x|, |f_y| <= mu
f_z``). Among the forces that reproduce the base wrench (``sum_i J_i,base^T f_i = tau_base``)
we take the least-norm one (``min sum |f_i|^2``): the most even spread of the load over the
corners. It is solved as one QP (DAQP) with the wrench equation as a stiff penalty, so the QP is
always feasible and its residual says whether unilateral contacts can carry the motion at all
(a CoM or ZMP outside the feet leaves a residual). The joint torques are then
``tau_joints = tau - sum_i J_i^T f_i`` at the joint entries.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from qpsolvers import solve_qp

from ambit_lab.model import Robot

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@dataclass(frozen=True, kw_only=True)
class ContactCfg:
    """Contact model of the distribution QP.

    Attributes:
        mu: friction coefficient of the pyramid [-].
        wrench_weight: penalty weight on the base-wrench residual [1/N^2], against a unit
            weight on the corner forces.
    """

    mu: float = 0.7
    wrench_weight: float = 1e6


@dataclass(frozen=True, kw_only=True, eq=False)
class PlannedTorques:
    """Inverse dynamics of a planned motion.

    Attributes:
        t_s: times (N,) [s].
        tau_joints_nm: joint torques (N, 24) [N m], config order.
        f_corner_world_n: sole-corner forces (N, 8, 3) [N], world frame, left foot first.
        wrench_residual: norm of the base wrench the contacts cannot supply (N,) [N, N m].
    """

    t_s: np.ndarray
    tau_joints_nm: np.ndarray
    f_corner_world_n: np.ndarray
    wrench_residual: np.ndarray


def _manifold_derivatives(
    robot: Robot, q: np.ndarray, dt_s: float
) -> tuple[np.ndarray, np.ndarray]:
    """Velocities and accelerations (N, nv) by central differences of configurations (N, nq)."""
    n = len(q)
    d = np.array(
        [pin.difference(robot.pin_model, q[k], q[k + 1]) / dt_s for k in range(n - 1)]
    )  # (N-1, nv): velocity over each interval
    v = np.zeros((n, robot.nv))
    a = np.zeros((n, robot.nv))
    if n >= 2:
        v[0], v[-1] = d[0], d[-1]
        v[1:-1] = 0.5 * (d[:-1] + d[1:])
        a[1:-1] = (d[1:] - d[:-1]) / dt_s
    return v, a


def planned_joint_torques(
    robot: Robot, t_s: np.ndarray, q_full: np.ndarray, cfg: ContactCfg | None = None
) -> PlannedTorques:
    """Joint torques (and contact forces) that realise a planned motion standing on both feet.

    Args:
        robot: the robot.
        t_s: uniform times (N,) [s].
        q_full: configurations (N, 31), pinocchio layout, feet at their home placement.
        cfg: the contact model.
    """
    cfg = cfg or ContactCfg()
    model, data = robot.pin_model, robot.pin_data
    dt_s = float(t_s[1] - t_s[0])
    v, a = _manifold_derivatives(robot, q_full, dt_s)
    corners = [robot.frame_id(f) for f in robot.cfg.sole_corner_frames]
    n_c = len(corners)
    mu = cfg.mu
    G = np.zeros((5 * n_c, 3 * n_c))  # friction pyramid and unilateral normal force
    for i in range(n_c):
        G[5 * i : 5 * i + 5, 3 * i : 3 * i + 3] = np.array(
            [[0, 0, -1], [1, 0, -mu], [-1, 0, -mu], [0, 1, -mu], [0, -1, -mu]], dtype=float
        )
    h = np.zeros(5 * n_c)
    n = len(t_s)
    tau_j = np.zeros((n, len(robot.index.pin_v)))
    forces = np.zeros((n, n_c, 3))
    residual = np.zeros(n)
    for k in range(n):
        tau = pin.rnea(model, data, q_full[k], v[k], a[k]).copy()
        pin.computeJointJacobians(model, data, q_full[k])
        pin.updateFramePlacements(model, data)
        Jc = np.vstack([pin.getFrameJacobian(model, data, c, LWA)[:3] for c in corners])
        A = Jc[:, :6].T  # (6, 3 n_c): base rows
        P = cfg.wrench_weight * A.T @ A + np.eye(3 * n_c)
        c = -cfg.wrench_weight * A.T @ tau[:6]
        f = solve_qp(P, c, G, h, solver="daqp")
        if f is None:  # cannot happen for this always-feasible QP; keep the wrench unsupplied
            f = np.zeros(3 * n_c)
        residual[k] = float(np.linalg.norm(A @ f - tau[:6]))
        tau_j[k] = (tau - Jc.T @ f)[robot.index.pin_v]
        forces[k] = f.reshape(n_c, 3)
    return PlannedTorques(
        t_s=np.asarray(t_s, dtype=float),
        tau_joints_nm=tau_j,
        f_corner_world_n=forces,
        wrench_residual=residual,
    )
