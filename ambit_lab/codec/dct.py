"""Truncated orthonormal DCT-II along time: the compression of every trajectory the models see.

A window of N samples (N >= ``n_coeffs``) of D coordinates becomes D x ``n_coeffs``
coefficients: the first ``n_coeffs`` of the orthonormal DCT-II of each coordinate
(``scipy.fft.dct(..., type=2, norm="ortho")``, with the basis written in closed form). The
inverse pads the missing coefficients with zeros and applies the orthonormal DCT-III, which is
the least-squares reconstruction from the kept coefficients. Both directions are one matrix
product with a cached basis, so a batch of K windows decodes in one call (vectorised over any
leading axes).

Layout: coefficients of D coordinates are stored coordinate-major, ``(..., D * n_coeffs)`` with
index ``d * n_coeffs + k`` (coordinate d, frequency k).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ambit_lab.codec.exceptions import CodecInputError

N_COEFFS = 16  # DCT coefficients kept per coordinate (paper Sec. IV-B)


@lru_cache(maxsize=256)
def dct_basis(n_samples: int, n_coeffs: int = N_COEFFS) -> np.ndarray:
    """The first ``n_coeffs`` orthonormal DCT-II basis vectors over ``n_samples`` samples.

    Returns:
        B: (n_coeffs, n_samples), read-only, with orthonormal rows (``B @ B.T = I``); the
        coefficients of a signal x (n_samples,) are ``B @ x`` and ``B.T @ c`` inverts them
        (exactly when ``n_coeffs == n_samples``).
    """
    if n_coeffs < 1 or n_samples < n_coeffs:
        raise CodecInputError(
            "n_samples", f"{n_samples} samples cannot carry {n_coeffs} DCT coefficients"
        )
    # closed form of scipy.fft.dct(np.eye(N), type=2, norm="ortho", axis=0)[:n_coeffs] (the
    # tests check the two agree); written out because importing scipy.fft costs ~0.3 s of the
    # sampler's cold start
    k = np.arange(n_coeffs)[:, None]
    n = np.arange(n_samples)[None, :]
    B = np.sqrt(2.0 / n_samples) * np.cos(np.pi * k * (2 * n + 1) / (2 * n_samples))
    B[0] /= np.sqrt(2.0)
    B.setflags(write=False)
    return B


@dataclass(frozen=True, kw_only=True)
class DctCfg:
    """Truncation of the DCT codec."""

    n_coeffs: int = N_COEFFS  # coefficients kept per coordinate [-]

    def __post_init__(self) -> None:
        if self.n_coeffs < 1:
            raise CodecInputError("n_coeffs", f"must be >= 1, got {self.n_coeffs}")


class DctCodec:
    """Encode (..., N, D) trajectories to (..., D * n_coeffs) coefficients and back."""

    def __init__(self, cfg: DctCfg | None = None) -> None:
        self.cfg = cfg or DctCfg()

    @property
    def n_coeffs(self) -> int:
        return self.cfg.n_coeffs

    def dims(self, n_coords: int) -> int:
        """Number of coefficients of a trajectory of ``n_coords`` coordinates."""
        return n_coords * self.cfg.n_coeffs

    def encode(self, x: np.ndarray) -> np.ndarray:
        """Coefficients (..., D * n_coeffs) of trajectories x (..., N, D) sampled uniformly."""
        x = np.asarray(x, dtype=float)
        if x.ndim < 2:
            raise CodecInputError("x", f"expected (..., N, D), got shape {x.shape}")
        if not np.all(np.isfinite(x)):
            raise CodecInputError("x", "non-finite entries")
        B = dct_basis(x.shape[-2], self.cfg.n_coeffs)
        c = np.einsum("kn,...nd->...dk", B, x)  # (..., D, n_coeffs)
        return c.reshape(*c.shape[:-2], -1)

    def decode(self, c: np.ndarray, n_samples: int, n_coords: int) -> np.ndarray:
        """Trajectories (..., n_samples, n_coords) from coefficients (..., n_coords * n_coeffs).

        Works on numpy arrays of any leading shape; one matrix product with the cached basis.
        """
        c = np.asarray(c, dtype=float)
        if c.shape[-1] != n_coords * self.cfg.n_coeffs:
            raise CodecInputError(
                "c", f"last axis {c.shape[-1]}, expected {n_coords} x {self.cfg.n_coeffs}"
            )
        B = dct_basis(n_samples, self.cfg.n_coeffs)
        cc = c.reshape(*c.shape[:-1], n_coords, self.cfg.n_coeffs)
        # (..., D, k) @ (k, N) -> (..., D, N) -> (..., N, D)
        return np.swapaxes(cc @ B, -1, -2)

    def __repr__(self) -> str:
        return f"DctCodec(n_coeffs={self.cfg.n_coeffs})"
