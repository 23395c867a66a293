"""Index maps and state conversions between MuJoCo and pinocchio.

Layouts (both sides hold the same 24 movable joints in the config's order):

- MuJoCo ``qpos`` (31,): pelvis position (world) [m], quaternion (w, x, y, z), joints [rad].
- MuJoCo ``qvel`` (30,): pelvis linear velocity in the WORLD frame, angular velocity in the
  BODY frame, joint rates.
- pinocchio ``q`` (31,): pelvis position, quaternion (x, y, z, w), joints.
- pinocchio ``v`` (30,): pelvis linear and angular velocity both in the BODY frame, joint rates.

Generalised forces are dual to the velocities: the first three MuJoCo entries are a world-frame
force, the first three pinocchio entries a body-frame force; the torques (3:6) agree.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import pinocchio as pin

from ambit_lab.model.config import GROUP_SIZES, RobotCfg

N_BASE_Q = 7
N_BASE_V = 6


@dataclass(frozen=True)
class IndexMap:
    """Where each of the 24 movable joints sits on each side (arrays of shape (24,))."""

    joint_names: tuple[str, ...]
    groups: dict[str, tuple[int, ...]]  # group -> positions in joint_names
    mj_qpos: np.ndarray
    mj_dof: np.ndarray
    mj_actuator: np.ndarray
    pin_q: np.ndarray
    pin_v: np.ndarray

    def group_v(self, *groups: str) -> np.ndarray:
        """pinocchio velocity indices of the joints of the given groups, in order."""
        return np.concatenate([self.pin_v[list(self.groups[g])] for g in groups])

    def group_q(self, *groups: str) -> np.ndarray:
        """pinocchio configuration indices of the joints of the given groups, in order."""
        return np.concatenate([self.pin_q[list(self.groups[g])] for g in groups])

    @property
    def waist_q(self) -> np.ndarray:
        """Configuration indices (2,) of the waist joints in q."""
        return self.group_q("waist")

    @property
    def arms_q(self) -> np.ndarray:
        """Configuration indices (10,) of the arm joints in q, left arm first."""
        return self.group_q("left_arm", "right_arm")


def build_index_map(cfg: RobotCfg, mj_model: mujoco.MjModel, pin_model: pin.Model) -> IndexMap:
    """Look every config joint up by name on both sides."""
    names = cfg.joint_names
    mj_joint = [mj_model.joint(n).id for n in names]
    mj_act = {mj_model.actuator(a).trnid[0]: a for a in range(mj_model.nu)}
    pin_joint = [pin_model.getJointId(n) for n in names]
    groups: dict[str, tuple[int, ...]] = {}
    start = 0
    for group, size in GROUP_SIZES.items():
        groups[group] = tuple(range(start, start + size))
        start += size
    return IndexMap(
        joint_names=names,
        groups=groups,
        mj_qpos=np.array([mj_model.jnt_qposadr[j] for j in mj_joint]),
        mj_dof=np.array([mj_model.jnt_dofadr[j] for j in mj_joint]),
        mj_actuator=np.array([mj_act[j] for j in mj_joint]),
        pin_q=np.array([pin_model.joints[j].idx_q for j in pin_joint]),
        pin_v=np.array([pin_model.joints[j].idx_v for j in pin_joint]),
    )


def _rot_wxyz(quat_wxyz: np.ndarray) -> np.ndarray:
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, np.asarray(quat_wxyz, dtype=float))
    return rot.reshape(3, 3)


def q_pin_from_qpos(index: IndexMap, qpos: np.ndarray) -> np.ndarray:
    """MuJoCo qpos (31,) -> pinocchio q (31,)."""
    q = np.zeros(N_BASE_Q + len(index.joint_names))
    q[:3] = qpos[:3]
    q[3:7] = qpos[[4, 5, 6, 3]]
    q[index.pin_q] = qpos[index.mj_qpos]
    return q


def qpos_from_q_pin(index: IndexMap, q: np.ndarray) -> np.ndarray:
    """pinocchio q (31,) -> MuJoCo qpos (31,)."""
    qpos = np.zeros(N_BASE_Q + len(index.joint_names))
    qpos[:3] = q[:3]
    qpos[3:7] = q[[6, 3, 4, 5]]
    qpos[index.mj_qpos] = q[index.pin_q]
    return qpos


def v_pin_from_qvel(index: IndexMap, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
    """MuJoCo qvel (30,) -> pinocchio v (30,): the linear part rotated into the body frame."""
    v = np.zeros(N_BASE_V + len(index.joint_names))
    v[:3] = _rot_wxyz(qpos[3:7]).T @ qvel[:3]
    v[3:6] = qvel[3:6]
    v[index.pin_v] = qvel[index.mj_dof]
    return v


def qvel_from_v_pin(index: IndexMap, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """pinocchio v (30,) -> MuJoCo qvel (30,)."""
    qvel = np.zeros(N_BASE_V + len(index.joint_names))
    qvel[:3] = pin.Quaternion(q[3:7]).toRotationMatrix() @ v[:3]
    qvel[3:6] = v[3:6]
    qvel[index.mj_dof] = v[index.pin_v]
    return qvel


def a_pin_from_qacc(
    index: IndexMap, qpos: np.ndarray, qvel: np.ndarray, qacc: np.ndarray
) -> np.ndarray:
    """MuJoCo qacc (30,) -> pinocchio a (30,).

    pinocchio's base acceleration is the time derivative of the body-frame velocity:
    ``d/dt (R^T v_w) = R^T a_w - omega_b x v_b``.
    """
    rot = _rot_wxyz(qpos[3:7])
    v_b = rot.T @ qvel[:3]
    a = np.zeros(N_BASE_V + len(index.joint_names))
    a[:3] = rot.T @ qacc[:3] - np.cross(qvel[3:6], v_b)
    a[3:6] = qacc[3:6]
    a[index.pin_v] = qacc[index.mj_dof]
    return a


def qfrc_from_tau_pin(index: IndexMap, q: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """pinocchio generalised force (30,) -> MuJoCo generalised force (30,)."""
    qfrc = np.zeros(N_BASE_V + len(index.joint_names))
    qfrc[:3] = pin.Quaternion(q[3:7]).toRotationMatrix() @ tau[:3]
    qfrc[3:6] = tau[3:6]
    qfrc[index.mj_dof] = tau[index.pin_v]
    return qfrc
