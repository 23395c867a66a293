"""Hand references: a task's world targets for the hands, with their twists, on a time grid."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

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
    T = np.stack(task.targets_world(T0[0], T0[1], t_s), axis=1)  # (N, 2, 4, 4)
    Tp = np.stack(task.targets_world(T0[0], T0[1], t_s + FD_DT_S), axis=1)
    Tm = np.stack(task.targets_world(T0[0], T0[1], t_s - FD_DT_S), axis=1)
    tw = np.zeros((*T.shape[:2], 6))
    tw[..., :3] = (Tp[..., :3, 3] - Tm[..., :3, 3]) / (2 * FD_DT_S)
    for k in range(T.shape[0]):
        for h in range(2):
            tw[k, h, 3:] = pin.log3(Tp[k, h, :3, :3] @ Tm[k, h, :3, :3].T) / (2 * FD_DT_S)
    return HandReferences(t_s=t_s, T_world_hand=T, twist_world=tw)
