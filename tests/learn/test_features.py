"""Strategy-space features of decoded plans."""

from __future__ import annotations

import numpy as np
import pytest

from ambit_lab.learn import FEATURE_NAMES, strategy_features


def test_still_body_has_no_onset_and_zero_peaks() -> None:
    """A plan that stays at home moves nowhere and never recruits."""
    f = strategy_features(np.zeros((2, 30, 8)), 0.05)
    assert set(f) == set(FEATURE_NAMES)
    assert np.all(f["peak_pelvis_translation_m"] == 0) and np.all(np.isnan(f["onset_s"]))


def test_pelvis_drop_ramp() -> None:
    """A pelvis lowered 10 cm over 2 s at constant speed: peak 0.1 m, speed 0.05 m/s, onset
    when the drop passes 2 cm (after t0)."""
    z = np.zeros((1, 41, 8))
    z[0, :, 2] = -np.linspace(0.0, 0.1, 41)
    f = strategy_features(z, 0.05, t0_s=1.0)
    assert f["peak_pelvis_translation_m"][0] == pytest.approx(0.1)
    assert f["peak_pelvis_speed_mps"][0] == pytest.approx(0.05)
    assert f["final_pelvis_height_change_m"][0] == pytest.approx(-0.1)
    assert f["onset_s"][0] == pytest.approx(1.0 + 0.45)
