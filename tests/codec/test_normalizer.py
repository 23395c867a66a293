"""The normaliser: fit, inverse, storage."""

from __future__ import annotations

import numpy as np

from ambit_lab.codec import Normalizer


def test_normalised_train_data_has_zero_mean_unit_std() -> None:
    """Fitted data comes out centred with unit spread; denormalize inverts normalize."""
    rng = np.random.default_rng(0)
    x = rng.normal(3.0, 2.0, size=(200, 5))
    n = Normalizer.fit(x)
    y = n.normalize(x)
    np.testing.assert_allclose(y.mean(axis=0), 0.0, atol=1e-12)
    np.testing.assert_allclose(y.std(axis=0), 1.0, atol=1e-12)
    np.testing.assert_allclose(n.denormalize(y), x, atol=1e-12)


def test_constant_dimension_stays_finite() -> None:
    """A constant dimension gets the floored std, not a division by zero."""
    n = Normalizer.fit(np.ones((10, 2)))
    assert np.all(np.isfinite(n.normalize(np.array([[1.0, 2.0]]))))


def test_round_trip_through_dict() -> None:
    """Stored as plain lists, reloaded identical."""
    n = Normalizer.fit(np.random.default_rng(1).normal(size=(20, 3)))
    m = Normalizer.from_dict(n.to_dict())
    np.testing.assert_array_equal(m.mean, n.mean)
    np.testing.assert_array_equal(m.std, n.std)
