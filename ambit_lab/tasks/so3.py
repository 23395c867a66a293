"""Unit quaternions (w, x, y, z), rotation vectors and rotation matrices, vectorised.

Convention: scalar first, Hamilton product, active rotations; ``quat_mul(a, b)`` is the rotation
``b`` followed by ``a`` (matrix ``R(a) @ R(b)``). This is MuJoCo's order; pinocchio and scipy
default to (x, y, z, w).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

_SMALL_ANGLE_RAD = 1e-8  # below this, series expansions replace sin(x)/x


def quat_mul(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """Hamilton product ``a ⊗ b`` of quaternions (..., 4) (w, x, y, z), broadcasting."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def quat_conj(q: ArrayLike) -> FloatArray:
    """Conjugate (the inverse, for a unit quaternion) of quaternions (..., 4)."""
    q = np.asarray(q, dtype=np.float64)
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def quat_from_rotvec(r: ArrayLike) -> FloatArray:
    """Unit quaternions (..., 4) of rotation vectors (..., 3) [rad] (axis times angle)."""
    r = np.asarray(r, dtype=np.float64)
    angle = np.linalg.norm(r, axis=-1, keepdims=True)
    small = angle < _SMALL_ANGLE_RAD
    safe = np.where(small, 1.0, angle)
    scale = np.where(small, 0.5 - angle**2 / 48.0, np.sin(0.5 * safe) / safe)  # sin(a/2)/a
    return np.concatenate([np.cos(0.5 * angle), scale * r], axis=-1)


def quat_to_rotvec(q: ArrayLike) -> FloatArray:
    """Rotation vectors (..., 3) [rad], angle in [0, pi], of unit quaternions (..., 4)."""
    q = np.asarray(q, dtype=np.float64)
    q = np.where(q[..., :1] < 0.0, -q, q)  # q and -q are one rotation; take the short way
    w = q[..., :1]
    v = q[..., 1:]
    s = np.linalg.norm(v, axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(s, w)
    small = s < _SMALL_ANGLE_RAD
    scale = np.where(small, 2.0 / np.maximum(w, 1e-300), angle / np.where(small, 1.0, s))
    return scale * v


def quat_to_matrix(q: ArrayLike) -> FloatArray:
    """Rotation matrices (..., 3, 3) of unit quaternions (..., 4)."""
    q = np.asarray(q, dtype=np.float64)
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        axis=-2,
    )


def quat_angle_rad(q: ArrayLike) -> FloatArray:
    """Rotation angle (...,) in [0, pi] [rad] of unit quaternions (..., 4)."""
    return np.linalg.norm(quat_to_rotvec(q), axis=-1)


def exp_so3(r: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of rotation vectors (..., 3) [rad] (Rodrigues:
    ``I + a K + b K^2`` with ``a = sin(t)/t``, ``b = (1 - cos(t))/t^2``, written out per entry,
    which is about twice as fast as batched 3 x 3 products)."""
    r = np.asarray(r, dtype=float)
    x, y, z = r[..., 0], r[..., 1], r[..., 2]
    t2 = x * x + y * y + z * z  # theta^2 [rad^2]
    small = t2 < 1e-8
    t = np.sqrt(np.where(small, 1.0, t2))
    a = np.where(small, 1.0 - t2 / 6.0, np.sin(t) / t)
    b = np.where(small, 0.5 - t2 / 24.0, (1.0 - np.cos(t)) / (t * t))
    bxy, bxz, byz = b * x * y, b * x * z, b * y * z
    ax, ay, az = a * x, a * y, a * z
    R = np.empty((*r.shape[:-1], 3, 3))
    R[..., 0, 0] = 1.0 - b * (y * y + z * z)
    R[..., 1, 1] = 1.0 - b * (x * x + z * z)
    R[..., 2, 2] = 1.0 - b * (x * x + y * y)
    R[..., 0, 1], R[..., 1, 0] = bxy - az, bxy + az
    R[..., 0, 2], R[..., 2, 0] = bxz + ay, bxz - ay
    R[..., 1, 2], R[..., 2, 1] = byz - ax, byz + ax
    return R
