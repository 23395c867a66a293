"""The condition codec: what the models are conditioned on at a replan time t0.

Layout of a condition (201 numbers at the paper's 16 coefficients):

- ``[0, 192)``: the DCT (16 coefficients, coordinate-major) of the commanded hand trajectories
  over the remaining window [t0, T] at 50 ms, relative to the initial hand poses: 12
  coordinates, left position offset (3) [m], left rotation vector of ``R(t) R(0)^T`` (3)
  [rad], then the same for the right hand;
- ``192``: the remaining duration T - t0 [s];
- ``[193, 201)``: the body-state deviation from home at t0 (the 8 strategy coordinates).

The *no-preview* condition (the paper's ablation) replaces every future target of the window by
the current target (the one at t0), so its hand block is the DCT of a constant trajectory.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ambit_lab.codec.dct import DctCfg, DctCodec
from ambit_lab.codec.exceptions import CodecInputError
from ambit_lab.codec.home import HomeFrame
from ambit_lab.codec.so3 import log_so3
from ambit_lab.codec.windows import WINDOW_DT_S, window_times
from ambit_lab.tasks import Task

HAND_COORDS = 12  # 2 hands x (position 3 + rotation vector 3)
BODY_COORDS = 8  # body-state deviation from home at t0


@dataclass(frozen=True, kw_only=True)
class ConditionCfg:
    """Condition codec: DCT truncation and whether the future is previewed."""

    dct: DctCfg = field(default_factory=DctCfg)
    preview: bool = True  # False: the no-preview ablation (future targets = current target)
    dt_s: float = WINDOW_DT_S  # sample period of the hand window [s]

    @property
    def dims(self) -> int:
        """Length of a condition (201 at 16 coefficients)."""
        return HAND_COORDS * self.dct.n_coeffs + 1 + BODY_COORDS

    @property
    def hand_slice(self) -> slice:
        return slice(0, HAND_COORDS * self.dct.n_coeffs)

    @property
    def remaining_index(self) -> int:
        return HAND_COORDS * self.dct.n_coeffs

    @property
    def body_slice(self) -> slice:
        return slice(self.remaining_index + 1, self.dims)


def hand_trajectory(task: Task, home: HomeFrame, t_s: np.ndarray) -> np.ndarray:
    """Commanded hand poses relative to the initial hand poses at times t_s (N,): (N, 12), per
    hand the position offset [m] (world axes) then the rotation vector of ``R(t) R(0)^T``
    [rad]."""
    T0 = home.T_world_hand0
    out = np.empty((len(t_s), HAND_COORDS))
    for h, T in enumerate(task.targets_world(T0[0], T0[1], t_s)):
        out[:, 6 * h : 6 * h + 3] = T[:, :3, 3] - T0[h, :3, 3]
        out[:, 6 * h + 3 : 6 * h + 6] = log_so3(T[:, :3, :3] @ T0[h, :3, :3].T)
    return out


class ConditionCodec:
    """Build conditions (201,) from a task, a replan time and the body state there."""

    def __init__(self, cfg: ConditionCfg | None = None) -> None:
        self.cfg = cfg or ConditionCfg()
        self._dct = DctCodec(self.cfg.dct)

    @property
    def dims(self) -> int:
        return self.cfg.dims

    def from_hands(self, hands: np.ndarray, remaining_s: float, body_dev: np.ndarray) -> np.ndarray:
        """The condition of a hand window (N, 12) (row 0 at t0), the remaining duration [s]
        and the body deviation (8,) at t0. Without preview the window is row 0 repeated."""
        hands = np.asarray(hands, dtype=float)
        body = np.asarray(body_dev, dtype=float)
        if hands.ndim != 2 or hands.shape[1] != HAND_COORDS:
            raise CodecInputError("hands", f"expected (N, 12), got {hands.shape}")
        if body.shape != (BODY_COORDS,) or not np.all(np.isfinite(body)):
            raise CodecInputError("body_dev", f"expected finite (8,), got {body.shape}")
        if not self.cfg.preview:
            hands = np.repeat(hands[:1], len(hands), axis=0)
        out = np.empty(self.dims)
        out[self.cfg.hand_slice] = self._dct.encode(hands)
        out[self.cfg.remaining_index] = remaining_s
        out[self.cfg.body_slice] = body
        return out

    def encode(
        self,
        task: Task,
        home: HomeFrame,
        t0_s: float = 0.0,
        body_dev: np.ndarray | None = None,
    ) -> np.ndarray:
        """The condition (201,) of ``task`` at replan time ``t0_s`` [s] with the body at
        ``body_dev`` (8,) (default: at home)."""
        t = window_times(task.duration_s, t0_s, self.cfg.dt_s)
        body = np.zeros(BODY_COORDS) if body_dev is None else body_dev
        return self.from_hands(hand_trajectory(task, home, t), task.duration_s - t0_s, body)

    def decode_hands(self, condition: np.ndarray, n_samples: int) -> np.ndarray:
        """The hand window (n_samples, 12) that a condition's DCT block reconstructs."""
        c = np.asarray(condition, dtype=float)[self.cfg.hand_slice]
        return self._dct.decode(c, n_samples, HAND_COORDS)

    def __repr__(self) -> str:
        return f"ConditionCodec(dims={self.dims}, preview={self.cfg.preview})"
