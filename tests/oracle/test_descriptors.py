"""Descriptors of executed strategies: definitions per block, scaling, and separation of the
basic recruitment styles (lean, lower, lateral shift, twist)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from ambit_lab.oracle import (
    DESCRIPTOR_NAMES,
    DESCRIPTOR_UNITS,
    N_DESCRIPTORS,
    DescriptorScales,
    OracleInputError,
    descriptor,
    raw_descriptor,
)

T_S = np.linspace(0.0, 3.0, 301)  # 100 Hz episode [s]
P_HOME = np.array([0.0, 0.0, 0.7])  # [m]
COM_HOME = np.array([0.02, 0.0, 0.62])  # [m]


def _episode(
    dp_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
    rot_rad: tuple[float, float, float] = (0.0, 0.0, 0.0),
    waist_rad: tuple[float, float] = (0.0, 0.0),
    dcom_m: tuple[float, float] = (0.0, 0.0),
    start_s: float = 1.0,
    back: bool = False,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A body that moves from home by the given amounts between ``start_s`` and
    ``start_s + 1`` s (and returns home by the end if ``back``)."""
    s = np.clip(T_S - start_s, 0.0, 1.0)
    if back:
        s = np.where(start_s + 1.0 < T_S, np.clip(start_s + 2.0 - T_S, 0.0, 1.0), s)
    T = np.tile(np.eye(4), (len(T_S), 1, 1))
    T[:, :3, 3] = P_HOME + s[:, None] * np.array(dp_m)
    T[:, :3, :3] = [pin.exp3(si * np.array(rot_rad)) for si in s]
    waist = s[:, None] * np.array(waist_rad)
    com = COM_HOME + s[:, None] * np.array([*dcom_m, 0.0])
    return T_S, T, waist, com


def test_names_units_and_scales_align() -> None:
    """Names, units and scales have one entry per descriptor (11); the default scales are the
    paper's 5 cm, 5 deg, 5 deg, 3 cm, 0.25 s."""
    assert len(DESCRIPTOR_NAMES) == len(DESCRIPTOR_UNITS) == N_DESCRIPTORS == 11
    np.testing.assert_allclose(
        DescriptorScales().vector(), [0.05] * 3 + [5.0] * 5 + [0.03] * 2 + [0.25]
    )


def test_each_block_is_its_signed_peak_excursion() -> None:
    """Translation [m], rotation [deg], waist [deg] and horizontal CoM [m] are the signed
    displacements from the first sample where each peaks; onset is t_rec - t_0 [s]."""
    d = raw_descriptor(
        *_episode(
            dp_m=(0.04, -0.02, -0.06),
            rot_rad=(0.0, math.radians(12.0), 0.0),
            waist_rad=(math.radians(10.0), 0.0),
            dcom_m=(0.03, 0.01),
            start_s=0.5,
        )
    )
    np.testing.assert_allclose(d[0:3], [0.04, -0.02, -0.06], atol=1e-12)
    np.testing.assert_allclose(d[3:6], [0.0, 12.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(d[6:8], [10.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(d[8:10], [0.03, 0.01], atol=1e-12)
    # the rotation passes 3 deg first, a quarter of the way (pelvis 2 cm: 27%, waist: 30%)
    assert d[10] == pytest.approx(0.5 + 0.25, abs=0.011)


def test_peak_not_end_state() -> None:
    """A body that goes out and comes back is described by its excursion, not its return."""
    d = raw_descriptor(*_episode(dp_m=(0.0, 0.05, 0.0), back=True))
    np.testing.assert_allclose(d[0:3], [0.0, 0.05, 0.0], atol=1e-12)


def test_no_recruitment_gives_zero_motion_and_full_duration_onset() -> None:
    """A body that never moves has zero displacement blocks and onset = the episode duration
    (t_rec = inf capped), 12 scale units at 3 s."""
    d = descriptor(*_episode())
    np.testing.assert_allclose(d[:10], 0.0, atol=1e-12)
    assert d[10] == pytest.approx(3.0 / 0.25)


def test_recruitment_styles_are_more_than_one_unit_apart() -> None:
    """Lean (8 deg pitch), lower (-6 cm), lateral shift (6 cm) and twist (8 deg waist yaw), all
    started at the same time, are pairwise more than one scale unit apart."""
    d = math.radians(8.0)
    styles = [
        descriptor(*_episode(rot_rad=(0.0, d, 0.0), dp_m=(0.02, 0.0, -0.01), dcom_m=(0.02, 0))),
        descriptor(*_episode(dp_m=(0.0, 0.0, -0.06))),
        descriptor(*_episode(dp_m=(0.0, 0.06, 0.0), dcom_m=(0.0, 0.04))),
        descriptor(*_episode(waist_rad=(d, 0.0))),
    ]
    X = np.array(styles)
    dist = np.linalg.norm(X[:, None] - X[None], axis=-1)
    assert dist[np.triu_indices(4, 1)].min() > 1.0


def test_custom_scales_divide_the_raw_descriptor() -> None:
    """The scaled descriptor is the raw one divided by the block scales."""
    ep = _episode(dp_m=(0.03, 0.0, -0.02), waist_rad=(0.1, -0.05))
    scales = DescriptorScales(pelvis_translation_m=0.1, onset_s=0.5)
    np.testing.assert_allclose(
        descriptor(*ep, scales=scales), raw_descriptor(*ep) / scales.vector()
    )


def test_bad_inputs_name_the_argument() -> None:
    """Mismatched shapes, NaN and non-positive scales raise OracleInputError naming the
    argument."""
    t, T, w, com = _episode()
    with pytest.raises(OracleInputError, match="waist_rad"):
        raw_descriptor(t, T, w[:, :1], com)
    com_nan = com.copy()
    com_nan[3, 0] = math.nan
    with pytest.raises(OracleInputError, match="p_world_com"):
        raw_descriptor(t, T, w, com_nan)
    with pytest.raises(OracleInputError, match="T_world_pelvis"):
        raw_descriptor(t, T[:-1], w, com)
    with pytest.raises(OracleInputError, match="com_m"):
        DescriptorScales(com_m=0.0)
