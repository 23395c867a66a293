"""The MuJoCo scene of a robot, built with MjSpec from the unmodified upstream MJCF.

Edits, all in memory (the upstream file is never touched):

- the bodies listed in ``removed_bodies`` (R1 dummies) are deleted with their joints;
- the joints in ``locked_joints`` are deleted, which welds their bodies at angle 0;
- upstream actuators and sensors are replaced by one torque motor per movable joint, with
  ``ctrlrange`` and ``actuatorfrcrange`` both set to the config's torque limit;
- the free joint's armature, damping and dry friction, which the upstream default class gives
  it (a non-physical drag on the whole floating base), are zeroed;
- sites are added at the two hand frames and the eight sole corners;
- a floor, a light, a 2 ms timestep and a ``home`` keyframe (feet flat on the floor).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from ambit_lab.model.config import RobotCfg
from ambit_lab.model.exceptions import RobotConfigError

TIMESTEP_S = 0.002  # physics step [s] (500 Hz)
HOME_KEY = "home"
HOME_PENETRATION_M = 1e-5  # sole corners start this far below the floor so all 8 touch at t = 0


@dataclass(frozen=True, kw_only=True)
class SceneOptions:
    """Options of the built scene (defaults: the project's standard scene)."""

    timestep_s: float = TIMESTEP_S
    floor: bool = True
    integrator: int = int(mujoco.mjtIntegrator.mjINT_IMPLICITFAST)


def _names(elements: list) -> list[str]:
    return [e.name for e in elements]


def build_spec(
    cfg: RobotCfg, asset_dir: Path, options: SceneOptions | None = None
) -> mujoco.MjSpec:
    """Load the upstream MJCF and apply the project's edits (see the module docstring).

    The returned spec's ``home`` key holds a placeholder qpos; :func:`compile_scene` fills it.
    """
    options = options or SceneOptions()
    spec = mujoco.MjSpec.from_file(str(asset_dir / cfg.mjcf))
    spec.modelname = f"ambit_{cfg.name}"
    for name in cfg.removed_bodies:
        body = spec.body(name)
        if body is None:
            raise RobotConfigError(f"{cfg.path}: removed_bodies: no body {name!r} in {cfg.mjcf}")
        spec.delete(body)
    for name in cfg.locked_joints:
        joint = spec.joint(name)
        if joint is None:
            raise RobotConfigError(f"{cfg.path}: locked_joints: no joint {name!r} in {cfg.mjcf}")
        spec.delete(joint)
    for actuator in list(spec.actuators):
        spec.delete(actuator)
    for sensor in list(spec.sensors):
        spec.delete(sensor)

    for joint in spec.joints:  # the upstream default class also lands on the free joint
        if joint.type == mujoco.mjtJoint.mjJNT_FREE:
            joint.armature = joint.frictionloss = 0.0
            joint.damping = np.zeros(3)
    movable = [j.name for j in spec.joints if j.type != mujoco.mjtJoint.mjJNT_FREE]
    if movable != list(cfg.joint_names):
        raise RobotConfigError(
            f"{cfg.path}: the MJCF's movable joints, in tree order, are {movable}; "
            f"the config's groups list {list(cfg.joint_names)}"
        )
    for joint_cfg in cfg.joints:
        joint = spec.joint(joint_cfg.name)
        tau = joint_cfg.tau_max_nm
        joint.actfrcrange = [-tau, tau]
        joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_TRUE
        spec.add_actuator(
            name=joint_cfg.name.removesuffix("_joint"),
            target=joint_cfg.name,
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            ctrlrange=[-tau, tau],
            ctrllimited=mujoco.mjtLimited.mjLIMITED_TRUE,
        )

    for hand in cfg.hands:
        body = spec.body(hand.parent)
        if body is None:
            raise RobotConfigError(f"{cfg.path}: hands.{hand.side}.parent: no body {hand.parent!r}")
        body.add_site(
            name=hand.frame,
            pos=list(hand.offset_m),
            size=[0.012, 0, 0],
            group=4,
            rgba=[0.9, 0.2, 0.2, 1],
        )
    for foot in cfg.feet:
        body = spec.body(foot.body)
        if body is None:
            raise RobotConfigError(f"{cfg.path}: feet.{foot.side}.body: no body {foot.body!r}")
        for name, corner in zip(foot.corner_frames, foot.sole_corners_m, strict=True):
            body.add_site(
                name=name, pos=list(corner), size=[0.005, 0, 0], group=4, rgba=[0.2, 0.8, 0.2, 1]
            )

    spec.option.timestep = options.timestep_s
    spec.option.integrator = options.integrator
    if options.floor:
        spec.worldbody.add_geom(
            name="floor",
            type=mujoco.mjtGeom.mjGEOM_PLANE,
            size=[0, 0, 0.05],
            rgba=[0.25, 0.3, 0.35, 1],
        )
        spec.worldbody.add_light(
            pos=[0, 0, 3.5], dir=[0, 0, -1], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL
        )
    spec.add_key(name=HOME_KEY)
    return spec


def home_qpos(cfg: RobotCfg, model: mujoco.MjModel) -> np.ndarray:
    """The home configuration as MuJoCo qpos (nq,): pelvis upright above the origin, joints at
    their home angles, the pelvis height chosen so that every sole corner sits at most
    ``HOME_PENETRATION_M`` below the floor (the soles are flat to round-off, ~2 um)."""
    data = mujoco.MjData(model)
    qpos = model.qpos0.copy()
    qpos[:3] = 0.0
    qpos[3:7] = [1.0, 0.0, 0.0, 0.0]
    for joint_cfg in cfg.joints:
        qpos[model.jnt_qposadr[model.joint(joint_cfg.name).id]] = joint_cfg.home_rad
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    corners = [model.site(name).id for name in cfg.sole_corner_frames]
    qpos[2] = -float(np.max(data.site_xpos[corners, 2])) - HOME_PENETRATION_M
    return qpos


def compile_scene(
    cfg: RobotCfg, asset_dir: Path, options: SceneOptions | None = None
) -> tuple[mujoco.MjSpec, mujoco.MjModel]:
    """Build the spec, compile it and fill the ``home`` keyframe (spec and model agree)."""
    spec = build_spec(cfg, asset_dir, options)
    model = spec.compile()
    qpos = home_qpos(cfg, model)
    key = model.key(HOME_KEY).id
    model.key_qpos[key] = qpos
    spec.key(HOME_KEY).qpos = qpos.tolist()
    return spec, model


__all__ = ["HOME_KEY", "TIMESTEP_S", "SceneOptions", "build_spec", "compile_scene", "home_qpos"]
