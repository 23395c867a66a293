"""Recruitment timing (paper Sec. III): onset t_rec, saturation t_sat, anticipation margin."""

from __future__ import annotations

import math

import numpy as np

REC_PELVIS_POS_M = 0.02  # pelvis displacement that counts as recruitment [m]
REC_PELVIS_ROT_RAD = math.radians(3.0)  # pelvis rotation that counts as recruitment [rad]
REC_WAIST_RAD = math.radians(3.0)  # waist displacement that counts as recruitment [rad]


def recruitment_onset_s(
    t_s: np.ndarray, T_world_pelvis: np.ndarray, waist_rad: np.ndarray
) -> float:
    """t_rec: first time the pelvis leaves its initial pose by more than 2 cm or 3 deg, or the
    waist its initial angles by more than 3 deg; ``inf`` if never.

    Args:
        t_s: times (N,) [s].
        T_world_pelvis: pelvis poses (N, 4, 4).
        waist_rad: waist angles (N, 2) [rad].
    """
    dp = np.linalg.norm(T_world_pelvis[:, :3, 3] - T_world_pelvis[0, :3, 3], axis=1)
    dr = rotation_angles(T_world_pelvis[:, :3, :3], T_world_pelvis[0, :3, :3])
    dw = np.max(np.abs(waist_rad - waist_rad[0]), axis=1)
    moved = (dp > REC_PELVIS_POS_M) | (dr > REC_PELVIS_ROT_RAD) | (dw > REC_WAIST_RAD)
    return float(t_s[np.argmax(moved)]) if np.any(moved) else math.inf


def rotation_angles(R: np.ndarray, R0: np.ndarray) -> np.ndarray:
    """The angle [rad] of each rotation ``R[i] @ R0.T`` (``|log3|``, vectorised): atan2 of
    the sine (the skew part's norm) and the cosine (the trace), accurate near 0 and pi.

    Args:
        R: rotations (N, 3, 3).
        R0: the reference rotation (3, 3).
    """
    D = R @ R0.T  # (N, 3, 3)
    cos = 0.5 * (np.trace(D, axis1=1, axis2=2) - 1.0)
    skew = np.stack([D[:, 2, 1] - D[:, 1, 2], D[:, 0, 2] - D[:, 2, 0], D[:, 1, 0] - D[:, 0, 1]])
    return np.arctan2(0.5 * np.linalg.norm(skew, axis=0), cos)


def anticipation_margin_s(t_sat_s: float, t_rec_s: float) -> float:
    """Delta t = t_sat - t_rec [s]: positive when the body moved before the arms saturated.
    ``nan`` when either never happens."""
    if math.isinf(t_sat_s) or math.isinf(t_rec_s):
        return math.nan
    return t_sat_s - t_rec_s
