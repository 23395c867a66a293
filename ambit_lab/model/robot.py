"""The robot model object: one robot, the same in MuJoCo (which executes) and pinocchio (which
plans and controls), with the index maps between them and kinematic helpers.

State freshness: the helpers that take ``q`` recompute what they need on ``self.pin_data``
(``forward`` runs forward kinematics and frame placements; Jacobians run
``computeJointJacobians`` first). ``pin_data`` is the calling thread's own scratch space (one
Data per thread, so helpers called from several threads do not interfere): do not keep
references to its arrays across calls. Components that compute every step (the diff-IK, the
torque QP, the simulation) own their Data and never use it.
"""

from __future__ import annotations

import threading
from functools import cached_property
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin

from ambit_lab.model.assets import resolve_asset_dir
from ambit_lab.model.config import RobotCfg, load_robot_cfg
from ambit_lab.model.exceptions import UnknownFrameError
from ambit_lab.model.indexing import (
    IndexMap,
    build_index_map,
    q_pin_from_qpos,
    qpos_from_q_pin,
)
from ambit_lab.model.mujoco_scene import HOME_KEY, SceneOptions, compile_scene
from ambit_lab.model.pinocchio_model import build_pinocchio_model
from ambit_lab.model.support import convex_hull

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class Robot:
    """A robot built from its config and upstream files.

    Attributes:
        cfg: the robot config.
        asset_dir: where the upstream files were found.
        spec: the edited MjSpec (recompile it for model changes such as a payload).
        mj_model: the compiled MuJoCo scene (2 ms, floor, torque motors, home key).
        pin_model: the pinocchio model of the same robot (see ``pinocchio_model``).
        index: joint index maps between the two.
    """

    def __init__(self, cfg: RobotCfg, asset_dir: Path, options: SceneOptions | None = None) -> None:
        self.cfg = cfg
        self.asset_dir = asset_dir
        self.spec, self.mj_model = compile_scene(cfg, asset_dir, options)
        self.pin_model = build_pinocchio_model(cfg, self.mj_model)
        self._local = threading.local()
        self.index: IndexMap = build_index_map(cfg, self.mj_model, self.pin_model)
        self._frame_ids = {f.name: i for i, f in enumerate(self.pin_model.frames)}

    def __repr__(self) -> str:
        return (
            f"Robot({self.cfg.name!r}, nq={self.nq}, nv={self.nv}, assets={str(self.asset_dir)!r})"
        )

    @property
    def pin_data(self) -> pin.Data:
        """Scratch pinocchio Data of the calling thread (created on first use)."""
        data = getattr(self._local, "data", None)
        if data is None:
            data = self._local.data = self.pin_model.createData()
        return data

    @property
    def name(self) -> str:
        return self.cfg.name

    @property
    def nq(self) -> int:
        return int(self.pin_model.nq)

    @property
    def nv(self) -> int:
        return int(self.pin_model.nv)

    @cached_property
    def mass_kg(self) -> float:
        """Total mass [kg] (pinocchio; equal to MuJoCo's by construction, checked by a test)."""
        return float(sum(inertia.mass for inertia in self.pin_model.inertias))

    @cached_property
    def qpos_home(self) -> np.ndarray:
        """Home posture as MuJoCo qpos (31,), read-only."""
        qpos = self.mj_model.key(HOME_KEY).qpos.copy()
        qpos.setflags(write=False)
        return qpos

    @cached_property
    def q_home(self) -> np.ndarray:
        """Home posture as pinocchio q (31,), read-only."""
        q = q_pin_from_qpos(self.index, self.qpos_home)
        q.setflags(write=False)
        return q

    def q_from_qpos(self, qpos: np.ndarray) -> np.ndarray:
        return q_pin_from_qpos(self.index, qpos)

    def qpos_from_q(self, q: np.ndarray) -> np.ndarray:
        return qpos_from_q_pin(self.index, q)

    def joint_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper position limits [rad] of the 24 joints, config order: two (24,)."""
        lo = self.pin_model.lowerPositionLimit[self.index.pin_q]
        hi = self.pin_model.upperPositionLimit[self.index.pin_q]
        return lo.copy(), hi.copy()

    def frame_id(self, name: str) -> int:
        """pinocchio frame id of a frame name, with the list of valid names on a miss."""
        try:
            return self._frame_ids[name]
        except KeyError:
            raise UnknownFrameError(name, sorted(self._frame_ids)) from None

    def forward(self, q: np.ndarray) -> pin.Data:
        """Forward kinematics and frame placements at ``q`` on ``pin_data``."""
        pin.framesForwardKinematics(self.pin_model, self.pin_data, q)
        return self.pin_data

    def T_world_frame(self, q: np.ndarray, frame: str) -> np.ndarray:
        """Homogeneous pose (4, 4) of a frame in the world at ``q``."""
        self.forward(q)
        return self.pin_data.oMf[self.frame_id(frame)].homogeneous.copy()

    def p_world_frames(self, q: np.ndarray, frames: tuple[str, ...] | list[str]) -> np.ndarray:
        """World positions (len(frames), 3) [m] of several frames at ``q``."""
        self.forward(q)
        return np.array([self.pin_data.oMf[self.frame_id(f)].translation for f in frames])

    def frame_jacobian(self, q: np.ndarray, frame: str) -> np.ndarray:
        """Frame Jacobian (6, nv), rows (linear, angular) in the world-aligned frame at the
        frame origin, columns in pinocchio's velocity layout."""
        pin.computeJointJacobians(self.pin_model, self.pin_data, q)
        pin.updateFramePlacements(self.pin_model, self.pin_data)
        return pin.getFrameJacobian(self.pin_model, self.pin_data, self.frame_id(frame), LWA).copy()

    def p_world_com(self, q: np.ndarray) -> np.ndarray:
        """Centre of mass (3,) [m] in the world at ``q``."""
        return pin.centerOfMass(self.pin_model, self.pin_data, q).copy()

    def sole_corners_world(self, q: np.ndarray) -> np.ndarray:
        """World positions (8, 3) [m] of the sole corners, left foot first."""
        return self.p_world_frames(q, self.cfg.sole_corner_frames)

    def support_polygon(self, q: np.ndarray) -> np.ndarray:
        """Convex hull (K, 2) [m], counter-clockwise, of the sole corners on the ground."""
        return convex_hull(self.sole_corners_world(q)[:, :2])

    def mj_data(self, qpos: np.ndarray | None = None) -> mujoco.MjData:
        """A fresh MjData at ``qpos`` (default: home) with kinematics computed."""
        data = mujoco.MjData(self.mj_model)
        data.qpos[:] = self.qpos_home if qpos is None else qpos
        mujoco.mj_forward(self.mj_model, data)
        return data


def load_robot(name: str, *, options: SceneOptions | None = None) -> Robot:
    """Load a robot by name: its config from ``robots/``, its upstream files from the resolver.

    Raises:
        UnknownRobotError: the name has no config (the message lists the valid names).
        AssetsNotFoundError: the upstream files are nowhere (the message says where it looked).
    """
    cfg = load_robot_cfg(name)
    return Robot(cfg, resolve_asset_dir(cfg), options)


_SHARED: dict[str, Robot] = {}


def shared_robot(name: str) -> Robot:
    """The robot ``name`` with default options, loaded once per process (worker processes of
    the oracle and the experiment runners reuse it across jobs; never mutate it)."""
    if name not in _SHARED:
        _SHARED[name] = load_robot(name)
    return _SHARED[name]
