"""Rotation helpers of the codecs, vectorised in numpy (quaternions (w, x, y, z), scalar first,
as in :mod:`ambit_lab.tasks.so3`, which provides the quaternion algebra used here).

Written here rather than taken from ``scipy.spatial.transform`` because importing scipy.spatial
costs about 0.2 s of the sampler's cold start.
"""

from __future__ import annotations

import numpy as np

from ambit_lab.tasks.so3 import (
    quat_angle_rad,
    quat_conj,
    quat_from_rotvec,
    quat_mul,
    quat_to_rotvec,
)


def quat_from_matrix(R: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4) (w, x, y, z), w >= 0, of rotation matrices (..., 3, 3)
    (Shepperd's method: the largest of the four squared components picks the formula)."""
    R = np.asarray(R, dtype=float)
    m00, m11, m22 = R[..., 0, 0], R[..., 1, 1], R[..., 2, 2]
    tr = m00 + m11 + m22
    cands = np.stack([tr, m00, m11, m22], axis=-1)  # 4 w^2 - 1, ... up to a common offset
    pick = np.argmax(cands, axis=-1)
    q = np.empty((*R.shape[:-2], 4))
    # w largest
    s = np.sqrt(np.maximum(1.0 + tr, 1e-300)) * 2.0
    qw = np.stack(
        [
            0.25 * s,
            (R[..., 2, 1] - R[..., 1, 2]) / s,
            (R[..., 0, 2] - R[..., 2, 0]) / s,
            (R[..., 1, 0] - R[..., 0, 1]) / s,
        ],
        -1,
    )
    s = np.sqrt(np.maximum(1.0 + m00 - m11 - m22, 1e-300)) * 2.0
    qx = np.stack(
        [
            (R[..., 2, 1] - R[..., 1, 2]) / s,
            0.25 * s,
            (R[..., 0, 1] + R[..., 1, 0]) / s,
            (R[..., 0, 2] + R[..., 2, 0]) / s,
        ],
        -1,
    )
    s = np.sqrt(np.maximum(1.0 + m11 - m00 - m22, 1e-300)) * 2.0
    qy = np.stack(
        [
            (R[..., 0, 2] - R[..., 2, 0]) / s,
            (R[..., 0, 1] + R[..., 1, 0]) / s,
            0.25 * s,
            (R[..., 1, 2] + R[..., 2, 1]) / s,
        ],
        -1,
    )
    s = np.sqrt(np.maximum(1.0 + m22 - m00 - m11, 1e-300)) * 2.0
    qz = np.stack(
        [
            (R[..., 1, 0] - R[..., 0, 1]) / s,
            (R[..., 0, 2] + R[..., 2, 0]) / s,
            (R[..., 1, 2] + R[..., 2, 1]) / s,
            0.25 * s,
        ],
        -1,
    )
    for i, cand in enumerate((qw, qx, qy, qz)):
        sel = pick == i
        q[sel] = cand[sel]
    q = np.where(q[..., :1] < 0.0, -q, q)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def log_so3(R: np.ndarray) -> np.ndarray:
    """Rotation vectors (..., 3) [rad], angle in [0, pi], of rotation matrices (..., 3, 3)."""
    return quat_to_rotvec(quat_from_matrix(R))


def rotvec_angle_between(r_a: np.ndarray, r_b: np.ndarray) -> np.ndarray:
    """Angle (...,) [rad] of ``exp(r_a) exp(r_b)^T`` for rotation vectors (..., 3)."""
    return quat_angle_rad(quat_mul(quat_from_rotvec(r_a), quat_conj(quat_from_rotvec(r_b))))


__all__ = ["log_so3", "quat_from_matrix", "rotvec_angle_between"]
