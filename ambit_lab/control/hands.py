"""Hand references: a task's world targets for the hands, with their twists, on a time grid."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from ambit_lab.control.wbik import HandsRef
from ambit_lab.model import Robot
from ambit_lab.tasks import Task

FD_DT_S = 1e-4  # central-difference step for the target twists [s]


@dataclass(frozen=True, kw_only=True)
class HandReferences:
    """World hand references over a time grid: poses (N, 2, 4, 4), twists (N, 2, 6)."""

    t_s: np.ndarray
    T_world_hand: np.ndarray
    twist_world: np.ndarray

    def at(self, k: int) -> HandsRef:
        return HandsRef(self.T_world_hand[k], self.twist_world[k])


def hand_references(robot: Robot, task: Task, t_s: np.ndarray, q0: np.ndarray) -> HandReferences:
    """The task's world targets for the hands of ``q0``, with twists by central differences of
    the (smooth, minimum-jerk) target poses."""
    T0 = [robot.T_world_frame(q0, f) for f in robot.cfg.hand_frames]
    n = len(t_s)
    times = np.concatenate([t_s, t_s + FD_DT_S, t_s - FD_DT_S])  # one evaluation of the task
    both = np.stack(task.targets_world(T0[0], T0[1], times), axis=1)  # (3 N, 2, 4, 4)
    T, Tp, Tm = both[:n], both[n : 2 * n], both[2 * n :]
    tw = np.zeros((*T.shape[:2], 6))
    tw[..., :3] = (Tp[..., :3, 3] - Tm[..., :3, 3]) / (2 * FD_DT_S)
    dR = Tp[..., :3, :3] @ np.swapaxes(Tm[..., :3, :3], -1, -2)  # (N, 2, 3, 3), tiny rotations
    tw[..., 3:] = Rotation.from_matrix(dR.reshape(-1, 3, 3)).as_rotvec().reshape(
        *T.shape[:2], 3
    ) / (2 * FD_DT_S)
    return HandReferences(t_s=t_s, T_world_hand=T, twist_world=tw)
