"""Farthest-point deduplication: known mode counts, its covering guarantees, the threshold."""

from __future__ import annotations

import numpy as np
import pytest

from ambit_lab.oracle import (
    DEDUP_THRESHOLD,
    OracleInputError,
    farthest_point_selection,
    mode_count,
)


def _clusters(n_clusters: int, per: int = 8, spread: float = 0.1, seed: int = 0) -> np.ndarray:
    """Tight clusters (radius ~0.1 unit) whose centres are 10 units apart, in 11-D."""
    rng = np.random.default_rng(seed)
    centres = 10.0 * np.eye(11)[:n_clusters]
    return np.concatenate([c + spread * rng.normal(size=(per, 11)) for c in centres])


def test_five_tight_clusters_give_five_modes() -> None:
    """Five tight clusters far apart give five representatives, one per cluster, and every
    point is assigned to its own cluster's representative."""
    X = _clusters(5)
    sel = farthest_point_selection(X)
    assert sel.mode_count == 5
    cluster = np.arange(len(X)) // 8
    assert sorted(cluster[sel.representatives]) == [0, 1, 2, 3, 4]
    assert np.all(cluster[sel.representatives][sel.assignment] == cluster)


def test_points_within_one_unit_are_one_mode() -> None:
    """Points all within one scale unit of the first collapse to one representative."""
    rng = np.random.default_rng(1)
    v = rng.normal(size=(30, 11))
    X = 0.99 * v / np.linalg.norm(v, axis=1, keepdims=True) * rng.uniform(0, 1, (30, 1))
    X[0] = 0.0
    assert mode_count(X) == 1
    assert farthest_point_selection(X).representatives.tolist() == [0]


def test_empty_set_has_no_modes() -> None:
    """No valid candidates: no representatives, count 0."""
    sel = farthest_point_selection(np.zeros((0, 11)))
    assert sel.mode_count == 0 and len(sel.assignment) == 0


def test_covering_and_separation_guarantees() -> None:
    """Every point lies within the threshold of its representative (and that is its nearest),
    representatives are more than the threshold apart; a smaller threshold never gives fewer
    modes."""
    X = np.random.default_rng(2).uniform(-3.0, 3.0, (200, 3))
    sel = farthest_point_selection(X, threshold=DEDUP_THRESHOLD)
    reps = X[sel.representatives]
    d = np.linalg.norm(X[:, None] - reps[None], axis=-1)  # (M, R)
    np.testing.assert_array_equal(sel.assignment, np.argmin(d, axis=1))
    np.testing.assert_allclose(sel.distance, d.min(axis=1))
    assert sel.distance.max() <= DEDUP_THRESHOLD
    rr = np.linalg.norm(reps[:, None] - reps[None], axis=-1)
    assert rr[np.triu_indices(len(reps), 1)].min() > DEDUP_THRESHOLD
    counts = [mode_count(X, th) for th in (2.0, 1.0, 0.5)]
    assert counts == sorted(counts) and counts[0] < counts[-1]


def test_first_representative_and_bad_arguments() -> None:
    """The selection starts from ``first``; a negative threshold or bad first index is
    refused."""
    X = _clusters(3)
    assert farthest_point_selection(X, first=20).representatives[0] == 20
    with pytest.raises(OracleInputError, match="threshold"):
        farthest_point_selection(X, threshold=-1.0)
    with pytest.raises(OracleInputError, match="first"):
        farthest_point_selection(X, first=len(X))
