"""The recruitment strategy: a pelvis pose and waist trajectory over time (paper Sec. III).

A strategy is stored as the deviation of eight body coordinates from the home configuration,
sampled every 50 ms: pelvis position (3) [m, world axes], pelvis rotation vector (3) [rad, world
frame: ``R_world_pelvis = exp(r) @ R_home``] and the two waist angles [rad]. Between samples it
is interpolated by cubic splines, which give poses, twists and waist rates at any time.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike
from scipy.interpolate import CubicSpline

from ambit_lab.tasks.so3 import exp_so3

STRATEGY_DT_S = 0.05  # sample period of a strategy [s]
_FIELDS = ("t_s", "z_dev", "p_world_pelvis_home_m", "R_world_pelvis_home", "waist_home_rad")
N_COORDS = 8  # pelvis position 3 + rotation vector 3 + waist 2


class BodyRef(NamedTuple):
    """Body reference at N times: pelvis poses (N, 4, 4), world twists (N, 6) = (v [m/s],
    omega [rad/s]), waist angles (N, 2) [rad] and rates (N, 2) [rad/s]."""

    T_world_pelvis: np.ndarray
    twist_world: np.ndarray
    waist_rad: np.ndarray
    waist_radps: np.ndarray


def left_jacobian_so3(r: np.ndarray) -> np.ndarray:
    """Left Jacobian (3, 3) of SO(3) at rotation vector r: ``omega_world = J_l(r) @ r_dot``."""
    theta = float(np.linalg.norm(r))
    K = pin.skew(r)
    if theta < 1e-8:
        return np.eye(3) + 0.5 * K
    a = (1.0 - np.cos(theta)) / theta**2
    b = (theta - np.sin(theta)) / theta**3
    return np.eye(3) + a * K + b * (K @ K)


@lru_cache(maxsize=64)
def _natural_spline_operator(n: int) -> np.ndarray:
    """S (n, n): the second derivatives of the natural cubic spline through n samples y on a
    grid of unit spacing are ``S @ y`` (zero at both ends; divide by h^2 for spacing h)."""
    S = np.zeros((n, n))
    if n > 2:
        A = 4.0 * np.eye(n - 2) + np.eye(n - 2, k=1) + np.eye(n - 2, k=-1)
        D = np.zeros((n - 2, n))
        idx = np.arange(n - 2)
        D[idx, idx], D[idx, idx + 1], D[idx, idx + 2] = 6.0, -12.0, 6.0
        S[1:-1] = np.linalg.solve(A, D)
    S.setflags(write=False)
    return S


def natural_spline_coefficients(t_s: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Piecewise-polynomial coefficients (K, 4, N-1, D), highest power first (scipy's PPoly
    layout), of the natural cubic splines through K trajectories z (K, N, D) on the uniform
    grid t_s (N,): what ``CubicSpline(t_s, z[k], axis=0, bc_type="natural")`` fits, for the
    whole batch in two matrix products."""
    h = float(t_s[1] - t_s[0])
    M = np.einsum("mn,knd->kmd", _natural_spline_operator(len(t_s)), z) / h**2  # y''
    dz = np.diff(z, axis=1)
    c = np.empty((len(z), 4, len(t_s) - 1, z.shape[2]))
    c[:, 0] = (M[:, 1:] - M[:, :-1]) / (6.0 * h)
    c[:, 1] = 0.5 * M[:, :-1]
    c[:, 2] = dz / h - h * (2.0 * M[:, :-1] + M[:, 1:]) / 6.0
    c[:, 3] = z[:, :-1]
    return c


@dataclass(frozen=True, eq=False)
class Strategy:
    """A body trajectory as deviations from home at 50 ms.

    Attributes:
        t_s: sample times (N,) [s], uniform at ``STRATEGY_DT_S`` from ``t_s[0]``.
        z_dev: deviations (N, 8): pelvis position [m], pelvis rotation vector [rad], waist [rad].
        p_world_pelvis_home_m: home pelvis position (3,) [m].
        R_world_pelvis_home: home pelvis rotation (3, 3).
        waist_home_rad: home waist angles (2,) [rad].
    """

    t_s: np.ndarray
    z_dev: np.ndarray
    p_world_pelvis_home_m: np.ndarray
    R_world_pelvis_home: np.ndarray
    waist_home_rad: np.ndarray

    def __post_init__(self) -> None:
        t = np.asarray(self.t_s, dtype=float)
        z = np.asarray(self.z_dev, dtype=float)
        if t.ndim != 1 or len(t) < 2 or z.shape != (len(t), N_COORDS):
            raise ValueError(
                f"Strategy: t_s (N,) with N >= 2 and z_dev (N, 8); got {t.shape}, {z.shape}"
            )
        if not np.all(np.isfinite(z)):
            raise ValueError("Strategy: z_dev has non-finite entries")
        if np.any(np.diff(t) <= 0):
            raise ValueError("Strategy: t_s must increase")
        object.__setattr__(self, "t_s", t)
        object.__setattr__(self, "z_dev", z)
        object.__setattr__(self, "_spline", CubicSpline(t, z, axis=0, bc_type="natural"))

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1] - self.t_s[0])

    def coords(self, t_s: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Deviations (N, 8) and their rates (N, 8) at times ``t_s``, held constant outside the
        sampled span."""
        t = np.clip(np.atleast_1d(np.asarray(t_s, dtype=float)), self.t_s[0], self.t_s[-1])
        spline: CubicSpline = self._spline  # type: ignore[attr-defined]
        inside = (np.asarray(t_s) > self.t_s[0]) & (np.asarray(t_s) < self.t_s[-1])
        rates = spline(t, 1) * np.atleast_1d(inside)[:, None]
        return spline(t), rates

    def sample(self, t_s: ArrayLike) -> BodyRef:
        """Body reference (poses, twists, waist) at times ``t_s`` (N,) [s]."""
        z, zd = self.coords(t_s)
        n = len(z)
        T = np.tile(np.eye(4), (n, 1, 1))
        T[:, :3, 3] = self.p_world_pelvis_home_m + z[:, :3]
        T[:, :3, :3] = exp_so3(z[:, 3:6]) @ self.R_world_pelvis_home
        omega = np.array([left_jacobian_so3(z[i, 3:6]) @ zd[i, 3:6] for i in range(n)])
        twist = np.concatenate([zd[:, :3], omega], axis=1)
        return BodyRef(T, twist, self.waist_home_rad + z[:, 6:8], zd[:, 6:8])

    @classmethod
    def batch(
        cls,
        t_s: ArrayLike,
        z_dev: np.ndarray,
        p_world_pelvis_home_m: np.ndarray,
        R_world_pelvis_home: np.ndarray,
        waist_home_rad: np.ndarray,
    ) -> list[Strategy]:
        """K strategies z_dev (K, N, 8) on one time grid t_s (N,), their splines fitted
        together (:func:`natural_spline_coefficients`: the constructor's interpolants, to
        rounding, several times faster); a non-uniform grid goes through the constructor."""
        t = np.asarray(t_s, dtype=float)
        z = np.asarray(z_dev, dtype=float)
        if z.ndim != 3 or z.shape[1:] != (len(t), N_COORDS) or len(t) < 2:
            raise ValueError(f"Strategy.batch: z_dev (K, {len(t)}, 8); got {z.shape}")
        home = (p_world_pelvis_home_m, R_world_pelvis_home, waist_home_rad)
        dt = np.diff(t)
        if not (np.all(dt > 0) and np.allclose(dt, dt[0], rtol=0.0, atol=1e-9)):
            return [cls(t, zk, *home) for zk in z]
        if not np.all(np.isfinite(z)):
            raise ValueError("Strategy.batch: z_dev has non-finite entries")
        out = []
        for zk, ck in zip(z, natural_spline_coefficients(t, z), strict=True):
            s = object.__new__(cls)  # the checks above are the constructor's
            for name, value in zip(_FIELDS, (t, zk, *home), strict=True):
                object.__setattr__(s, name, value)
            object.__setattr__(s, "_spline", CubicSpline.construct_fast(ck, t, axis=0))
            out.append(s)
        return out

    @classmethod
    def from_body_trajectory(
        cls,
        t_s: ArrayLike,
        T_world_pelvis: np.ndarray,
        waist_rad: np.ndarray,
        *,
        p_world_pelvis_home_m: np.ndarray,
        R_world_pelvis_home: np.ndarray,
        waist_home_rad: np.ndarray,
        dt_s: float = STRATEGY_DT_S,
    ) -> Strategy:
        """Resample a body trajectory (poses (M, 4, 4), waist (M, 2) at times (M,)) at ``dt_s``."""
        t = np.asarray(t_s, dtype=float)
        dev = np.zeros((len(t), N_COORDS))
        dev[:, :3] = T_world_pelvis[:, :3, 3] - p_world_pelvis_home_m
        dev[:, 3:6] = [pin.log3(R @ R_world_pelvis_home.T) for R in T_world_pelvis[:, :3, :3]]
        dev[:, 6:8] = waist_rad - waist_home_rad
        grid = t[0] + dt_s * np.arange(int(np.floor((t[-1] - t[0]) / dt_s + 1e-9)) + 1)
        z = np.stack([np.interp(grid, t, dev[:, i]) for i in range(N_COORDS)], axis=1)
        return cls(grid, z, p_world_pelvis_home_m, R_world_pelvis_home, waist_home_rad)

    def to_dict(self) -> dict[str, list]:
        """JSON-ready form (see :meth:`from_dict`)."""
        return {
            "t_s": self.t_s.tolist(),
            "z_dev": self.z_dev.tolist(),
            "p_world_pelvis_home_m": np.asarray(self.p_world_pelvis_home_m).tolist(),
            "R_world_pelvis_home": np.asarray(self.R_world_pelvis_home).tolist(),
            "waist_home_rad": np.asarray(self.waist_home_rad).tolist(),
        }

    @classmethod
    def from_dict(cls, d: dict) -> Strategy:
        """Inverse of :meth:`to_dict`; a missing key raises ``ValueError`` naming it."""
        keys = ("t_s", "z_dev", "p_world_pelvis_home_m", "R_world_pelvis_home", "waist_home_rad")
        missing = [k for k in keys if k not in d]
        if missing:
            raise ValueError(f"strategy: missing field(s) {missing}; expected {list(keys)}")
        return cls(*(np.asarray(d[k], dtype=float) for k in keys))

    def save(self, path: str | Path) -> None:
        """Write the strategy as JSON."""
        Path(path).write_text(json.dumps(self.to_dict()))

    @classmethod
    def load(cls, path: str | Path) -> Strategy:
        """Read a strategy written by :meth:`save`."""
        return cls.from_dict(json.loads(Path(path).read_text()))

    def __repr__(self) -> str:
        peak = np.abs(self.z_dev).max(axis=0)
        return (
            f"Strategy(N={len(self.t_s)}, span=[{self.t_s[0]:.2f}, {self.t_s[-1]:.2f}] s, "
            f"peak |dp|={np.linalg.norm(self.z_dev[:, :3], axis=1).max():.3f} m, "
            f"peak |waist|={peak[6:].max():.3f} rad)"
        )
