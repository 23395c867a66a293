"""Waist curves: the chest point by the vectorised pelvis + waist chain equals pinocchio's
forward kinematics."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ambit_lab.model import Robot
from ambit_lab.viz.waist_curves import ChestKinematics


def test_chest_point_equals_pinocchio_forward_kinematics(r1: Robot) -> None:
    """For random pelvis poses and waist angles (batched (2, 3)), the chest point equals the
    last waist joint's placement applied to the shoulder midpoint, by pinocchio; at home it
    sits above the pelvis by the torso's height."""
    ck = ChestKinematics(r1)
    rng = np.random.default_rng(3)
    p = r1.q_home[:3] + rng.normal(scale=0.05, size=(2, 3, 3))
    R = np.array([[pin.exp3(rng.normal(scale=0.3, size=3)) for _ in range(3)] for _ in range(2)])
    w = rng.normal(scale=0.4, size=(2, 3, 2))
    got = ck.chest_points(p, R, w)
    assert got.shape == (2, 3, 3)
    q = r1.q_home.copy()
    for i in range(2):
        for j in range(3):
            q[:3], q[3:7] = p[i, j], pin.Quaternion(R[i, j]).coeffs()
            q[r1.index.waist_q] = w[i, j]
            ref = r1.forward(q).oMi[ck.joint_ids[-1]].act(ck.p_torso_chest_m)
            np.testing.assert_allclose(got[i, j], ref, atol=1e-12)
    home = ck.chest_points(r1.q_home[:3], np.eye(3), r1.q_home[r1.index.waist_q])
    assert 0.2 < home[2] - r1.q_home[2] < 0.3
