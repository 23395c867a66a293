"""Strategy-space features of decoded body plans: what a sample does, in numbers a user reads.

Computed on deviation windows z_dev (K, N, 8) at a fixed sample period, vectorised over K; the
same quantities the selector's costs and the oracle's descriptors are built from (peak
excursions, peak pelvis speed, recruitment onset).
"""

from __future__ import annotations

import numpy as np

from ambit_lab.codec.so3 import rotvec_angle_between

#: Recruitment thresholds (DESIGN.md, t_rec): pelvis 2 cm or 3 deg, waist 3 deg from t0.
ONSET_POS_M = 0.02
ONSET_ROT_RAD = np.radians(3.0)
ONSET_WAIST_RAD = np.radians(3.0)
FEATURE_NAMES: tuple[str, ...] = (
    "peak_pelvis_translation_m",
    "peak_pelvis_rotation_deg",
    "peak_waist_deg",
    "peak_pelvis_speed_mps",
    "final_pelvis_height_change_m",
    "onset_s",
)


def strategy_features(z_dev: np.ndarray, dt_s: float, t0_s: float = 0.0) -> dict[str, np.ndarray]:
    """Features (K,) of K deviation windows (K, N, 8) sampled every ``dt_s`` from ``t0_s``.

    Returns:
        ``peak_pelvis_translation_m``: largest |pelvis position deviation from home| [m];
        ``peak_pelvis_rotation_deg``: largest pelvis rotation from home [deg];
        ``peak_waist_deg``: largest |waist deviation| over both joints [deg];
        ``peak_pelvis_speed_mps``: largest pelvis speed by finite differences [m/s];
        ``final_pelvis_height_change_m``: pelvis height at the window's end minus at t0 [m];
        ``onset_s``: first time [s] the body leaves its t0 state by the recruitment
        thresholds (nan: never).
    """
    z = np.asarray(z_dev, dtype=float)
    K, N, _ = z.shape
    dp = np.linalg.norm(z[..., :3], axis=-1)
    rot = np.linalg.norm(z[..., 3:6], axis=-1)
    speed = np.linalg.norm(np.diff(z[..., :3], axis=1), axis=-1) / dt_s
    # recruitment onset relative to the window's first sample
    rel_p = np.linalg.norm(z[..., :3] - z[:, :1, :3], axis=-1)
    rel_r = rotvec_angle_between(z[..., 3:6], np.broadcast_to(z[:, :1, 3:6], z[..., 3:6].shape))
    rel_w = np.abs(z[..., 6:8] - z[:, :1, 6:8]).max(axis=-1)
    moved = (rel_p > ONSET_POS_M) | (rel_r > ONSET_ROT_RAD) | (rel_w > ONSET_WAIST_RAD)
    first = np.argmax(moved, axis=1)
    onset = np.where(moved.any(axis=1), t0_s + dt_s * first, np.nan)
    return {
        "peak_pelvis_translation_m": dp.max(axis=1),
        "peak_pelvis_rotation_deg": np.degrees(rot.max(axis=1)),
        "peak_waist_deg": np.degrees(np.abs(z[..., 6:8]).max(axis=(1, 2))),
        "peak_pelvis_speed_mps": speed.max(axis=1) if N > 1 else np.zeros(K),
        "final_pelvis_height_change_m": z[:, -1, 2] - z[:, 0, 2],
        "onset_s": onset,
    }
