"""Recruitment timing (paper Sec. III): onset t_rec, saturation t_sat, anticipation margin."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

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
    R0 = T_world_pelvis[0, :3, :3]
    dr = np.array([np.linalg.norm(pin.log3(R @ R0.T)) for R in T_world_pelvis[:, :3, :3]])
    dw = np.max(np.abs(waist_rad - waist_rad[0]), axis=1)
    moved = (dp > REC_PELVIS_POS_M) | (dr > REC_PELVIS_ROT_RAD) | (dw > REC_WAIST_RAD)
    return float(t_s[np.argmax(moved)]) if np.any(moved) else math.inf


def anticipation_margin_s(t_sat_s: float, t_rec_s: float) -> float:
    """Delta t = t_sat - t_rec [s]: positive when the body moved before the arms saturated.
    ``nan`` when either never happens."""
    if math.isinf(t_sat_s) or math.isinf(t_rec_s):
        return math.nan
    return t_sat_s - t_rec_s
