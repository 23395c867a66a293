"""Consistency checks between the MuJoCo and pinocchio sides of a robot, with their figures.

``consistency_report`` returns a flat, JSON-ready dict; ``ambit robots check`` prints it and the
tests assert on it. Every figure is computed here, on real models; nothing is hard-coded.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np
import pinocchio as pin

from ambit_lab.model.indexing import (
    a_pin_from_qacc,
    qfrc_from_tau_pin,
    v_pin_from_qvel,
)
from ambit_lab.model.robot import Robot
from ambit_lab.model.support import signed_margin

FK_TOL_M = 1e-6


def random_qpos(robot: Robot, rng: np.random.Generator, *, margin_rad: float = 0.0) -> np.ndarray:
    """A MuJoCo qpos (31,) with joints uniform within their limits and a random pelvis pose."""
    model = robot.mj_model
    qpos = model.qpos0.copy()
    qpos[:3] = rng.uniform(-1.0, 1.0, 3)
    quat = rng.normal(size=4)
    qpos[3:7] = quat / np.linalg.norm(quat)
    lo, hi = robot.joint_limits()
    qpos[robot.index.mj_qpos] = rng.uniform(lo + margin_rad, hi - margin_rad)
    return qpos


def fk_error(robot: Robot, n_samples: int, rng: np.random.Generator) -> tuple[float, float]:
    """Largest position [m] and rotation-matrix entry error between MuJoCo sites and pinocchio
    frames (hands and sole corners) over random configurations."""
    model = robot.mj_model
    data = mujoco.MjData(model)
    frames = list(robot.cfg.hand_frames + robot.cfg.sole_corner_frames)
    sites = [model.site(f).id for f in frames]
    fids = [robot.frame_id(f) for f in frames]
    pos_err = rot_err = 0.0
    for _ in range(n_samples):
        qpos = random_qpos(robot, rng)
        data.qpos[:] = qpos
        mujoco.mj_kinematics(model, data)
        robot.forward(robot.q_from_qpos(qpos))
        for site, fid in zip(sites, fids, strict=True):
            oMf = robot.pin_data.oMf[fid]
            pos_err = max(pos_err, float(np.abs(oMf.translation - data.site_xpos[site]).max()))
            rot_err = max(
                rot_err, float(np.abs(oMf.rotation - data.site_xmat[site].reshape(3, 3)).max())
            )
    return pos_err, rot_err


def rnea_vs_mj_inverse(robot: Robot, n_samples: int, rng: np.random.Generator) -> dict[str, float]:
    """Inverse dynamics agreement with no contacts: pinocchio ``rnea + damping*v`` (rnea itself
    adds ``armature*a``)
    against MuJoCo's ``mj_inverse`` with constraints (joint limits, dry friction) disabled.

    Dry friction (``frictionloss``) is a constraint in MuJoCo, not a force law, so it has no
    counterpart in an inverse-dynamics call; its size is reported separately.
    """
    model = robot.mj_model
    data = mujoco.MjData(model)
    saved = model.opt.disableflags
    model.opt.disableflags = saved | int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
    max_rel = max_abs = 0.0
    try:
        for _ in range(n_samples):
            qpos = random_qpos(robot, rng)
            qvel = rng.normal(0.0, 1.0, model.nv)
            qacc = rng.normal(0.0, 5.0, model.nv)
            data.qpos[:], data.qvel[:], data.qacc[:] = qpos, qvel, qacc
            mujoco.mj_inverse(model, data)
            q = robot.q_from_qpos(qpos)
            v = v_pin_from_qvel(robot.index, qpos, qvel)
            a = a_pin_from_qacc(robot.index, qpos, qvel, qacc)
            tau = pin.rnea(robot.pin_model, robot.pin_data, q, v, a)
            tau = tau + robot.pin_model.damping * v  # pinocchio 3's rnea adds armature * a itself
            tau_mj = qfrc_from_tau_pin(robot.index, q, tau)
            diff = float(np.abs(tau_mj - data.qfrc_inverse).max())
            max_abs = max(max_abs, diff)
            max_rel = max(max_rel, diff / float(np.abs(data.qfrc_inverse).max()))
    finally:
        model.opt.disableflags = saved
    return {"rel": max_rel, "abs_nm": max_abs}


def arm_jacobian_ranks(robot: Robot, n_samples: int, rng: np.random.Generator) -> dict[str, Any]:
    """Rank of each single 5-DoF hand Jacobian (6 x 5), and the smallest singular value of the
    12 x 12 system of both hands against waist + both arms, over random configurations."""
    arm_v = {
        "left_hand": robot.index.group_v("left_arm"),
        "right_hand": robot.index.group_v("right_arm"),
    }
    both_v = robot.index.group_v("waist", "left_arm", "right_arm")
    ranks: list[int] = []
    min_sv_arm: list[float] = []
    min_sv_12: list[float] = []
    for _ in range(n_samples):
        q = robot.q_from_qpos(random_qpos(robot, rng))
        pin.computeJointJacobians(robot.pin_model, robot.pin_data, q)
        pin.updateFramePlacements(robot.pin_model, robot.pin_data)
        jac = {
            f: pin.getFrameJacobian(robot.pin_model, robot.pin_data, robot.frame_id(f), pin.LOCAL)
            for f in arm_v
        }
        for frame, cols in arm_v.items():
            sv = np.linalg.svd(jac[frame][:, cols], compute_uv=False)
            ranks.append(int(np.sum(sv > 1e-9 * sv[0])))
            min_sv_arm.append(float(sv[-1]))
        J12 = np.vstack([jac["left_hand"][:, both_v], jac["right_hand"][:, both_v]])
        min_sv_12.append(float(np.linalg.svd(J12, compute_uv=False)[-1]))
    return {
        "rank_min": int(min(ranks)),
        "rank_max": int(max(ranks)),
        "arm_5th_sv_min": float(min(min_sv_arm)),
        "arms_waist_min_sv_median": float(np.median(min_sv_12)),
        "arms_waist_min_sv_p05": float(np.percentile(min_sv_12, 5)),
        "arms_waist_rank_full_frac": float(np.mean(np.array(min_sv_12) > 1e-9)),
    }


def arms_waist_min_sv(robot: Robot, q: np.ndarray) -> float:
    """Smallest singular value of the 12 x 12 hands-vs-(waist + arms) Jacobian at ``q``."""
    cols = robot.index.group_v("waist", "left_arm", "right_arm")
    pin.computeJointJacobians(robot.pin_model, robot.pin_data, q)
    pin.updateFramePlacements(robot.pin_model, robot.pin_data)
    J = np.vstack(
        [
            pin.getFrameJacobian(robot.pin_model, robot.pin_data, robot.frame_id(f), pin.LOCAL)[
                :, cols
            ]
            for f in robot.cfg.hand_frames
        ]
    )
    return float(np.linalg.svd(J, compute_uv=False)[-1])


def pelvis_nullspace_dims(robot: Robot, n_samples: int, rng: np.random.Generator) -> list[int]:
    """With both feet fixed (12 rows) and both hands fixed (12 rows) on the 30 velocities, the
    dimension of the pelvis-twist image of the null space at random configurations. Six means
    every pelvis twist can be realised by legs and arms without moving the feet or the hands
    (the space of recruitment strategies). Mirror-symmetric postures of the R1 (its home among
    them) make the arms + waist system exactly singular and drop this to 5: see
    ``arms_waist_min_sv_home``."""
    feet = [f.body for f in robot.cfg.feet]
    frames = feet + list(robot.cfg.hand_frames)
    dims = []
    for _ in range(n_samples):
        q = robot.q_from_qpos(random_qpos(robot, rng))
        pin.computeJointJacobians(robot.pin_model, robot.pin_data, q)
        pin.updateFramePlacements(robot.pin_model, robot.pin_data)
        J = np.vstack(
            [
                pin.getFrameJacobian(robot.pin_model, robot.pin_data, robot.frame_id(f), pin.LOCAL)
                for f in frames
            ]
        )
        _, sv, vt = np.linalg.svd(J)
        rank = int(np.sum(sv > 1e-9 * sv[0]))
        null = vt[rank:].T  # (30, 30 - rank)
        dims.append(int(np.linalg.matrix_rank(null[:6], tol=1e-9)))
    return dims


def home_report(robot: Robot) -> dict[str, float]:
    """Figures of the home posture: pelvis height, sole flatness, CoM margin, hand positions."""
    q = robot.q_home
    corners = robot.sole_corners_world(q)
    com = robot.p_world_com(q)
    hull = robot.support_polygon(q)
    T_pelvis = robot.T_world_frame(q, robot.mj_model.body(1).name)
    hands = robot.p_world_frames(q, robot.cfg.hand_frames)
    return {
        "pelvis_height_home_m": float(T_pelvis[2, 3]),
        "sole_height_spread_home_m": float(np.ptp(corners[:, 2])),
        "com_margin_home_m": signed_margin(com[:2], hull),
        "hand_forward_of_pelvis_home_m": float(np.min(hands[:, 0]) - T_pelvis[0, 3]),
    }


def consistency_report(
    robot: Robot,
    *,
    n_fk: int = 200,
    n_rnea: int = 200,
    n_jac: int = 2000,
    n_null: int = 200,
    seed: int = 0,
) -> dict[str, Any]:
    """All consistency figures of a robot (see ``ambit robots check``)."""
    rng = np.random.default_rng(seed)
    model = robot.mj_model
    movable = [
        model.joint(j).name
        for j in range(model.njnt)
        if model.jnt_type[j] != mujoco.mjtJoint.mjJNT_FREE
    ]
    pin_names = [robot.pin_model.names[j] for j in range(2, robot.pin_model.njoints)]
    fk_pos, fk_rot = fk_error(robot, n_fk, rng)
    rnea = rnea_vs_mj_inverse(robot, n_rnea, rng)
    jac = arm_jacobian_ranks(robot, n_jac, rng)
    null = pelvis_nullspace_dims(robot, n_null, rng)
    urdf_model = pin.buildModelFromUrdf(
        str(robot.asset_dir / robot.cfg.urdf), pin.JointModelFreeFlyer()
    )
    report: dict[str, Any] = {
        "robot": robot.name,
        "seed": seed,
        "n_joints": len(robot.cfg.joint_names),
        "joint_names_match": movable == pin_names == list(robot.cfg.joint_names),
        "n_joints_mujoco": len(movable),
        "n_joints_pinocchio": len(pin_names),
        "fk_samples": n_fk,
        "fk_max_err_m": fk_pos,
        "fk_max_rot_err": fk_rot,
        "mass_mjcf_kg": float(np.sum(model.body_mass)),
        "mass_pin_kg": robot.mass_kg,
        "mass_urdf_kg": float(sum(i.mass for i in urdf_model.inertias)),
        "inertia_source": "mjcf (the controllers plan with the inertias MuJoCo executes)",
        "rnea_samples": n_rnea,
        "rnea_vs_mj_inverse_max_rel_err": rnea["rel"],
        "rnea_vs_mj_inverse_max_abs_err_nm": rnea["abs_nm"],
        "rnea_gap_note": "pinocchio rnea (armature included) + damping*v vs mj_inverse with "
        "constraints off; "
        "the remaining gap is round-off. Dry friction (frictionloss, max "
        f"{float(np.max(robot.pin_model.friction)):.2f} N m) is a MuJoCo constraint, not in rnea.",
        "jacobian_samples": n_jac,
        "arm_jacobian_rank": jac["rank_min"] if jac["rank_min"] == jac["rank_max"] else -1,
        "arm_jacobian_rank_min": jac["rank_min"],
        "arm_jacobian_rank_max": jac["rank_max"],
        "arm_jacobian_5th_sv_min": jac["arm_5th_sv_min"],
        "arms_waist_min_sv_median": jac["arms_waist_min_sv_median"],
        "arms_waist_min_sv_p05": jac["arms_waist_min_sv_p05"],
        "arms_waist_full_rank_frac": jac["arms_waist_rank_full_frac"],
        "pelvis_nullspace_dim": int(min(null)) if min(null) == max(null) else -1,
        "pelvis_nullspace_dims_seen": sorted(set(null)),
        "arms_waist_min_sv_home": arms_waist_min_sv(robot, robot.q_home),
        **home_report(robot),
    }
    report["ok"] = bool(
        report["n_joints"] == 24
        and report["joint_names_match"]
        and fk_pos < FK_TOL_M
        and report["arm_jacobian_rank"] == 5
        and report["pelvis_nullspace_dim"] == 6
        and rnea["rel"] < 1e-6
        and abs(report["mass_mjcf_kg"] - report["mass_pin_kg"]) < 1e-9
    )
    return report
