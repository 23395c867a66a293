"""Structure of the valid set in descriptor space (paper E0): intrinsic dimension and cluster
strength.

- :func:`twonn_dimension`: the TwoNN estimator of Facco et al. (2017). For each point the ratio
  ``mu = r2 / r1`` of the distances to its second and first nearest neighbours follows a Pareto
  law ``F(mu) = 1 - mu^(-d)``; so ``-log(1 - F(mu)) = d log(mu)``, a line through the origin
  fitted by least squares to the empirical CDF ``F(mu_(i)) = i / M`` after discarding the 10%
  largest ratios (as Facco et al. do).
- :func:`silhouette_k2`: the mean silhouette of the best k-means clustering with k = 2
  (the paper reports 0.33: weak cluster structure); k-means and the silhouette are
  scikit-learn's (``KMeans`` with k-means++ seeding and restarts, ``silhouette_score``).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree
from sklearn.cluster import KMeans
from sklearn.metrics import silhouette_score

from ambit_lab.oracle.exceptions import OracleInputError


def _points(X: np.ndarray) -> np.ndarray:
    X = np.asarray(X, dtype=float)
    if X.ndim != 2 or not np.all(np.isfinite(X)):
        raise OracleInputError("X", f"expected finite (M, D) points; got shape {X.shape}")
    return X


def twonn_dimension(X: np.ndarray, discard_fraction: float = 0.1) -> float:
    """Intrinsic dimension of points ``X`` by TwoNN (Facco et al. 2017).

    Duplicate points (zero nearest-neighbour distance) are merged first: the estimator needs
    ``r1 > 0``.

    Args:
        X: points (M, D); at least 3 distinct ones.
        discard_fraction: share of the largest ratios ``mu`` left out of the fit, in [0, 1).

    Returns:
        The estimated dimension d (a float; no rounding).

    Raises:
        OracleInputError: on fewer than 3 distinct points, or when every ratio is 1 (a regular
            lattice, where the estimator is undefined).
    """
    X = np.unique(_points(X), axis=0)
    if len(X) < 3:
        raise OracleInputError("X", f"TwoNN needs at least 3 distinct points; got {len(X)}")
    if not 0.0 <= discard_fraction < 1.0:
        raise OracleInputError("discard_fraction", f"must lie in [0, 1); got {discard_fraction}")
    dist, _ = cKDTree(X).query(X, k=3)  # (M, 3): self, first and second neighbours
    mu = np.sort(dist[:, 2] / dist[:, 1])
    m = len(mu)
    keep = max(1, int(np.floor(m * (1.0 - discard_fraction))))
    keep = min(keep, m - 1)  # F = 1 at the last point: -log(0)
    x = np.log(mu[:keep])
    y = -np.log(1.0 - np.arange(1, keep + 1) / m)
    xx = float(x @ x)
    if xx <= 0.0:
        raise OracleInputError("X", "TwoNN undefined: every point's two neighbours are equidistant")
    return float(x @ y) / xx


def kmeans_labels(X: np.ndarray, k: int, seed: int = 0, n_init: int = 10) -> np.ndarray:
    """Cluster labels (M,) in ``0 .. k-1`` of the best of ``n_init`` k-means++ restarts of
    scikit-learn's ``KMeans`` (deterministic given ``seed``).

    Raises:
        OracleInputError: on non-finite points or k outside [1, M].
    """
    X = _points(X)
    if not 1 <= k <= len(X):
        raise OracleInputError("k", f"must lie in [1, M = {len(X)}]; got {k}")
    km = KMeans(n_clusters=k, n_init=max(1, n_init), random_state=seed)
    return km.fit_predict(X).astype(int)


def silhouette_k2(
    X: np.ndarray, seed: int = 0, n_init: int = 10, sample_size: int | None = None
) -> float:
    """Mean silhouette of the best 2-means clustering of ``X``.

    The silhouette of a point is ``(b - a) / max(a, b)`` with ``a`` its mean distance to the
    other points of its cluster and ``b`` its mean distance to the other cluster; 0 for a point
    alone in its cluster. Near 1: two well-separated blobs; near 0: no cluster structure.

    Args:
        X: points (M, D); at least 2 distinct ones.
        seed: seed of k-means (and of the subsample).
        n_init: k-means restarts.
        sample_size: if set and smaller than M, score a random subsample of this many points
            (distances cost O(M^2); clustering still uses every point).

    Raises:
        OracleInputError: on fewer than 2 distinct points.
    """
    X = _points(X)
    if len(X) < 2 or len(np.unique(X, axis=0)) < 2:
        raise OracleInputError("X", "silhouette needs at least 2 distinct points")
    labels = kmeans_labels(X, 2, seed=seed, n_init=n_init)
    if len(np.unique(labels)) < 2:  # every point at one centre: no second cluster to compare
        return 0.0
    if sample_size is not None and sample_size < len(X):
        idx = np.random.default_rng(seed).choice(len(X), size=sample_size, replace=False)
        X, labels = X[idx], labels[idx]
        if len(np.unique(labels)) < 2:
            return 0.0
    return float(silhouette_score(X, labels))
