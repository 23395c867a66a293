"""Kinematic helpers of the robot object: Jacobians, frames, CoM, support polygon, conversions."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from ambit_lab.model import Robot, UnknownFrameError
from ambit_lab.model.checks import random_qpos
from ambit_lab.model.indexing import qvel_from_v_pin, v_pin_from_qvel
from ambit_lab.model.support import signed_margin


@pytest.mark.parametrize("frame", ["left_hand", "right_hand", "left_sole_0"])
def test_frame_jacobian_matches_finite_differences(r1: Robot, frame: str) -> None:
    """The world-aligned frame Jacobian predicts the frame's motion under a small velocity."""
    rng = np.random.default_rng(3)
    q = r1.q_from_qpos(random_qpos(r1, rng, margin_rad=0.1))
    J = r1.frame_jacobian(q, frame)
    T0 = r1.T_world_frame(q, frame)
    h = 1e-6
    for _ in range(5):
        v = rng.normal(size=r1.nv)
        T1 = r1.T_world_frame(pin.integrate(r1.pin_model, q, v * h), frame)
        dp = (T1[:3, 3] - T0[:3, 3]) / h
        dR = pin.log3(T1[:3, :3] @ T0[:3, :3].T) / h
        np.testing.assert_allclose(np.concatenate([dp, dR]), J @ v, atol=1e-4)


def test_velocity_conversion_matches_mujoco_integration(r1: Robot) -> None:
    """A pinocchio velocity converted to MuJoCo qvel moves both models to the same pose, to first
    order (MuJoCo integrates the free joint's translation in the world frame, pinocchio along a
    screw, so they differ by O(dt^2))."""
    rng = np.random.default_rng(4)
    qpos = random_qpos(r1, rng)
    q = r1.q_from_qpos(qpos)
    v = rng.normal(size=r1.nv)
    dt = 1e-5
    qvel = qvel_from_v_pin(r1.index, q, v)
    qpos1 = qpos.copy()
    mujoco.mj_integratePos(r1.mj_model, qpos1, qvel, dt)
    q1 = pin.integrate(r1.pin_model, q, v * dt)
    np.testing.assert_allclose(r1.q_from_qpos(qpos1), q1, atol=1e-9)
    np.testing.assert_allclose(v_pin_from_qvel(r1.index, qpos, qvel), v, atol=1e-12)
    np.testing.assert_allclose(r1.qpos_from_q(q), qpos, atol=1e-15)


def test_unknown_frame_lists_frames(r1: Robot) -> None:
    """Asking for a frame that does not exist names the frames that do."""
    with pytest.raises(UnknownFrameError, match=r"left_hand.*right_hand"):
        r1.frame_id("left_palm")


def test_com_matches_mujoco(robot: Robot) -> None:
    """pinocchio's CoM equals MuJoCo's subtree CoM of the whole robot at random poses."""
    rng = np.random.default_rng(5)
    for _ in range(5):
        qpos = random_qpos(robot, rng)
        data = robot.mj_data(qpos)
        np.testing.assert_allclose(
            robot.p_world_com(robot.q_from_qpos(qpos)), data.subtree_com[1], atol=1e-12
        )


def test_support_polygon_at_home(robot: Robot) -> None:
    """At home the support polygon is the hull of the 8 sole corners and holds the CoM."""
    q = robot.q_home
    hull = robot.support_polygon(q)
    assert 4 <= len(hull) <= 8
    corners = robot.sole_corners_world(q)[:, :2]
    assert all(signed_margin(c, hull) > -1e-12 for c in corners)
    assert signed_margin(robot.p_world_com(q)[:2], hull) > 0.05


def test_read_only_home(r1: Robot) -> None:
    """The home configuration cannot be mutated by accident."""
    with pytest.raises(ValueError):
        r1.q_home[0] = 1.0
