"""Hand-tracking tolerances (paper Sec. III): strict, mild and loose."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, kw_only=True)
class Tolerance:
    """Both hands must stay within ``pos_m`` and ``rot_rad`` of their targets at every step."""

    name: str
    pos_m: float
    rot_rad: float

    def within(self, err_pos_m: np.ndarray, err_rot_rad: np.ndarray) -> np.ndarray:
        """Per step (N,): both hands within tolerance (errors (N, 2) per hand)."""
        return np.all((err_pos_m <= self.pos_m) & (err_rot_rad <= self.rot_rad), axis=-1)

    def first_exceed_s(
        self, t_s: np.ndarray, err_pos_m: np.ndarray, err_rot_rad: np.ndarray
    ) -> float:
        """First time [s] a hand leaves the tolerance; ``inf`` if it never does."""
        out = ~self.within(err_pos_m, err_rot_rad)
        return float(t_s[np.argmax(out)]) if np.any(out) else math.inf


STRICT = Tolerance(name="strict", pos_m=0.02, rot_rad=math.radians(10.0))
MILD = Tolerance(name="mild", pos_m=0.03, rot_rad=math.radians(15.0))
LOOSE = Tolerance(name="loose", pos_m=0.05, rot_rad=math.radians(20.0))
TOLERANCES: tuple[Tolerance, ...] = (STRICT, MILD, LOOSE)
#: Tolerance names in column order: the tolerance axis of every label array is this order.
TOLERANCE_NAMES: tuple[str, ...] = tuple(t.name for t in TOLERANCES)


def tolerance_column(name: str) -> int:
    """Column of tolerance ``name`` in label arrays (``EpisodeResult.valid`` and the like)."""
    if name not in TOLERANCE_NAMES:
        raise ValueError(f"unknown tolerance {name!r}; tolerances: {', '.join(TOLERANCE_NAMES)}")
    return TOLERANCE_NAMES.index(name)
