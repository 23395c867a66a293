"""k-means with k-means++ seeding and restarts (numpy only; scikit-learn is no dependency)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.spatial.distance import cdist

from ambit_lab.oracle.exceptions import OracleInputError


class KMeansResult(NamedTuple):
    """Best clustering over the restarts.

    Attributes:
        labels: cluster of every point (M,), in ``0 .. k-1``.
        centers: cluster centres (k, D).
        inertia: sum of squared distances of the points to their centres.
    """

    labels: np.ndarray
    centers: np.ndarray
    inertia: float


def _seed_plus_plus(X: np.ndarray, k: int, rng: np.random.Generator) -> np.ndarray:
    """k-means++ seeding: each new centre drawn with probability proportional to D^2."""
    centers = [X[rng.integers(len(X))]]
    d2 = np.sum((X - centers[0]) ** 2, axis=1)
    for _ in range(1, k):
        total = d2.sum()
        i = rng.choice(len(X), p=d2 / total) if total > 0 else rng.integers(len(X))
        centers.append(X[i])
        d2 = np.minimum(d2, np.sum((X - X[i]) ** 2, axis=1))
    return np.array(centers)


def kmeans(
    X: np.ndarray, k: int, seed: int = 0, n_init: int = 10, max_iter: int = 300, tol: float = 1e-10
) -> KMeansResult:
    """Lloyd's k-means from ``n_init`` k-means++ seedings; keep the lowest inertia.

    Args:
        X: points (M, D), M >= k.
        k: number of clusters >= 1.
        seed: seed of the random generator (results are deterministic given it).
        n_init: restarts.
        max_iter: Lloyd iterations per restart at most.
        tol: stop a restart when no centre moves by more than this (squared distance).

    Returns:
        The best clustering. An empty cluster keeps its previous centre.
    """
    X = np.asarray(X, dtype=float)
    if X.ndim != 2 or not np.all(np.isfinite(X)):
        raise OracleInputError("X", f"expected finite (M, D) points; got shape {X.shape}")
    if not 1 <= k <= len(X):
        raise OracleInputError("k", f"must lie in [1, M = {len(X)}]; got {k}")
    rng = np.random.default_rng(seed)
    best: KMeansResult | None = None
    for _ in range(max(1, n_init)):
        C = _seed_plus_plus(X, k, rng)
        for _ in range(max_iter):
            labels = np.argmin(cdist(X, C, "sqeuclidean"), axis=1)
            C_new = C.copy()
            for j in range(k):
                members = labels == j
                if members.any():
                    C_new[j] = X[members].mean(axis=0)
            moved = float(np.max(np.sum((C_new - C) ** 2, axis=1)))
            C = C_new
            if moved <= tol:
                break
        d2 = cdist(X, C, "sqeuclidean")
        labels = np.argmin(d2, axis=1)
        inertia = float(d2[np.arange(len(X)), labels].sum())
        if best is None or inertia < best.inertia:
            best = KMeansResult(labels, C, inertia)
    assert best is not None
    return best
