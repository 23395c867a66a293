"""Body samples of strategies, stacked for vectorised constraint checks.

A fan of K strategies with N samples each becomes three arrays in the world frame: pelvis
positions (K, N, 3) [m], pelvis rotations (K, N, 3, 3) and waist angles (K, N, 2) [rad], taken at
the strategies' own 50 ms samples (no spline interpolation in between).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from ambit_lab.control.strategy import Strategy
from ambit_lab.tasks.so3 import exp_so3


class BodySamples(NamedTuple):
    """Absolute body coordinates of K strategies at N samples each.

    Attributes:
        p_world_pelvis: pelvis positions (K, N, 3) [m].
        R_world_pelvis: pelvis rotations (K, N, 3, 3).
        waist_rad: waist angles (K, N, 2) [rad].
    """

    p_world_pelvis: np.ndarray
    R_world_pelvis: np.ndarray
    waist_rad: np.ndarray


def as_rotations(R_or_rotvec: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) from rotation matrices (..., 3, 3) or rotation vectors
    (..., 3) [rad] of ``R_world_pelvis`` itself (not of its deviation from home)."""
    a = np.asarray(R_or_rotvec, dtype=float)
    if a.shape[-2:] == (3, 3):
        return a
    if a.shape[-1] == 3:
        return exp_so3(a)
    raise ValueError(f"rotations: expected (..., 3, 3) or (..., 3); got {a.shape}")


def body_samples(strategies: Sequence[Strategy]) -> BodySamples:
    """Stack the samples of strategies that all have the same number N of samples.

    Args:
        strategies: K strategies (K >= 1), each with N samples.

    Returns:
        The K strategies' absolute body coordinates at their samples.

    Raises:
        ValueError: if the strategies differ in their number of samples, or K = 0.
    """
    if not strategies:
        raise ValueError("body_samples: no strategies")
    n = {len(s.t_s) for s in strategies}
    if len(n) != 1:
        raise ValueError(f"body_samples: strategies differ in sample count: {sorted(n)}")
    z = np.stack([s.z_dev for s in strategies])  # (K, N, 8)
    p_home = np.stack([np.asarray(s.p_world_pelvis_home_m, dtype=float) for s in strategies])
    R_home = np.stack([np.asarray(s.R_world_pelvis_home, dtype=float) for s in strategies])
    w_home = np.stack([np.asarray(s.waist_home_rad, dtype=float) for s in strategies])
    p = p_home[:, None, :] + z[..., 0:3]
    R = exp_so3(z[..., 3:6]) @ R_home[:, None, :, :]  # R = exp(r) R_home
    w = w_home[:, None, :] + z[..., 6:8]
    return BodySamples(p, R, w)
