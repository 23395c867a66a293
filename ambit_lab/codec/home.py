"""The home frame of a robot: what the codecs need of it, without the robot model.

Strategies are deviations from the home pelvis pose and waist angles; conditions are hand
trajectories relative to the initial (home) hand poses. :class:`HomeFrame` holds exactly these
numbers, is built once from a :class:`~ambit_lab.model.Robot` and travels inside a checkpoint,
so that sampling needs no robot model (no MuJoCo, no pinocchio compilation).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ambit_lab.codec.exceptions import CodecInputError
from ambit_lab.codec.so3 import quat_from_matrix
from ambit_lab.tasks.so3 import quat_conj, quat_mul, quat_to_matrix, quat_to_rotvec

if TYPE_CHECKING:  # the robot model is needed only to build a home frame, not to use one
    from ambit_lab.model import Robot


@dataclass(frozen=True, kw_only=True, eq=False)
class HomeFrame:
    """Home pelvis pose, waist angles and hand poses of one robot.

    Attributes:
        robot: the robot's name (``"r1"``, ``"g1"``).
        p_world_pelvis_home_m: (3,) home pelvis position [m].
        R_world_pelvis_home: (3, 3) home pelvis rotation.
        waist_home_rad: (2,) home waist angles [rad].
        T_world_hand0: (2, 4, 4) home poses of the left and right hand frames.
        waist_q_index: the two waist entries of a pinocchio configuration q.
    """

    robot: str
    p_world_pelvis_home_m: np.ndarray
    R_world_pelvis_home: np.ndarray
    waist_home_rad: np.ndarray
    T_world_hand0: np.ndarray
    waist_q_index: tuple[int, int]

    def __post_init__(self) -> None:
        shapes = {
            "p_world_pelvis_home_m": (3,),
            "R_world_pelvis_home": (3, 3),
            "waist_home_rad": (2,),
            "T_world_hand0": (2, 4, 4),
        }
        for name, shape in shapes.items():
            a = np.array(getattr(self, name), dtype=float)
            if a.shape != shape or not np.all(np.isfinite(a)):
                raise CodecInputError(name, f"expected finite {shape}, got {a.shape}")
            a.setflags(write=False)
            object.__setattr__(self, name, a)
        object.__setattr__(self, "waist_q_index", tuple(int(i) for i in self.waist_q_index))

    @classmethod
    def from_robot(cls, robot: Robot) -> HomeFrame:
        """The home frame of a loaded robot (forward kinematics at ``robot.q_home``)."""
        q = robot.q_home
        waist_q = robot.index.pin_q[list(robot.index.groups["waist"])]
        return cls(
            robot=robot.name,
            p_world_pelvis_home_m=q[:3],
            R_world_pelvis_home=quat_to_matrix(q[[6, 3, 4, 5]]),
            waist_home_rad=q[waist_q],
            T_world_hand0=np.stack([robot.T_world_frame(q, f) for f in robot.cfg.hand_frames]),
            waist_q_index=(int(waist_q[0]), int(waist_q[1])),
        )

    def body_deviation(self, q: np.ndarray) -> np.ndarray:
        """The 8 strategy coordinates (..., 8) of configurations q (..., nq) (pinocchio layout:
        position, quaternion (x, y, z, w), joints): pelvis position [m] and rotation vector
        [rad] relative to home (world frame, ``R = exp(r) @ R_home``), waist [rad]."""
        q = np.asarray(q, dtype=float)
        lead = q.shape[:-1]
        flat = q.reshape(-1, q.shape[-1])
        dev = np.empty((len(flat), 8))
        dev[:, :3] = flat[:, :3] - self.p_world_pelvis_home_m
        q_wxyz = flat[:, [6, 3, 4, 5]]  # pinocchio stores (x, y, z, w)
        q_home = quat_from_matrix(self.R_world_pelvis_home)
        dev[:, 3:6] = quat_to_rotvec(quat_mul(q_wxyz, quat_conj(q_home)))
        dev[:, 6:8] = flat[:, list(self.waist_q_index)] - self.waist_home_rad
        return dev.reshape(*lead, 8)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (and ``torch.load(weights_only=True)``-ready) form."""
        return {
            "robot": self.robot,
            "p_world_pelvis_home_m": self.p_world_pelvis_home_m.tolist(),
            "R_world_pelvis_home": self.R_world_pelvis_home.tolist(),
            "waist_home_rad": self.waist_home_rad.tolist(),
            "T_world_hand0": self.T_world_hand0.tolist(),
            "waist_q_index": list(self.waist_q_index),
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> HomeFrame:
        """Inverse of :meth:`to_dict`; a missing key raises :class:`CodecInputError`."""
        keys = (
            "robot",
            "p_world_pelvis_home_m",
            "R_world_pelvis_home",
            "waist_home_rad",
            "T_world_hand0",
            "waist_q_index",
        )
        missing = [k for k in keys if k not in d]
        if missing:
            raise CodecInputError("home", f"missing field(s) {missing}")
        return cls(**{k: d[k] for k in keys})

    def __repr__(self) -> str:
        return f"HomeFrame(robot={self.robot!r}, pelvis_z={self.p_world_pelvis_home_m[2]:.3f} m)"
