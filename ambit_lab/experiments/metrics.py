"""Metrics of the experiments (paper Sec. V): bootstrap CIs over episodes, per-sample precision,
P(at least one valid of K), coverage of the oracle's descriptor-space clusters, and MMD^2.

Definitions (each computed per episode; the headline is the mean over episodes with a 95%
bootstrap CI over episodes, :func:`bootstrap_ci`):

- **precision** at a tolerance: the share of an episode's K executed samples that are valid at
  that tolerance (:func:`precision`).
- **P(>=1 valid of K)**: 1 if at least one of the episode's samples is valid at the tolerance,
  else 0 (:func:`hit`).
- **coverage** (:func:`coverage`): the oracle's valid set of the episode is clustered with
  scikit-learn k-means in the scaled descriptor space of :mod:`ambit_lab.oracle.descriptors`,
  k = the episode's mode count (its dedup representatives), clipped to [1, number of valid
  oracle strategies]. Each cluster j has a centroid c_j and a radius r_j (the largest distance
  of its members to c_j). A *valid* model sample d is assigned to its nearest centroid j* and
  counts for it only when ``|d - c_j*| <= r_j* + cut`` (cut = 1.0 scale unit, the dedup
  threshold, by default): a sample far from every cluster covers none. Coverage = the share of
  clusters holding at least one valid sample.
- **MMD^2** (:func:`mmd2_unbiased`): the unbiased estimator of the squared maximum mean
  discrepancy between the episode's executed model samples (all K, valid or not: the model's
  distribution) and the oracle's valid set, with the RBF kernel
  ``k(x, y) = exp(-|x - y|^2 / (2 sigma^2))`` on standardised descriptors; sigma is the median
  heuristic: the median of the pairwise distances over the pooled two samples (distinct pairs).
  Standardisation (:class:`Standardizer`) uses the per-descriptor mean and standard deviation
  of the pooled oracle valid sets of the evaluation episodes (the standard deviation floored at
  :data:`STD_FLOOR`). Undefined (None) with fewer than 2 points on a side.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy import stats
from scipy.spatial.distance import cdist, pdist

from ambit_lab.experiments.exceptions import MetricInputError
from ambit_lab.oracle.dedup import DEDUP_THRESHOLD
from ambit_lab.oracle.structure import kmeans_labels

BootstrapMethod = Literal["BCa", "percentile", "basic"]
STD_FLOOR = 1e-3  # smallest standard deviation a standardiser divides by [descriptor units]


@dataclass(frozen=True, kw_only=True)
class Estimate:
    """A mean over episodes with its confidence interval.

    Attributes:
        mean: the mean over episodes (None when no episode has the figure).
        lo, hi: the CI bounds (None when fewer than 2 episodes, or for no episode).
        n: episodes the mean is over.
        level: confidence level of the interval.
        method: the bootstrap method that produced the interval (``"degenerate"`` when every
            value is equal: then lo = hi = mean).
    """

    mean: float | None
    lo: float | None
    hi: float | None
    n: int
    level: float = 0.95
    method: str = ""

    def to_dict(self) -> dict[str, float | int | str | None]:
        return {
            "mean": self.mean,
            "lo": self.lo,
            "hi": self.hi,
            "n": self.n,
            "level": self.level,
            "method": self.method,
        }

    def fmt(self, digits: int = 2) -> str:
        """``0.52 [0.46, 0.57]``; ``--`` without a mean; the mean alone without an interval."""
        if self.mean is None:
            return "--"
        if self.lo is None or self.hi is None:
            return f"{self.mean:.{digits}f}"
        return f"{self.mean:.{digits}f} [{self.lo:.{digits}f}, {self.hi:.{digits}f}]"


def bootstrap_ci(
    values: np.ndarray | list[float],
    *,
    level: float = 0.95,
    n_resamples: int = 9999,
    method: BootstrapMethod = "BCa",
    seed: int = 0,
    statistic: Callable[..., float] = np.mean,
) -> Estimate:
    """Mean of per-episode values with a bootstrap CI over episodes (``scipy.stats.bootstrap``,
    seeded). Non-finite values (episodes where the figure is undefined) are left out.

    BCa falls back to the percentile interval where BCa is undefined (the jackknife is constant,
    e.g. one distinct value among many), and says so in ``method``.

    Args:
        values: one value per episode.
        level: confidence level.
        n_resamples: bootstrap resamples.
        method: ``BCa`` (default), ``percentile`` or ``basic``.
        seed: seed of the resampling.
        statistic: the statistic (default the mean).
    """
    x = np.asarray(values, dtype=float).ravel()
    x = x[np.isfinite(x)]
    n = len(x)
    if n == 0:
        return Estimate(mean=None, lo=None, hi=None, n=0, level=level, method=method)
    mean = float(statistic(x))
    if n < 2:
        return Estimate(mean=mean, lo=None, hi=None, n=1, level=level, method=method)
    if np.all(x == x[0]):
        return Estimate(mean=mean, lo=mean, hi=mean, n=n, level=level, method="degenerate")
    used = method
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # scipy warns when BCa is degenerate; we fall back
        res = stats.bootstrap(
            (x,),
            statistic,
            confidence_level=level,
            n_resamples=n_resamples,
            method=method,
            random_state=np.random.default_rng(seed),
        )
        lo, hi = float(res.confidence_interval.low), float(res.confidence_interval.high)
        if not (math.isfinite(lo) and math.isfinite(hi)) and method == "BCa":
            used = "percentile"
            res = stats.bootstrap(
                (x,),
                statistic,
                confidence_level=level,
                n_resamples=n_resamples,
                method="percentile",
                random_state=np.random.default_rng(seed),
            )
            lo, hi = float(res.confidence_interval.low), float(res.confidence_interval.high)
    return Estimate(mean=mean, lo=lo, hi=hi, n=n, level=level, method=used)


def _labels(valid: np.ndarray) -> np.ndarray:
    v = np.asarray(valid)
    if v.ndim != 2 or v.dtype != bool:
        raise MetricInputError("valid", f"expected a boolean (K, T) array; got {v.dtype} {v.shape}")
    return v


def precision(valid: np.ndarray) -> np.ndarray:
    """Per-sample precision (T,) of one episode: the share of its K samples valid at each
    tolerance (columns in ``TOLERANCE_NAMES`` order); nan for K = 0.

    Args:
        valid: (K, T) labels of the episode's executed samples.
    """
    v = _labels(valid)
    if len(v) == 0:
        return np.full(v.shape[1], np.nan)
    return v.mean(axis=0)


def hit(valid: np.ndarray) -> np.ndarray:
    """P(>=1 valid of K) of one episode (T,): 1.0 where at least one sample is valid at the
    tolerance, else 0.0 (nan for K = 0)."""
    v = _labels(valid)
    if len(v) == 0:
        return np.full(v.shape[1], np.nan)
    return v.any(axis=0).astype(float)


def _finite_points(name: str, X: np.ndarray) -> np.ndarray:
    X = np.asarray(X, dtype=float)
    if X.ndim != 2:
        raise MetricInputError(name, f"expected (M, D) points; got shape {X.shape}")
    if not np.all(np.isfinite(X)):
        raise MetricInputError(name, "has non-finite entries")
    return X


@dataclass(frozen=True, kw_only=True)
class Clusters:
    """k-means clusters of an oracle valid set: centroids (k, D), radii (k,), labels (M,)."""

    centroids: np.ndarray
    radii: np.ndarray
    labels: np.ndarray

    @property
    def k(self) -> int:
        return len(self.centroids)


def oracle_clusters(X_oracle: np.ndarray, k: int, seed: int = 0) -> Clusters:
    """Cluster an oracle valid set (M, D) into k = clip(k, 1, M) k-means clusters
    (scikit-learn, 10 k-means++ restarts, seeded)."""
    X = _finite_points("X_oracle", X_oracle)
    if len(X) == 0:
        raise MetricInputError("X_oracle", "the oracle valid set is empty")
    k = int(min(max(k, 1), len(np.unique(X, axis=0))))
    labels = kmeans_labels(X, k, seed=seed)
    centroids = np.stack([X[labels == j].mean(axis=0) for j in range(k)])
    radii = np.array(
        [np.linalg.norm(X[labels == j] - centroids[j], axis=1).max() for j in range(k)]
    )
    return Clusters(centroids=centroids, radii=radii, labels=labels)


def covered_clusters(
    clusters: Clusters, X_samples: np.ndarray, cut: float = DEDUP_THRESHOLD
) -> np.ndarray:
    """Which clusters (k,) hold at least one of the samples (S, D): a sample counts for its
    nearest centroid j when its distance is at most ``radii[j] + cut``."""
    X = _finite_points("X_samples", X_samples)
    hit_j = np.zeros(clusters.k, dtype=bool)
    if len(X) == 0:
        return hit_j
    D = cdist(X, clusters.centroids)  # (S, k)
    nearest = np.argmin(D, axis=1)
    ok = D[np.arange(len(X)), nearest] <= clusters.radii[nearest] + cut
    hit_j[nearest[ok]] = True
    return hit_j


def coverage(
    X_oracle: np.ndarray,
    X_valid_samples: np.ndarray,
    k: int,
    *,
    cut: float = DEDUP_THRESHOLD,
    seed: int = 0,
) -> float:
    """Share of the oracle's k-means clusters (k clipped to [1, distinct points]) that hold at
    least one valid model sample (see the module docstring). The inputs are scaled descriptors
    (dimensionless) of the oracle valid set (M, D) and of the *valid* samples (S, D)."""
    clusters = oracle_clusters(X_oracle, k, seed)
    return float(covered_clusters(clusters, X_valid_samples, cut).mean())


@dataclass(frozen=True, kw_only=True)
class Standardizer:
    """Per-dimension affine map ``(x - mean) / std`` (std floored at :data:`STD_FLOOR`)."""

    mean: np.ndarray
    std: np.ndarray

    @classmethod
    def fit(cls, X: np.ndarray) -> Standardizer:
        X = _finite_points("X", X)
        if len(X) == 0:
            raise MetricInputError("X", "cannot fit a standardiser on no point")
        return cls(mean=X.mean(axis=0), std=np.maximum(X.std(axis=0), STD_FLOOR))

    def __call__(self, X: np.ndarray) -> np.ndarray:
        return (np.asarray(X, dtype=float) - self.mean) / self.std


def median_bandwidth(X: np.ndarray, Y: np.ndarray) -> float:
    """Median heuristic: the median distance over distinct pairs of the pooled points; 1.0
    when every pooled point coincides."""
    Z = np.concatenate([_finite_points("X", X), _finite_points("Y", Y)])
    d = pdist(Z)
    med = float(np.median(d)) if len(d) else 0.0
    return med if med > 0.0 else 1.0


def mmd2_unbiased(X: np.ndarray, Y: np.ndarray, bandwidth: float | None = None) -> float | None:
    """Unbiased MMD^2 between samples X (m, D) and Y (n, D) with an RBF kernel:

    ``1/(m(m-1)) sum_{i!=j} k(x_i, x_j) + 1/(n(n-1)) sum_{i!=j} k(y_i, y_j)
    - 2/(mn) sum_{i,j} k(x_i, y_j)``,  ``k(x, y) = exp(-|x - y|^2 / (2 sigma^2))``.

    Can be slightly negative (it is unbiased); None when m < 2 or n < 2.

    Args:
        X, Y: the two samples (already standardised).
        bandwidth: sigma; None for the median heuristic over the pooled samples.
    """
    X = _finite_points("X", X)
    Y = _finite_points("Y", Y)
    m, n = len(X), len(Y)
    if m < 2 or n < 2:
        return None
    if X.shape[1] != Y.shape[1]:
        raise MetricInputError("Y", f"dimension {Y.shape[1]} differs from X's {X.shape[1]}")
    sigma = bandwidth if bandwidth is not None else median_bandwidth(X, Y)
    if not (math.isfinite(sigma) and sigma > 0.0):
        raise MetricInputError("bandwidth", f"must be finite and > 0; got {sigma}")
    g = -0.5 / sigma**2
    Kxx = np.exp(g * cdist(X, X, "sqeuclidean"))
    Kyy = np.exp(g * cdist(Y, Y, "sqeuclidean"))
    Kxy = np.exp(g * cdist(X, Y, "sqeuclidean"))
    xx = (Kxx.sum() - np.trace(Kxx)) / (m * (m - 1))
    yy = (Kyy.sum() - np.trace(Kyy)) / (n * (n - 1))
    return float(xx + yy - 2.0 * Kxy.mean())


__all__ = [
    "STD_FLOOR",
    "BootstrapMethod",
    "Clusters",
    "Estimate",
    "Standardizer",
    "bootstrap_ci",
    "coverage",
    "covered_clusters",
    "hit",
    "median_bandwidth",
    "mmd2_unbiased",
    "oracle_clusters",
    "precision",
]
