"""The strategy codec: a body plan over the remaining window as 8 x 16 DCT coefficients.

A strategy window is the deviation of the 8 body coordinates from home (pelvis position 3 [m],
pelvis rotation vector 3 [rad], waist 2 [rad]; see :class:`~ambit_lab.control.Strategy`)
sampled every 50 ms over [t0, T]: (N, 8). Its code is the first 16 orthonormal DCT-II
coefficients of each coordinate: 128 numbers, coordinate-major. Decoding is one matrix product
for a whole batch (K, 128) -> (K, N, 8); turning the result into :class:`Strategy` objects (a
spline each) is a separate, optional step.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ambit_lab.codec.dct import DctCfg, DctCodec
from ambit_lab.codec.exceptions import CodecInputError
from ambit_lab.codec.home import HomeFrame
from ambit_lab.codec.so3 import rotvec_angle_between

if TYPE_CHECKING:
    from ambit_lab.control.strategy import Strategy

# ambit_lab.control.strategy (and scipy.interpolate behind it, ~0.4 s) is imported only where
# Strategy objects are built, so that `ambit sample --json` starts fast.
STRATEGY_COORDS = 8  # pelvis position 3 + rotation vector 3 + waist 2 (= control's N_COORDS)


@dataclass(frozen=True, kw_only=True)
class StrategyCodecCfg:
    """DCT truncation of the strategy codec."""

    dct: DctCfg = field(default_factory=DctCfg)

    @property
    def dims(self) -> int:
        """Length of a strategy code (128 at the paper's 16 coefficients)."""
        return STRATEGY_COORDS * self.dct.n_coeffs


class StrategyCodec:
    """Strategy windows (..., N, 8) <-> codes (..., 8 * n_coeffs)."""

    def __init__(self, cfg: StrategyCodecCfg | None = None) -> None:
        self.cfg = cfg or StrategyCodecCfg()
        self._dct = DctCodec(self.cfg.dct)

    @property
    def dims(self) -> int:
        return self.cfg.dims

    def encode(self, z_dev: np.ndarray) -> np.ndarray:
        """Codes (..., 128) of deviation windows z_dev (..., N, 8), N >= n_coeffs."""
        z = np.asarray(z_dev, dtype=float)
        if z.ndim < 2 or z.shape[-1] != STRATEGY_COORDS:
            raise CodecInputError("z_dev", f"expected (..., N, 8), got shape {z.shape}")
        return self._dct.encode(z)

    def decode(self, code: np.ndarray, n_samples: int) -> np.ndarray:
        """Deviation windows (..., n_samples, 8) of codes (..., 128); vectorised over the batch."""
        return self._dct.decode(code, n_samples, STRATEGY_COORDS)

    def to_strategies(self, z_dev: np.ndarray, t_s: np.ndarray, home: HomeFrame) -> list[Strategy]:
        """One :class:`Strategy` per decoded window z_dev (K, N, 8) at times t_s (N,) [s].

        The K splines are fitted together (:func:`natural_spline_coefficients`), not one
        ``CubicSpline`` per strategy: the same interpolant (to rounding) several times faster.
        The input is checked as the regular constructor checks it (shapes, finite values,
        increasing times); a non-uniform grid goes through the regular constructor.
        """
        from ambit_lab.control.strategy import Strategy

        z = np.asarray(z_dev, dtype=float)
        t = np.array(t_s, dtype=float)
        if z.ndim != 3 or z.shape[1:] != (len(t), STRATEGY_COORDS) or len(t) < 2:
            raise CodecInputError("z_dev", f"expected (K, {len(t)}, 8), got {z.shape}")
        if not np.all(np.isfinite(z)):
            raise CodecInputError("z_dev", "non-finite entries")
        return Strategy.batch(
            t, z, home.p_world_pelvis_home_m, home.R_world_pelvis_home, home.waist_home_rad
        )

    def to_dicts(self, z_dev: np.ndarray, t_s: np.ndarray, home: HomeFrame) -> list[dict[str, Any]]:
        """JSON-ready dicts of K windows z_dev (K, N, 8) at times t_s (N,), exactly
        ``Strategy.to_dict()`` of the strategies :meth:`to_strategies` builds (a test checks
        it), without building them (no splines, no import of the control layer)."""
        z = np.asarray(z_dev, dtype=float)
        if z.ndim != 3 or z.shape[1:] != (len(t_s), STRATEGY_COORDS):
            raise CodecInputError("z_dev", f"expected (K, {len(t_s)}, 8), got {z.shape}")
        common = {
            "t_s": np.asarray(t_s, dtype=float).tolist(),
            "p_world_pelvis_home_m": home.p_world_pelvis_home_m.tolist(),
            "R_world_pelvis_home": home.R_world_pelvis_home.tolist(),
            "waist_home_rad": home.waist_home_rad.tolist(),
        }
        keys = ("t_s", "z_dev", "p_world_pelvis_home_m", "R_world_pelvis_home", "waist_home_rad")
        return [{k: (zk.tolist() if k == "z_dev" else common[k]) for k in keys} for zk in z]

    def __repr__(self) -> str:
        return f"StrategyCodec(n_coeffs={self.cfg.dct.n_coeffs}, dims={self.dims})"


@dataclass(frozen=True, kw_only=True)
class RoundTripErrors:
    """Codec round-trip errors over a set of strategy windows.

    Per-sample figures pool every 50 ms sample of every window; per-window figures take each
    window's worst sample first. Positions in mm, angles in degrees.
    """

    n_windows: int
    n_samples: int
    pelvis_pos_mm: dict[str, float]  # median, p95, max of per-sample |dp| [mm]
    pelvis_rot_deg: dict[str, float]  # same for the pelvis rotation angle [deg]
    waist_deg: dict[str, float]  # same for max over the two waist angles [deg]
    worst_per_window: dict[str, dict[str, float]]  # the same keys, per-window worst

    def to_dict(self) -> dict[str, object]:
        return {
            "n_windows": self.n_windows,
            "n_samples": self.n_samples,
            "pelvis_pos_mm": self.pelvis_pos_mm,
            "pelvis_rot_deg": self.pelvis_rot_deg,
            "waist_deg": self.waist_deg,
            "worst_per_window": self.worst_per_window,
        }


def _stats(x: np.ndarray) -> dict[str, float]:
    return {
        "median": float(np.median(x)),
        "p95": float(np.percentile(x, 95)),
        "max": float(np.max(x)),
    }


def sample_errors(z_true: np.ndarray, z_hat: np.ndarray) -> np.ndarray:
    """Per-sample errors (..., 3) between deviation windows (..., N, 8): pelvis position [m],
    pelvis rotation angle of ``exp(r_hat) exp(r)^T`` [rad], largest waist error [rad]."""
    dp = np.linalg.norm(z_hat[..., :3] - z_true[..., :3], axis=-1)
    dr = rotvec_angle_between(z_hat[..., 3:6], z_true[..., 3:6])
    dw = np.abs(z_hat[..., 6:8] - z_true[..., 6:8]).max(axis=-1)
    return np.stack([dp, dr, dw], axis=-1)


def roundtrip_errors(
    windows: list[np.ndarray], codec: StrategyCodec | None = None
) -> RoundTripErrors:
    """Encode and decode each strategy window (N_i, 8) and report the errors (mm, deg)."""
    codec = codec or StrategyCodec()
    if not windows:
        raise CodecInputError("windows", "no strategy window to measure")
    per_sample, worst = [], []
    for z in windows:
        z_hat = codec.decode(codec.encode(z), len(z))
        e = sample_errors(z, z_hat)  # (N, 3)
        per_sample.append(e)
        worst.append(e.max(axis=0))
    e_all = np.concatenate(per_sample)
    w = np.stack(worst)
    scale = np.array([1e3, np.degrees(1.0), np.degrees(1.0)])
    e_all, w = e_all * scale, w * scale
    return RoundTripErrors(
        n_windows=len(windows),
        n_samples=len(e_all),
        pelvis_pos_mm=_stats(e_all[:, 0]),
        pelvis_rot_deg=_stats(e_all[:, 1]),
        waist_deg=_stats(e_all[:, 2]),
        worst_per_window={
            "pelvis_pos_mm": _stats(w[:, 0]),
            "pelvis_rot_deg": _stats(w[:, 1]),
            "waist_deg": _stats(w[:, 2]),
        },
    )
