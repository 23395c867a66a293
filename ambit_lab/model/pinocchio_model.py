"""The pinocchio model of a robot, built from the compiled MuJoCo model of the same robot.

Why from the compiled MJCF and not from the URDF: the controllers must plan with the robot that
MuJoCo executes. Walking ``mjModel``'s body tree gives the same kinematics (to round-off), the
same inertias (the R1's MJCF is 0.09 kg heavier than its URDF), and the same armature, damping
and dry friction, which pinocchio keeps in ``model.armature``, ``model.damping`` and
``model.friction``. Pinocchio's own MJCF parser would also do, but it does not expose the
compiled model's derived quantities (welded bodies merged, defaults resolved) as directly.

Conventions: the root is a free-flyer (``q[:7] = x, y, z, qx, qy, qz, qw``); joints, in MuJoCo
tree order, keep their MJCF names; every MuJoCo body becomes a BODY frame and every site
(hands, sole corners) an OP_FRAME of the same name.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin

from ambit_lab.model.config import RobotCfg


def _se3(quat_wxyz: np.ndarray, pos: np.ndarray) -> pin.SE3:
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, quat_wxyz)
    return pin.SE3(rot.reshape(3, 3), np.asarray(pos, dtype=float).copy())


def _hinge(axis: np.ndarray) -> pin.JointModel:
    axis = axis / np.linalg.norm(axis)
    for i, joint_type in enumerate((pin.JointModelRX, pin.JointModelRY, pin.JointModelRZ)):
        if abs(axis[i] - 1.0) < 1e-12:
            return joint_type()
    return pin.JointModelRevoluteUnaligned(axis)


def build_pinocchio_model(cfg: RobotCfg, mj_model: mujoco.MjModel) -> pin.Model:
    """Translate the compiled MuJoCo model into a pinocchio model (see the module docstring).

    Limits written into the model: position from ``jnt_range``, velocity and effort from the
    config (``v_max_radps``, ``tau_max_nm``).
    """
    model = pin.Model()
    model.name = cfg.name
    joint_of_body = np.zeros(mj_model.nbody, dtype=int)  # pinocchio joint carrying each body
    M_joint_body = [pin.SE3.Identity() for _ in range(mj_model.nbody)]  # body pose in that joint
    frame_of_body = np.zeros(mj_model.nbody, dtype=int)
    joint_params = {j.name: j for j in cfg.joints}

    for b in range(1, mj_model.nbody):
        parent = int(mj_model.body_parentid[b])
        name = mj_model.body(b).name
        M_parent_body = _se3(mj_model.body_quat[b], mj_model.body_pos[b])
        inertia = pin.Inertia(
            float(mj_model.body_mass[b]),
            mj_model.body_ipos[b].copy(),
            _se3(mj_model.body_iquat[b], np.zeros(3)).rotation
            @ np.diag(mj_model.body_inertia[b])
            @ _se3(mj_model.body_iquat[b], np.zeros(3)).rotation.T,
        )
        n_joints = int(mj_model.body_jntnum[b])
        if n_joints > 1:
            raise NotImplementedError(
                f"body {name!r} has {n_joints} joints; one at most is supported"
            )
        if n_joints == 0:  # welded: the body rides on its parent's joint
            joint_id = int(joint_of_body[parent])
            M = M_joint_body[parent] * M_parent_body
        else:
            jnt = int(mj_model.body_jntadr[b])
            jnt_type = mj_model.jnt_type[jnt]
            jnt_name = mj_model.joint(jnt).name
            if jnt_type == mujoco.mjtJoint.mjJNT_FREE:
                if parent != 0:
                    raise NotImplementedError("a free joint is supported only on a root body")
                joint_model: pin.JointModel = pin.JointModelFreeFlyer()
                placement = pin.SE3.Identity()  # a free joint's qpos is the body pose itself
                M = pin.SE3.Identity()
            elif jnt_type == mujoco.mjtJoint.mjJNT_HINGE:
                joint_model = _hinge(mj_model.jnt_axis[jnt].copy())
                M_body_joint = pin.SE3(np.eye(3), mj_model.jnt_pos[jnt].copy())
                placement = M_joint_body[parent] * M_parent_body * M_body_joint
                M = M_body_joint.inverse()
            else:
                raise NotImplementedError(f"joint {jnt_name!r}: only free and hinge joints")
            parent_joint = int(joint_of_body[parent])
            if jnt_type == mujoco.mjtJoint.mjJNT_HINGE:
                lo, hi = mj_model.jnt_range[jnt]
                p = joint_params.get(jnt_name)
                joint_id = model.addJoint(
                    parent_joint,
                    joint_model,
                    placement,
                    jnt_name,
                    np.array([p.tau_max_nm if p else np.inf]),
                    np.array([p.v_max_radps if p else np.inf]),
                    np.array([lo]),
                    np.array([hi]),
                )
                dof = model.joints[joint_id].idx_v
                mj_dof = int(mj_model.jnt_dofadr[jnt])
                model.armature[dof] = mj_model.dof_armature[mj_dof]
                model.damping[dof] = mj_model.dof_damping[mj_dof]
                model.friction[dof] = mj_model.dof_frictionloss[mj_dof]
            else:
                joint_id = model.addJoint(parent_joint, joint_model, placement, jnt_name)
        joint_of_body[b] = joint_id
        M_joint_body[b] = M
        model.appendBodyToJoint(joint_id, M.act(inertia), pin.SE3.Identity())
        parent_frame = int(frame_of_body[parent]) if parent > 0 else 0
        frame_of_body[b] = model.addFrame(
            pin.Frame(name, joint_id, parent_frame, M, pin.FrameType.BODY)
        )

    for s in range(mj_model.nsite):
        body = int(mj_model.site_bodyid[s])
        M_site = M_joint_body[body] * _se3(mj_model.site_quat[s], mj_model.site_pos[s])
        model.addFrame(
            pin.Frame(
                mj_model.site(s).name,
                int(joint_of_body[body]),
                int(frame_of_body[body]),
                M_site,
                pin.FrameType.OP_FRAME,
            )
        )
    return model


__all__ = ["build_pinocchio_model"]
