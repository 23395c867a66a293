"""The selector's analytic cost of body plans (paper Sec. IV-C), vectorised over K plans.

``C(z) = w_e C_EE + w_m C_motion + w_b C_balance + w_c C_constraint`` on deviation windows
z_dev (K, N, 8) sampled every 50 ms over the remaining window [t0, T]. Every term is a cheap
proxy computed in strategy space (a few ms for K = 17 plans of 80 samples); a kinematic
arms-only pass per sample would cost about 19 ms each (measured: 100 steps of the kinematic
Simulation), i.e. 300 ms for K = 16, six times the 50 ms planning budget, so the exact pass is
kept for verification of the leading candidates (:mod:`ambit_lab.planner.verify`).

- ``C_EE`` [m]: time-mean, over the window's samples and both hands, of the *reach shortfall*
  ``max(0, |p_target - p_shoulder| - reach_frac * reach)``: how far each commanded hand
  position lies beyond what its arm can reach from where the plan puts its shoulder. The
  shoulder follows the plan exactly (pelvis pose, then the two waist joints, vectorised
  forward kinematics of that chain); ``reach`` is the arm's largest shoulder-to-hand distance
  over 4000 random arm configurations within the joint limits (computed once per robot).
  It is blind to orientation and to errors inside the reach; verification catches those.
- ``C_motion`` [-]: time-mean of ``(|v_pelvis| / v_scale)^2 + (|omega_pelvis| / w_scale)^2
  + (|waist rate| / waist_scale)^2`` by finite differences of the 50 ms samples (scales: the
  QP's pelvis speed cap 0.15 m/s, 0.5 rad/s, 1 rad/s).
- ``C_balance`` [m]: time-mean of the shortfall ``max(0, 0.04 - margin)`` of the CoM
  projection's margin to the support polygon (the feet at home), with the CoM from a linear
  model of the body coordinates: ``com_xy = com_home_xy + J z``, J (2, 8) by central finite
  differences of the exact CoM (legs solved for fixed feet, arms at home) at home.
- ``C_constraint``: the summed soft penalty of the constraint set (:meth:`ConstraintSet.
  violations`, [m] or [rad]); zero for every plan that passed the hard strategy-space filter,
  so it ranks only where constraints are given as soft (``Selector`` ``soft_constraints``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from ambit_lab.model import Robot
from ambit_lab.model.support import halfplanes
from ambit_lab.tasks.so3 import exp_so3

N_COORDS = 8


@dataclass(frozen=True, kw_only=True)
class CostCfg:
    """Weights and scales of the cost (project choices; the paper gives none)."""

    w_ee: float = 20.0  # [1/m]: 1 cm of time-mean reach shortfall costs 0.2
    w_motion: float = 0.2  # [-]: a steady 0.15 m/s pelvis costs 0.2
    w_balance: float = 20.0  # [1/m]
    w_constraint: float = 20.0  # [1/m] or [1/rad]
    reach_frac: float = 0.95  # share of the arm's full reach counted as reachable [-]
    v_scale_mps: float = 0.15  # pelvis linear speed scale [m/s]
    w_scale_radps: float = 0.5  # pelvis angular speed scale [rad/s]
    waist_scale_radps: float = 1.0  # waist rate scale [rad/s]
    com_margin_m: float = 0.04  # CoM margin below which C_balance counts [m]
    fd_step: float = 0.01  # finite-difference step of the CoM model [m], [rad]


class CostTerms(NamedTuple):
    """The cost terms (K,) of K plans and their weighted sum ``total`` (K,)."""

    ee: np.ndarray
    motion: np.ndarray
    balance: np.ndarray
    constraint: np.ndarray
    total: np.ndarray


def _axis(robot: Robot, j: int) -> np.ndarray:
    name = robot.pin_model.joints[j].shortname()
    axes = {"JointModelRX": 0, "JointModelRY": 1, "JointModelRZ": 2}
    if name not in axes:
        raise ValueError(f"cost: waist joint {robot.pin_model.names[j]} is {name}, not RX/RY/RZ")
    return np.eye(3)[axes[name]]


def _rot(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rotations (..., 3, 3) about one unit axis by angles (...) [rad] (Rodrigues)."""
    K = pin.skew(axis)
    a = np.asarray(angle)[..., None, None]
    return np.eye(3) + np.sin(a) * K + (1.0 - np.cos(a)) * (K @ K)


def solve_legs(robot: Robot, q: np.ndarray, T_world_foot0: list[pin.SE3], iters: int = 8) -> None:
    """Newton steps on each leg's joints (in place) until both feet sit on their poses."""
    model, data = robot.pin_model, robot.pin_model.createData()
    idx = robot.index
    feet = [robot.frame_id(f.body) for f in robot.cfg.feet]
    legs = [idx.group_v("left_leg"), idx.group_v("right_leg")]
    for _ in range(iters):
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        for leg, fid, T0 in zip(legs, feet, T_world_foot0, strict=True):
            e = pin.log6(data.oMf[fid].actInv(T0)).vector
            J = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL)[:, leg]
            q[leg + 1] += np.linalg.solve(J, e)


def body_configuration(robot: Robot, z_dev: np.ndarray) -> np.ndarray:
    """The configuration (nq,) with the body at deviation z_dev (8,) from home, the feet where
    they are at home (legs solved) and the arms at home."""
    q0 = robot.q_home
    data = robot.pin_model.createData()
    pin.framesForwardKinematics(robot.pin_model, data, q0)
    feet0 = [data.oMf[robot.frame_id(f.body)].copy() for f in robot.cfg.feet]
    q = q0.copy()
    R_home = pin.Quaternion(q0[3:7]).toRotationMatrix()
    q[:3] = q0[:3] + z_dev[:3]
    q[3:7] = pin.Quaternion(pin.exp3(z_dev[3:6]) @ R_home).coeffs()
    q[robot.index.waist_q] = q0[robot.index.waist_q] + z_dev[6:8]
    solve_legs(robot, q, feet0)
    return q


def arm_reach_m(robot: Robot, n: int = 4000, seed: int = 0) -> np.ndarray:
    """Largest shoulder-to-hand distance (2,) [m] of each arm over ``n`` random arm
    configurations within the joint limits (the shoulder: the arm's first joint)."""
    model, data = robot.pin_model, robot.pin_model.createData()
    rng = np.random.default_rng(seed)
    out = np.zeros(2)
    for h, group in enumerate(("left_arm", "right_arm")):
        qi = robot.index.group_v(group) + 1
        root = model.idx_vs.tolist().index(int(qi[0] - 1))
        hid = robot.frame_id(robot.cfg.hand_frames[h])
        lo, hi = model.lowerPositionLimit[qi], model.upperPositionLimit[qi]
        q = robot.q_home.copy()
        for _ in range(n):
            q[qi] = rng.uniform(lo, hi)
            pin.framesForwardKinematics(model, data, q)
            d = data.oMf[hid].translation - data.oMi[root].translation
            out[h] = max(out[h], float(np.linalg.norm(d)))
    return out


class CostModel:
    """The cost of body plans of one robot; the robot-dependent parts are computed once."""

    def __init__(self, robot: Robot, cfg: CostCfg | None = None) -> None:
        self.robot = robot
        self.cfg = cfg or CostCfg()
        model = robot.pin_model
        q0 = robot.q_home
        self.p_home = q0[:3].copy()
        self.R_home = pin.Quaternion(q0[3:7]).toRotationMatrix()
        # the waist chain: pelvis -> waist joint 1 -> waist joint 2 -> shoulders
        waist_v = robot.index.group_v("waist")
        self._waist_j = [model.idx_vs.tolist().index(int(v)) for v in waist_v]
        self._M = [model.jointPlacements[j] for j in self._waist_j]
        self._axes = [_axis(robot, j) for j in self._waist_j]
        self._shoulder = np.zeros((2, 3))  # arm root joints in the last waist joint's frame
        for h, group in enumerate(("left_arm", "right_arm")):
            root = model.idx_vs.tolist().index(int(robot.index.group_v(group)[0]))
            if model.parents[root] != self._waist_j[-1]:
                raise ValueError(f"cost: the {group} does not hang off the last waist joint")
            self._shoulder[h] = model.jointPlacements[root].translation
        self.reach_m = arm_reach_m(robot)
        # the linear CoM model
        fd = self.cfg.fd_step
        data = model.createData()
        self.com_home_xy = pin.centerOfMass(model, data, q0)[:2].copy()
        self.J_com = np.zeros((2, N_COORDS))
        for i in range(N_COORDS):
            dz = np.zeros(N_COORDS)
            dz[i] = fd
            cp = pin.centerOfMass(model, data, body_configuration(robot, dz))[:2]
            cm = pin.centerOfMass(model, data, body_configuration(robot, -dz))[:2]
            self.J_com[:, i] = (cp - cm) / (2.0 * fd)
        self.A_hull, self.b_hull = halfplanes(robot.support_polygon(q0))

    def __repr__(self) -> str:
        return f"CostModel(robot={self.robot.name!r}, reach_m={np.round(self.reach_m, 3).tolist()})"

    def shoulders_world(self, z_dev: np.ndarray) -> np.ndarray:
        """Shoulder positions (K, N, 2, 3) [m] of plans z_dev (K, N, 8)."""
        z = np.asarray(z_dev, dtype=float)
        R = exp_so3(z[..., 3:6]) @ self.R_home  # (K, N, 3, 3)
        p = self.p_home + z[..., :3]
        waist = z[..., 6:8] + self.robot.q_home[self.robot.index.waist_q]
        for i, (M, axis) in enumerate(zip(self._M, self._axes, strict=True)):
            p = p + R @ M.translation
            R = R @ M.rotation @ _rot(axis, waist[..., i])
        return p[..., None, :] + np.einsum("knij,hj->knhi", R, self._shoulder)

    def com_xy(self, z_dev: np.ndarray) -> np.ndarray:
        """CoM projections (K, N, 2) [m] of the linear model."""
        return self.com_home_xy + np.asarray(z_dev) @ self.J_com.T

    def terms(
        self,
        z_dev: np.ndarray,
        dt_s: float,
        p_world_target: np.ndarray,
        violation: np.ndarray | None = None,
    ) -> CostTerms:
        """The cost terms of K plans.

        Args:
            z_dev: deviation windows (K, N, 8), sampled every ``dt_s`` [s] over one window.
            dt_s: sample period [s].
            p_world_target: commanded hand positions (N, 2, 3) [m] at the same times.
            violation: soft constraint penalties (K,) (default zeros).
        """
        c = self.cfg
        z = np.asarray(z_dev, dtype=float)
        K = len(z)
        d = np.linalg.norm(p_world_target[None] - self.shoulders_world(z), axis=-1)  # (K, N, 2)
        ee = np.maximum(d - c.reach_frac * self.reach_m, 0.0).mean(axis=(1, 2))
        rate = np.diff(z, axis=1) / dt_s  # (K, N-1, 8)
        motion = (
            (np.linalg.norm(rate[..., :3], axis=-1) / c.v_scale_mps) ** 2
            + (np.linalg.norm(rate[..., 3:6], axis=-1) / c.w_scale_radps) ** 2
            + (np.linalg.norm(rate[..., 6:8], axis=-1) / c.waist_scale_radps) ** 2
        ).mean(axis=1)
        com = self.com_xy(z)  # (K, N, 2)
        margin = (self.b_hull - com @ self.A_hull.T).min(axis=-1)  # (K, N)
        balance = np.maximum(c.com_margin_m - margin, 0.0).mean(axis=1)
        viol = np.zeros(K) if violation is None else np.asarray(violation, dtype=float)
        total = c.w_ee * ee + c.w_motion * motion + c.w_balance * balance + c.w_constraint * viol
        return CostTerms(ee, motion, balance, viol, total)


__all__ = ["CostCfg", "CostModel", "CostTerms", "arm_reach_m", "body_configuration", "solve_legs"]
