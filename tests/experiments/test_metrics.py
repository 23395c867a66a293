"""Metrics of E1/E2: bootstrap CIs, precision and hits, coverage of oracle clusters, MMD^2."""

from __future__ import annotations

import numpy as np
import pytest

from ambit_lab.experiments.exceptions import MetricInputError
from ambit_lab.experiments.metrics import (
    Standardizer,
    bootstrap_ci,
    coverage,
    hit,
    median_bandwidth,
    mmd2_unbiased,
    oracle_clusters,
    precision,
)


def test_bootstrap_ci_covers_the_true_mean_at_its_nominal_rate() -> None:
    """Over 200 samples of 40 draws from an exponential law (mean 1), the 95% BCa interval
    holds the true mean in 90-99% of the repetitions."""
    rng = np.random.default_rng(0)
    inside = 0
    for rep in range(200):
        est = bootstrap_ci(rng.exponential(1.0, 40), n_resamples=999, seed=rep)
        assert est.lo is not None and est.hi is not None
        inside += est.lo <= 1.0 <= est.hi
    assert 0.90 <= inside / 200 <= 0.99


def test_bootstrap_ci_edge_cases() -> None:
    """No value: no mean; one value: a mean without an interval; equal values: a zero-width
    interval; non-finite values are left out; the interval is reproducible for a seed."""
    assert bootstrap_ci([]).mean is None
    one = bootstrap_ci([0.3])
    assert one.mean == 0.3 and one.lo is None and one.fmt() == "0.30"
    same = bootstrap_ci([1.0, 1.0, 1.0])
    assert (same.lo, same.hi, same.method) == (1.0, 1.0, "degenerate")
    est = bootstrap_ci([0.0, 1.0, np.nan, 1.0, 0.0, 1.0], n_resamples=500)
    assert est.n == 5 and est.mean == pytest.approx(0.6)
    assert est == bootstrap_ci([0.0, 1.0, np.nan, 1.0, 0.0, 1.0], n_resamples=500)
    assert est.lo is not None and est.hi is not None and est.lo <= 0.6 <= est.hi
    assert est.fmt().startswith("0.60 [")


def test_precision_and_hit_on_built_labels() -> None:
    """Precision is the share of valid samples per tolerance, P(>=1 valid) is 1 where any
    sample is valid."""
    valid = np.array(
        [[False, True, True], [False, False, True], [False, True, True], [False, False, False]]
    )
    assert precision(valid) == pytest.approx([0.0, 0.5, 0.75])
    assert hit(valid).tolist() == [0.0, 1.0, 1.0]
    assert np.isnan(precision(np.zeros((0, 3), dtype=bool))).all()
    with pytest.raises(MetricInputError, match="valid"):
        precision(np.zeros((3, 3)))


def _three_clusters(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    centres = np.array([[0.0, 0.0], [10.0, 0.0], [0.0, 10.0]])
    X = np.concatenate([c + 0.3 * rng.normal(size=(20, 2)) for c in centres])
    return X, centres


def test_coverage_on_three_known_clusters() -> None:
    """Samples in two of three well-separated clusters cover 2/3; a sample far from every
    cluster covers none; one per cluster covers all."""
    rng = np.random.default_rng(1)
    X, centres = _three_clusters(rng)
    assert oracle_clusters(X, 3).k == 3
    near_two = np.array([[0.1, 0.2], [9.8, -0.1], [10.2, 0.3]])
    assert coverage(X, near_two, 3) == pytest.approx(2 / 3)
    assert coverage(X, np.array([[5.0, 5.0], [30.0, 30.0]]), 3) == 0.0
    assert coverage(X, centres, 3) == 1.0
    assert coverage(X, np.zeros((0, 2)), 3) == 0.0
    # k above the number of distinct points is clipped
    assert oracle_clusters(X[:2], 5).k == 2


def test_mmd2_near_zero_for_one_law_positive_for_a_shift() -> None:
    """Two samples of one Gaussian give |MMD^2| < 0.02; a one-sigma shift gives > 0.1; the
    estimator is undefined for one point."""
    rng = np.random.default_rng(2)
    X, Y = rng.normal(size=(200, 5)), rng.normal(size=(200, 5))
    assert abs(mmd2_unbiased(X, Y) or 0.0) < 0.02
    shifted = mmd2_unbiased(X, Y + 1.0)
    assert shifted is not None and shifted > 0.1
    assert mmd2_unbiased(X[:1], Y) is None
    assert median_bandwidth(np.zeros((2, 3)), np.zeros((2, 3))) == 1.0


def test_standardizer_floors_the_std() -> None:
    """A constant descriptor is divided by the floor, not by zero."""
    X = np.array([[0.0, 1.0], [2.0, 1.0]])
    s = Standardizer.fit(X)
    assert np.all(np.isfinite(s(X)))
    assert s(X)[:, 0] == pytest.approx([-1.0, 1.0])
