"""Kinematics with the feet as the fixed frame: the whole-body pose a joint vector implies when
both feet stay where they are at home.

A command file and an encoder log carry only the 24 joint angles. The planned motion keeps the
feet flat at their home placement (the diff-IK QP holds them there), so the pelvis pose follows
from the leg joints: from each foot, ``T_world_pelvis = T_world_foot_home @ inv(T_pelvis_foot(q))``.
The two legs give two estimates; we take their mean (positions averaged, rotations by the
geodesic midpoint) and report their disagreement as the closure error. On a supported robot
the same construction turns the leg encoders into the pelvis excursion the motion would have
produced standing (Sec. V-F of the paper: "feet as the fixed frame").
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ambit_lab.model import Robot


class FeetFixedKinematics:
    """Pelvis and hand poses of joint vectors with the feet held at their home placement.

    Uses ``robot.pin_data`` as scratch space (see :class:`ambit_lab.model.Robot`).
    """

    def __init__(self, robot: Robot) -> None:
        self.robot = robot
        self._foot_ids = [robot.frame_id(f.body) for f in robot.cfg.feet]
        robot.forward(robot.q_home)
        self.T_world_foot_home = [robot.pin_data.oMf[i].copy() for i in self._foot_ids]
        self._hand_ids = [robot.frame_id(f) for f in robot.cfg.hand_frames]

    def __repr__(self) -> str:
        return f"FeetFixedKinematics({self.robot.name!r})"

    def _q_base_identity(self, q_joints_rad: np.ndarray) -> np.ndarray:
        q = np.zeros(self.robot.nq)
        q[6] = 1.0
        q[self.robot.index.pin_q] = q_joints_rad
        return q

    def q_full(self, q_joints_rad: np.ndarray) -> tuple[np.ndarray, float]:
        """Full configuration (31,) (pinocchio layout) of a joint vector (24,) [rad], config
        order, with the pelvis placed so that the feet sit at home; and the closure error [m]
        (distance between the pelvis positions the left and the right leg imply)."""
        robot = self.robot
        q = self._q_base_identity(q_joints_rad)
        robot.forward(q)
        est = [
            T_home * robot.pin_data.oMf[i].inverse()
            for T_home, i in zip(self.T_world_foot_home, self._foot_ids, strict=True)
        ]
        p = 0.5 * (est[0].translation + est[1].translation)
        R_l = est[0].rotation
        R = R_l @ pin.exp3(0.5 * pin.log3(R_l.T @ est[1].rotation))
        q[:3] = p
        q[3:7] = pin.Quaternion(R).coeffs()  # (x, y, z, w)
        return q, float(np.linalg.norm(est[0].translation - est[1].translation))

    def trajectory(self, q_joints_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`q_full` over a trajectory: configurations (N, 31) and closure errors (N,) [m]
        of joint vectors (N, 24) [rad]."""
        out = [self.q_full(qj) for qj in np.asarray(q_joints_rad, dtype=float)]
        return np.array([o[0] for o in out]), np.array([o[1] for o in out])

    def hand_poses(self, q_full: np.ndarray) -> np.ndarray:
        """World hand poses (N, 2, 4, 4), left then right, of configurations (N, 31)."""
        out = np.zeros((len(q_full), 2, 4, 4))
        for k, q in enumerate(q_full):
            self.robot.forward(q)
            for h, fid in enumerate(self._hand_ids):
                out[k, h] = self.robot.pin_data.oMf[fid].homogeneous
        return out
