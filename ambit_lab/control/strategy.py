"""The recruitment strategy: a pelvis pose and waist trajectory over time (paper Sec. III).

A strategy is stored as the deviation of eight body coordinates from the home configuration,
sampled every 50 ms: pelvis position (3) [m, world axes], pelvis rotation vector (3) [rad, world
frame: ``R_world_pelvis = exp(r) @ R_home``] and the two waist angles [rad]. Between samples it
is interpolated by cubic splines, which give poses, twists and waist rates at any time.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike
from scipy.interpolate import CubicSpline

from ambit_lab.tasks.so3 import exp_so3

STRATEGY_DT_S = 0.05  # sample period of a strategy [s]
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
