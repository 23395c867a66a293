"""The truncated orthonormal DCT: basis, round trip, batching."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.fft

from ambit_lab.codec import CodecInputError, DctCfg, DctCodec, dct_basis


@pytest.mark.parametrize("n", [16, 21, 81, 117])
def test_basis_is_orthonormal(n: int) -> None:
    """The kept DCT-II basis vectors are orthonormal (B B^T = I), for any window length."""
    B = dct_basis(n, 16)
    np.testing.assert_allclose(B @ B.T, np.eye(16), atol=1e-12)


def test_basis_matches_scipy_orthonormal_dct() -> None:
    """The closed-form basis is scipy.fft's orthonormal DCT-II, truncated."""
    for n in (16, 40, 117):
        ref = scipy.fft.dct(np.eye(n), type=2, norm="ortho", axis=0)[:16]
        np.testing.assert_allclose(dct_basis(n, 16), ref, atol=1e-12)


def test_encode_equals_scipy_dct_per_coordinate() -> None:
    """Coefficients are coordinate-major: index d * 16 + k is frequency k of coordinate d."""
    rng = np.random.default_rng(0)
    x = rng.normal(size=(50, 3))
    c = DctCodec().encode(x)
    ref = scipy.fft.dct(x, type=2, norm="ortho", axis=0)[:16].T.reshape(-1)
    np.testing.assert_allclose(c, ref, atol=1e-12)


def test_round_trip_is_exact_for_band_limited_signals() -> None:
    """A signal made of the first 16 cosines decodes back exactly."""
    rng = np.random.default_rng(1)
    codec = DctCodec()
    B = dct_basis(60, 16)
    x = (rng.normal(size=(2, 16)) @ B).T  # (60, 2)
    np.testing.assert_allclose(codec.decode(codec.encode(x), 60, 2), x, atol=1e-12)


def test_batched_decode_equals_one_at_a_time() -> None:
    """Decoding a batch (K, D * 16) is the same as decoding each row."""
    rng = np.random.default_rng(2)
    codec = DctCodec()
    c = rng.normal(size=(5, 8 * 16))
    batch = codec.decode(c, 30, 8)
    assert batch.shape == (5, 30, 8)
    for k in range(5):
        np.testing.assert_allclose(batch[k], codec.decode(c[k], 30, 8), atol=1e-12)


def test_too_short_window_is_refused() -> None:
    """A window of fewer samples than coefficients cannot be encoded."""
    with pytest.raises(CodecInputError, match="n_samples"):
        DctCodec(DctCfg(n_coeffs=16)).encode(np.zeros((10, 8)))
