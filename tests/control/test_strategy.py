"""The strategy type: interpolation, twists, (de)serialisation; recruitment timing."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from ambit_lab.control import Strategy, anticipation_margin_s, recruitment_onset_s
from ambit_lab.control.strategy import STRATEGY_DT_S


def _strategy(seed: int = 0) -> Strategy:
    rng = np.random.default_rng(seed)
    t = np.arange(0, 3.0 + 1e-9, STRATEGY_DT_S)
    z = np.cumsum(rng.normal(0, 0.004, (len(t), 8)), axis=0)
    z[0] = 0.0
    R_home = pin.exp3(np.array([0.0, 0.05, 0.1]))
    return Strategy(t, z, np.array([0.0, 0.0, 0.67]), R_home, np.array([0.1, -0.2]))


def test_interpolation_passes_through_samples() -> None:
    """At its sample times the strategy returns its samples exactly."""
    s = _strategy()
    ref = s.sample(s.t_s)
    np.testing.assert_allclose(
        ref.T_world_pelvis[:, :3, 3], s.p_world_pelvis_home_m + s.z_dev[:, :3]
    )
    np.testing.assert_allclose(ref.waist_rad, s.waist_home_rad + s.z_dev[:, 6:])
    for k in (0, 7, 40):
        R = ref.T_world_pelvis[k, :3, :3]
        np.testing.assert_allclose(
            pin.log3(R @ s.R_world_pelvis_home.T), s.z_dev[k, 3:6], atol=1e-12
        )


def test_twists_match_finite_differences() -> None:
    """The reference twist is the time derivative of the reference pose (world frame)."""
    s = _strategy(1)
    t = np.array([0.33, 1.27, 2.51])
    h = 1e-6
    ref, plus, minus = s.sample(t), s.sample(t + h), s.sample(t - h)
    v = (plus.T_world_pelvis[:, :3, 3] - minus.T_world_pelvis[:, :3, 3]) / (2 * h)
    np.testing.assert_allclose(ref.twist_world[:, :3], v, atol=1e-6)
    for k in range(len(t)):
        w = pin.log3(plus.T_world_pelvis[k, :3, :3] @ minus.T_world_pelvis[k, :3, :3].T) / (2 * h)
        np.testing.assert_allclose(ref.twist_world[k, 3:], w, atol=1e-6)
    np.testing.assert_allclose(
        ref.waist_radps, (plus.waist_rad - minus.waist_rad) / (2 * h), atol=1e-6
    )


def test_round_trip_and_resampling(tmp_path) -> None:
    """A strategy saved and loaded is the same; resampling a body trajectory at 50 ms keeps it."""
    s = _strategy(2)
    path = tmp_path / "s.json"
    s.save(path)
    back = Strategy.load(path)
    np.testing.assert_array_equal(back.z_dev, s.z_dev)
    fine_t = np.arange(0, 3.0 + 1e-9, 0.01)
    ref = s.sample(fine_t)
    again = Strategy.from_body_trajectory(
        fine_t,
        ref.T_world_pelvis,
        ref.waist_rad,
        p_world_pelvis_home_m=s.p_world_pelvis_home_m,
        R_world_pelvis_home=s.R_world_pelvis_home,
        waist_home_rad=s.waist_home_rad,
    )
    np.testing.assert_allclose(again.t_s, s.t_s, atol=1e-12)
    np.testing.assert_allclose(again.z_dev, s.z_dev, atol=1e-9)


def test_bad_strategy_is_refused() -> None:
    """Wrong shapes, NaN and a missing field are refused with a message saying what is expected."""
    s = _strategy()
    with pytest.raises(ValueError, match=r"z_dev \(N, 8\)"):
        Strategy(
            s.t_s, s.z_dev[:, :7], s.p_world_pelvis_home_m, s.R_world_pelvis_home, s.waist_home_rad
        )
    z = s.z_dev.copy()
    z[3, 2] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        Strategy(s.t_s, z, s.p_world_pelvis_home_m, s.R_world_pelvis_home, s.waist_home_rad)
    d = s.to_dict()
    del d["waist_home_rad"]
    with pytest.raises(ValueError, match="waist_home_rad"):
        Strategy.from_dict(d)


def test_recruitment_onset_and_margin() -> None:
    """t_rec is the first step beyond 2 cm, 3 deg of pelvis rotation or 3 deg of waist."""
    t = np.arange(0, 2.0, 0.01)
    T = np.tile(np.eye(4), (len(t), 1, 1))
    waist = np.zeros((len(t), 2))
    assert recruitment_onset_s(t, T, waist) == math.inf
    T[:, 0, 3] = 0.02 * t  # 2 cm/s: exceeds 2 cm just after t = 1 s
    assert recruitment_onset_s(t, T, waist) == pytest.approx(1.01)
    waist[:, 1] = np.radians(6.0) * t  # 3 deg at t = 0.5 s
    assert recruitment_onset_s(t, T, waist) == pytest.approx(0.51)
    T2 = np.tile(np.eye(4), (len(t), 1, 1))
    T2[:, :3, :3] = [pin.exp3(np.array([0.0, 0.0, np.radians(9.0) * ti])) for ti in t]
    assert recruitment_onset_s(t, T2, np.zeros((len(t), 2))) == pytest.approx(0.34)
    assert anticipation_margin_s(0.7, 0.4) == pytest.approx(0.3)
    assert math.isnan(anticipation_margin_s(math.inf, 0.4))


def test_batch_equals_the_constructor() -> None:
    """Strategy.batch fits K splines together and gives the constructor's strategies (their
    samples and rates at off-grid times, to rounding); its field list is the dataclass's."""
    from dataclasses import fields

    from ambit_lab.control import strategy as strategy_module

    assert tuple(f.name for f in fields(Strategy)) == strategy_module._FIELDS
    rng = np.random.default_rng(3)
    t = 0.5 + 0.05 * np.arange(40)
    z = rng.normal(scale=0.02, size=(4, len(t), 8)).cumsum(axis=1)
    home = (np.array([0.0, 0.0, 0.67]), np.eye(3), np.zeros(2))
    batch = Strategy.batch(t, z, *home)
    ts = np.linspace(0.4, 2.6, 97)
    for zk, s in zip(z, batch, strict=True):
        ref = Strategy(t, zk, *home)
        for a, b in zip(s.coords(ts), ref.coords(ts), strict=True):
            np.testing.assert_allclose(a, b, atol=1e-12)
    with pytest.raises(ValueError, match="z_dev"):
        Strategy.batch(t, z[:, :, :7], *home)
