"""Minimum-jerk SE(3) interpolation: rest at waypoints, holds, and derivatives that agree with
finite differences of the path."""

from __future__ import annotations

import numpy as np
import pytest

from ambit_lab.tasks.minjerk import minjerk_scaling, minjerk_waypoints
from ambit_lab.tasks.so3 import (
    quat_conj,
    quat_from_rotvec,
    quat_mul,
    quat_to_matrix,
    quat_to_rotvec,
)

H_S = 1e-5  # finite-difference step [s]


def _waypoints() -> dict[str, np.ndarray]:
    q1 = quat_from_rotvec([0.3, -0.5, 0.9])
    q2 = quat_mul(quat_from_rotvec([0.0, 1.2, -0.4]), q1)
    return {
        "wp_t_s": np.array([0.0, 1.0, 2.5, 3.2]),
        "wp_hold_s": np.array([0.2, 0.4, 0.0, 0.5]),
        "wp_p_m": np.array([[0, 0, 0], [0.3, -0.1, 0.2], [0.1, 0.25, -0.1], [0.0, 0.0, 0.4]]),
        "wp_quat_wxyz": np.stack([[1.0, 0, 0, 0], q1, -q2, q2]),  # -q2: same rotation as q2
    }


def test_scaling_endpoints() -> None:
    """The time scaling goes 0 -> 1 with zero first and second derivatives at both ends."""
    s, ds, dds = minjerk_scaling(np.array([0.0, 1.0, -0.5, 1.5]))
    np.testing.assert_allclose(s, [0, 1, 0, 1])
    np.testing.assert_allclose(ds, 0.0, atol=1e-15)
    np.testing.assert_allclose(dds, 0.0, atol=1e-15)


def test_reaches_waypoints_at_rest() -> None:
    """At each arrival the path is on the waypoint with zero velocity and acceleration."""
    wp = _waypoints()
    s = minjerk_waypoints(wp["wp_t_s"], **wp)
    np.testing.assert_allclose(s.p_m, wp["wp_p_m"], atol=1e-15)
    R = quat_to_matrix(s.quat_wxyz)
    np.testing.assert_allclose(R, quat_to_matrix(wp["wp_quat_wxyz"]), atol=1e-12)
    for a in (s.v_mps, s.a_mps2, s.omega_radps, s.alpha_radps2):
        np.testing.assert_allclose(a, 0.0, atol=1e-12)


def test_holds_hold() -> None:
    """During a hold, before the start and after the end the pose is constant and at rest."""
    wp = _waypoints()
    for k, (t0, hold) in enumerate(zip(wp["wp_t_s"], wp["wp_hold_s"], strict=True)):
        t = np.linspace(t0, t0 + hold, 7) if hold > 0 else np.array([t0])
        if k == len(wp["wp_t_s"]) - 1:
            t = np.concatenate([t, [t0 + hold + 3.0]])
        s = minjerk_waypoints(t, **wp)
        np.testing.assert_allclose(s.p_m, np.broadcast_to(wp["wp_p_m"][k], s.p_m.shape))
        assert np.ptp(s.quat_wxyz, axis=0).max() < 1e-15
        assert np.abs(s.v_mps).max() == 0.0 and np.abs(s.omega_radps).max() == 0.0
    s = minjerk_waypoints(np.array([-1.0, -0.1]), **wp)
    np.testing.assert_allclose(s.quat_wxyz, [[1, 0, 0, 0]] * 2)


def test_quaternion_is_continuous() -> None:
    """The sampled quaternion never jumps sign, also across a waypoint given as -q."""
    wp = _waypoints()
    s = minjerk_waypoints(np.linspace(0.0, 4.0, 4001), **wp)
    steps = np.linalg.norm(np.diff(s.quat_wxyz, axis=0), axis=1)
    assert steps.max() < 0.01
    np.testing.assert_allclose(np.linalg.norm(s.quat_wxyz, axis=1), 1.0, atol=1e-12)


@pytest.mark.parametrize("t_s", [0.35, 0.6, 1.5, 1.9, 2.8, 3.0])
def test_derivatives_match_finite_differences(t_s: float) -> None:
    """Velocity, acceleration, angular velocity and angular acceleration match central
    differences of position, velocity, orientation and angular velocity."""
    wp = _waypoints()
    s = minjerk_waypoints(np.array([t_s - H_S, t_s, t_s + H_S]), **wp)
    np.testing.assert_allclose(s.v_mps[1], (s.p_m[2] - s.p_m[0]) / (2 * H_S), atol=1e-8)
    np.testing.assert_allclose(s.a_mps2[1], (s.v_mps[2] - s.v_mps[0]) / (2 * H_S), atol=1e-6)
    # World-frame angular velocity: R(t + h) R(t - h)^T = exp(2 h [omega]).
    dq = quat_mul(s.quat_wxyz[2], quat_conj(s.quat_wxyz[0]))
    np.testing.assert_allclose(s.omega_radps[1], quat_to_rotvec(dq) / (2 * H_S), atol=1e-8)
    d_omega = (s.omega_radps[2] - s.omega_radps[0]) / (2 * H_S)
    np.testing.assert_allclose(s.alpha_radps2[1], d_omega, atol=1e-6)
    assert np.abs(s.v_mps[1]).max() > 1e-3  # inside a segment: it does move


def test_rotvec_round_trip() -> None:
    """quat_from_rotvec and quat_to_rotvec invert each other, small angles included."""
    rng = np.random.default_rng(0)
    r = rng.normal(size=(100, 3)) * np.array([[1.0]] * 50 + [[1e-9]] * 50)
    r = r[np.linalg.norm(r, axis=1) < np.pi]
    np.testing.assert_allclose(quat_to_rotvec(quat_from_rotvec(r)), r, atol=1e-15, rtol=1e-12)
