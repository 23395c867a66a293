"""Structure statistics of E0: TwoNN intrinsic dimension, k-means and the k = 2 silhouette."""

from __future__ import annotations

import numpy as np
import pytest

from ambit_lab.oracle import OracleInputError, kmeans_labels, silhouette_k2, twonn_dimension


def _torus_4d_in_20d(m: int = 2000, seed: int = 0) -> np.ndarray:
    """A flat 4-torus (cos, sin of four angles: a nonlinear embedding, no boundary), rotated
    into 20-D and warped by a monotone nonlinearity."""
    rng = np.random.default_rng(seed)
    th = rng.uniform(0.0, 2.0 * np.pi, (m, 4))
    Q, _ = np.linalg.qr(rng.normal(size=(20, 8)))
    X = np.concatenate([np.cos(th), np.sin(th)], axis=1) @ Q.T
    return np.tanh(1.5 * X) + 0.1 * X**2


def test_twonn_recovers_a_4d_manifold_in_20d() -> None:
    """2000 points on a 4-D manifold embedded nonlinearly in 20-D give d within 10% of 4."""
    assert twonn_dimension(_torus_4d_in_20d()) == pytest.approx(4.0, rel=0.1)


def test_twonn_on_a_plane_is_two() -> None:
    """A 2-D square rotated into 10-D gives d within 10% of 2."""
    rng = np.random.default_rng(1)
    Q, _ = np.linalg.qr(rng.normal(size=(10, 2)))
    assert twonn_dimension(rng.uniform(size=(2000, 2)) @ Q.T) == pytest.approx(2.0, rel=0.1)


def test_twonn_merges_duplicates_and_refuses_too_few_points() -> None:
    """Duplicated points (r1 = 0) are merged and do not change the estimate; fewer than three
    distinct points are refused."""
    X = np.random.default_rng(2).uniform(size=(500, 3))
    d = twonn_dimension(X)
    assert np.isfinite(d)
    assert twonn_dimension(np.concatenate([X, X[:100]])) == pytest.approx(d)
    with pytest.raises(OracleInputError, match="3 distinct"):
        twonn_dimension(np.array([[0.0, 0.0], [1.0, 1.0], [1.0, 1.0]]))


def _blobs(seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.concatenate([rng.normal(size=(150, 5)), rng.normal(size=(150, 5)) + 10.0])


def test_kmeans_separates_two_blobs() -> None:
    """k-means (scikit-learn) with k = 2 puts each of two far-apart blobs in its own cluster;
    k outside [1, M] is refused."""
    labels = kmeans_labels(_blobs(), 2, seed=0)
    assert len(set(labels[:150])) == 1 and len(set(labels[150:])) == 1
    assert labels[0] != labels[-1]
    with pytest.raises(OracleInputError, match="k"):
        kmeans_labels(_blobs()[:3], 4)


def test_silhouette_high_for_blobs_low_for_a_cube() -> None:
    """Two well-separated blobs score > 0.7; a uniform cube < 0.4."""
    assert silhouette_k2(_blobs(), seed=0) > 0.7
    cube = np.random.default_rng(3).uniform(size=(800, 3))
    assert silhouette_k2(cube, seed=0) < 0.4


def test_silhouette_matches_the_definition() -> None:
    """On a small set the chunked silhouette equals a point-by-point evaluation of the
    definition for the same clustering, and is deterministic given the seed."""
    X = np.random.default_rng(4).normal(size=(60, 4))
    labels = kmeans_labels(X, 2, seed=7)
    D = np.linalg.norm(X[:, None] - X[None], axis=-1)
    s = []
    for i in range(len(X)):
        own = (labels == labels[i]) & (np.arange(len(X)) != i)
        a = D[i, own].mean() if own.any() else 0.0
        b = D[i, labels != labels[i]].mean()
        s.append((b - a) / max(a, b) if own.any() else 0.0)
    assert silhouette_k2(X, seed=7) == pytest.approx(float(np.mean(s)))
    assert silhouette_k2(X, seed=7) == silhouette_k2(X, seed=7)


def test_silhouette_subsample_and_degenerate_input() -> None:
    """A subsample gives nearly the same score; a single distinct point is refused."""
    X = _blobs()
    assert silhouette_k2(X, sample_size=100) == pytest.approx(silhouette_k2(X), abs=0.05)
    with pytest.raises(OracleInputError, match="2 distinct"):
        silhouette_k2(np.ones((10, 3)))
