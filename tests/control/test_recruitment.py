"""Recruitment timing: the vectorised rotation angle equals pinocchio's ``|log3|``, and the
onset is the first sample past a threshold."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
from scipy.spatial.transform import Rotation

from ambit_lab.control.recruitment import REC_PELVIS_ROT_RAD, recruitment_onset_s, rotation_angles


def test_rotation_angles_equal_log3_everywhere() -> None:
    """Random rotations, tiny ones (1e-6 rad) and ones near pi: |log3(R R0^T)| to 1e-9 rad."""
    rng = np.random.default_rng(0)
    axes = rng.normal(size=(200, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    R = np.concatenate(
        [
            Rotation.random(500, random_state=1).as_matrix(),
            Rotation.from_rotvec(1e-6 * axes).as_matrix(),
            Rotation.from_rotvec((math.pi - 1e-6) * axes).as_matrix(),
        ]
    )
    R0 = Rotation.random(random_state=2).as_matrix()
    expected = [np.linalg.norm(pin.log3(r @ R0.T)) for r in R]
    np.testing.assert_allclose(rotation_angles(R, R0), expected, atol=1e-9)


def test_onset_is_the_first_pelvis_rotation_past_three_degrees() -> None:
    """A pelvis that turns about z at 0.1 rad/s (still in place, waist fixed): t_rec is the
    first sample past 3 deg; a pelvis that never moves has none."""
    t = np.linspace(0.0, 2.0, 201)
    T = np.tile(np.eye(4), (len(t), 1, 1))
    T[:, :3, :3] = Rotation.from_rotvec(np.outer(0.1 * t, [0.0, 0.0, 1.0])).as_matrix()
    waist = np.zeros((len(t), 2))
    first = t[np.argmax(0.1 * t > REC_PELVIS_ROT_RAD)]
    assert recruitment_onset_s(t, T, waist) == first
    assert math.isinf(recruitment_onset_s(t, np.tile(np.eye(4), (len(t), 1, 1)), waist))
