"""Descriptors of an executed strategy, for deduplication (paper Sec. IV-A, DESIGN "Oracle").

The paper names five descriptors and their scales: pelvis translation (5 cm), pelvis rotation
(5 deg), waist use (5 deg), CoM displacement (3 cm), recruitment onset (0.25 s). Each becomes a
small signed vector, so that strategies that move the body by similar amounts in different ways
(lean, lower, lateral shift, twist) stay apart:

- pelvis translation (3) [m]: ``p_k - p_0`` (world axes) at the sample k where its norm peaks;
- pelvis rotation (3) [deg]: the world-frame rotation vector ``log(R_k R_0^T)`` where its norm
  peaks;
- waist use (2) [deg]: ``w_k - w_0`` where its norm peaks;
- CoM displacement (2) [m]: the horizontal ``(x, y)`` CoM displacement where its norm peaks;
- recruitment onset (1) [s]: ``t_rec - t_0`` (:func:`ambit_lab.control.recruitment_onset_s`),
  the episode duration ``t_{N-1} - t_0`` when the body never recruits.

Displacements are taken from the first sample (the episode starts at home), each block at its
own peak (the signed excursion of largest magnitude, not the end state: a traversal may return).
Divided by their scales the 11 numbers are dimensionless and one unit apart means "one scale
different", which is what the deduplication threshold is measured in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from ambit_lab.control.recruitment import recruitment_onset_s
from ambit_lab.oracle.exceptions import OracleInputError

#: Names of the descriptor entries, in order.
DESCRIPTOR_NAMES: list[str] = [
    "pelvis_dx",
    "pelvis_dy",
    "pelvis_dz",
    "pelvis_rx",
    "pelvis_ry",
    "pelvis_rz",
    "waist_0",
    "waist_1",
    "com_dx",
    "com_dy",
    "onset",
]
#: Units of the unscaled descriptor entries, in order.
DESCRIPTOR_UNITS: list[str] = ["m"] * 3 + ["deg"] * 5 + ["m"] * 2 + ["s"]
N_DESCRIPTORS = len(DESCRIPTOR_NAMES)


@dataclass(frozen=True, kw_only=True)
class DescriptorScales:
    """Scale of each descriptor block (paper Sec. IV-A).

    Attributes:
        pelvis_translation_m: pelvis translation scale [m].
        pelvis_rotation_deg: pelvis rotation scale [deg].
        waist_deg: waist scale [deg].
        com_m: CoM displacement scale [m].
        onset_s: recruitment onset scale [s].
    """

    pelvis_translation_m: float = 0.05
    pelvis_rotation_deg: float = 5.0
    waist_deg: float = 5.0
    com_m: float = 0.03
    onset_s: float = 0.25

    def __post_init__(self) -> None:
        for name, v in vars(self).items():
            if not (math.isfinite(v) and v > 0.0):
                raise OracleInputError(name, f"scale must be finite and > 0; got {v}")

    def vector(self) -> np.ndarray:
        """Scales (11,) aligned with :data:`DESCRIPTOR_NAMES`, in :data:`DESCRIPTOR_UNITS`."""
        return np.array(
            [self.pelvis_translation_m] * 3
            + [self.pelvis_rotation_deg] * 3
            + [self.waist_deg] * 2
            + [self.com_m] * 2
            + [self.onset_s]
        )


def _at_peak(d: np.ndarray) -> np.ndarray:
    """The row of ``d`` (N, k) with the largest norm (the first one on ties)."""
    return d[int(np.argmax(np.einsum("nk,nk->n", d, d)))]


def _check(name: str, a: np.ndarray, shape: tuple[int, ...]) -> None:
    if a.shape != shape:
        raise OracleInputError(name, f"expected shape {shape}; got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise OracleInputError(name, "has non-finite entries")


def raw_descriptor(
    t_s: np.ndarray, T_world_pelvis: np.ndarray, waist_rad: np.ndarray, p_world_com: np.ndarray
) -> np.ndarray:
    """Unscaled descriptor (11,) of an executed strategy, in :data:`DESCRIPTOR_UNITS`.

    Args:
        t_s: times (N,) [s], increasing.
        T_world_pelvis: pelvis poses (N, 4, 4).
        waist_rad: waist angles (N, 2) [rad].
        p_world_com: CoM positions (N, 3) [m].

    Raises:
        OracleInputError: on mismatched shapes, N = 0 or non-finite entries.
    """
    t = np.asarray(t_s, dtype=float)
    T = np.asarray(T_world_pelvis, dtype=float)
    w = np.asarray(waist_rad, dtype=float)
    com = np.asarray(p_world_com, dtype=float)
    n = len(t)
    if t.ndim != 1 or n == 0:
        raise OracleInputError("t_s", f"expected shape (N,) with N >= 1; got {t.shape}")
    _check("t_s", t, (n,))
    _check("T_world_pelvis", T, (n, 4, 4))
    _check("waist_rad", w, (n, 2))
    _check("p_world_com", com, (n, 3))
    R = T[:, :3, :3]
    r_world = Rotation.from_matrix(R @ R[0].T).as_rotvec()  # (N, 3) [rad], world frame
    onset = recruitment_onset_s(t, T, w) - t[0]
    duration = t[-1] - t[0]
    return np.concatenate(
        [
            _at_peak(T[:, :3, 3] - T[0, :3, 3]),  # [m]
            np.degrees(_at_peak(r_world)),  # [deg]
            np.degrees(_at_peak(w - w[0])),  # [deg]
            _at_peak(com[:, :2] - com[0, :2]),  # [m]
            [min(onset, duration)],  # [s]
        ]
    )


def descriptor(
    t_s: np.ndarray,
    T_world_pelvis: np.ndarray,
    waist_rad: np.ndarray,
    p_world_com: np.ndarray,
    scales: DescriptorScales | None = None,
) -> np.ndarray:
    """Scaled, dimensionless descriptor (11,) of an executed strategy: :func:`raw_descriptor`
    divided by the block scales (default: the paper's 5 cm, 5 deg, 5 deg, 3 cm, 0.25 s).

    Args:
        t_s: times (N,) [s], increasing.
        T_world_pelvis: pelvis poses (N, 4, 4).
        waist_rad: waist angles (N, 2) [rad].
        p_world_com: CoM positions (N, 3) [m].
        scales: block scales; None for the paper's.
    """
    raw = raw_descriptor(t_s, T_world_pelvis, waist_rad, p_world_com)
    return raw / (scales or DescriptorScales()).vector()
