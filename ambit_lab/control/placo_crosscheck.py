"""An independent cross-check of the kinematic layer with placo's KinematicsSolver.

placo builds its own model from the upstream URDF (not from the project's MJCF-derived
pinocchio model) and solves its own QP (full pose correction per step under velocity and joint
limits, no feedback gain, no pelvis speed cap). Two runs per task:

- ``frozen``: pelvis, waist and legs masked, the arms track the hands: the frozen-body
  counterfactual that defines t_sat, computed independently of ``frozen_body_t_sat_s``;
- ``free``: the floating base and the waist free, both feet held by hard frame tasks, the CoM
  kept inside the support polygon shrunk by 3 cm, the hands soft: whole-body tracking without
  the paper's recruitment limits (an upper bound on what B1 can track).

Hand targets are the task's, anchored at the project's home hand poses; the palm frame is the
wrist-roll link plus the config's offset, applied to placo's link frame.
"""

from __future__ import annotations

import atexit
import functools
import math
import os
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
import pinocchio as pin
import placo

from ambit_lab.control.hands import hand_references
from ambit_lab.control.tolerance import STRICT, Tolerance
from ambit_lab.model import Robot
from ambit_lab.tasks import Task

PlacoMode = Literal["frozen", "free"]


@dataclass(frozen=True, kw_only=True)
class PlacoCfg:
    """Weights of placo's hand tasks (the diff-IK QP's) and the CoM polygon margin."""

    w_pos: float = 30.0
    w_ori: float = 10.0
    com_shrink_m: float = 0.03
    dt_s: float = 0.01


@dataclass(frozen=True, kw_only=True)
class PlacoRun:
    """Hand errors (N, 2) [m], [rad] of a placo run on the task's control grid (N,) [s]."""

    mode: str
    t_s: np.ndarray
    err_pos_m: np.ndarray
    err_rot_rad: np.ndarray

    def first_exceed_s(self, tol: Tolerance = STRICT) -> float:
        return tol.first_exceed_s(self.t_s, self.err_pos_m, self.err_rot_rad)


@functools.cache
def _kinematic_urdf(urdf: Path) -> str:
    """The URDF without visual and collision elements (placo parses every mesh otherwise,
    seconds per load), written once per process to a temporary file; returns its path."""
    tree = ET.parse(urdf)
    for link in tree.getroot().iter("link"):
        for tag in ("visual", "collision"):
            for el in link.findall(tag):
                link.remove(el)
    fd, path = tempfile.mkstemp(prefix=f"{urdf.stem}_kinematic_", suffix=".urdf")
    with os.fdopen(fd, "wb") as fh:
        tree.write(fh)
    atexit.register(os.unlink, path)
    return path


def _placo_robot(robot: Robot) -> placo.RobotWrapper:
    """placo's model of the robot from its upstream URDF, at the project's home posture."""
    wrapper = placo.RobotWrapper(
        _kinematic_urdf(robot.asset_dir / robot.cfg.urdf), placo.Flags.ignore_collisions
    )
    q = robot.q_home
    T = np.eye(4)
    T[:3, :3] = pin.Quaternion(q[3:7]).toRotationMatrix()
    T[:3, 3] = q[:3]
    wrapper.set_T_world_fbase(T)
    for name in wrapper.joint_names():
        wrapper.set_joint(name, 0.0)
    for j, iq in zip(robot.cfg.joints, robot.index.pin_q, strict=True):
        wrapper.set_joint(j.name, float(q[iq]))
    wrapper.update_kinematics()
    return wrapper


def placo_run(
    robot: Robot, task: Task, mode: PlacoMode = "frozen", cfg: PlacoCfg | None = None
) -> PlacoRun:
    """Track ``task`` with placo's KinematicsSolver (see the module docstring for the modes)."""
    cfg = cfg or PlacoCfg()
    wrapper = _placo_robot(robot)
    solver = placo.KinematicsSolver(wrapper)
    solver.dt = cfg.dt_s
    solver.enable_velocity_limits(True)
    solver.enable_joint_limits(True)
    movable = {j.name for j in robot.cfg.joints}
    for name in wrapper.joint_names():
        if name not in movable:
            solver.mask_dof(name)  # head joints: fixed, as in the MJCF
    if mode == "frozen":
        solver.mask_fbase(True)
        for j in robot.cfg.joints:
            if j.group not in ("left_arm", "right_arm"):
                solver.mask_dof(j.name)
    elif mode == "free":
        for foot in robot.cfg.feet:
            solver.add_frame_task(foot.body, wrapper.get_T_world_frame(foot.body)).configure(
                foot.body, "hard", 1.0, 1.0
            )
        polygon = robot.support_polygon(robot.q_home)[::-1]  # placo: clockwise
        com = solver.add_com_polygon_constraint(polygon, cfg.com_shrink_m)
        com.configure("com_polygon", "hard", 1.0)
        posture = solver.add_joints_task()
        posture.set_joints({j.name: j.home_rad for j in robot.cfg.joints})
        posture.configure("posture", "soft", 1e-3)
    else:
        raise ValueError(f"unknown placo mode {mode!r}; modes: frozen, free")
    t = task.control_times_s(cfg.dt_s)
    refs = hand_references(robot, task, t, robot.q_home)
    offsets = []
    tasks = []
    for h in robot.cfg.hands:
        T_off = np.eye(4)
        T_off[:3, 3] = h.offset_m
        offsets.append(T_off)
        ft = solver.add_frame_task(h.parent, wrapper.get_T_world_frame(h.parent))
        ft.configure(h.frame, "soft", cfg.w_pos, cfg.w_ori)
        tasks.append(ft)
    n = len(t)
    ep, er = np.zeros((n, 2)), np.zeros((n, 2))
    for k in range(n):
        for i, (ft, T_off) in enumerate(zip(tasks, offsets, strict=True)):
            T_palm = wrapper.get_T_world_frame(robot.cfg.hands[i].parent) @ T_off
            T_ref = refs.T_world_hand[k, i]
            ep[k, i] = np.linalg.norm(T_ref[:3, 3] - T_palm[:3, 3])
            er[k, i] = np.linalg.norm(pin.log3(T_ref[:3, :3] @ T_palm[:3, :3].T))
            if k + 1 < n:
                ft.T_world_frame = refs.T_world_hand[k + 1, i] @ np.linalg.inv(T_off)
        if k + 1 < n:
            solver.solve(True)
            wrapper.update_kinematics()
    return PlacoRun(mode=mode, t_s=t, err_pos_m=ep, err_rot_rad=er)


def placo_frozen_body_t_sat_s(robot: Robot, task: Task, cfg: PlacoCfg | None = None) -> float:
    """t_sat by placo: the first time its frozen-body run leaves the strict tolerance."""
    t_sat = placo_run(robot, task, "frozen", cfg).first_exceed_s(STRICT)
    return t_sat if math.isfinite(t_sat) else math.inf
