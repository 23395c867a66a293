"""Hand references: a task's world targets for the hands, with their twists, on a time grid."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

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
    # log of a rotation below pi/2: the axis-angle from its skew part (exact, vectorised)
    w = 0.5 * np.stack(
        [
            dR[..., 2, 1] - dR[..., 1, 2],
            dR[..., 0, 2] - dR[..., 2, 0],
            dR[..., 1, 0] - dR[..., 0, 1],
        ],
        axis=-1,
    )
    s = np.linalg.norm(w, axis=-1, keepdims=True)  # sin(theta)
    scale = np.where(s > 1e-12, np.arcsin(np.minimum(s, 1.0)) / np.maximum(s, 1e-300), 1.0)
    tw[..., 3:] = w * scale / (2 * FD_DT_S)
    return HandReferences(t_s=t_s, T_world_hand=T, twist_world=tw)
