"""Minimum-jerk interpolation of SE(3) waypoints, with holds.

Each waypoint k has an arrival time ``t_s[k]`` and a hold ``hold_s[k]``: the path reaches the
waypoint at ``t_s[k]``, rests there until ``t_s[k] + hold_s[k]``, then moves to waypoint k+1 on a
rest-to-rest minimum-jerk segment arriving at ``t_s[k+1]``. Before the first waypoint and after
the last one the path rests. Velocities and accelerations are zero at every waypoint.

Segment k uses the time scaling ``s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5``, ``tau`` in [0, 1]:

- position: ``p = p_k + s (p_{k+1} - p_k)`` (a straight line);
- orientation: ``q = exp(s phi_k) ⊗ q_k`` with ``phi_k = log(q_{k+1} ⊗ q_k^-1)``, the world-frame
  rotation vector of the step (slerp on the short arc, with min-jerk timing). The angular velocity
  and acceleration, in the same (world) frame in which the step is applied, are ``ds phi_k`` and
  ``dds phi_k``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from ambit_lab.tasks.so3 import FloatArray, quat_conj, quat_from_rotvec, quat_mul, quat_to_rotvec


class PoseSample(NamedTuple):
    """A path sampled at N times; vectors in the frame the waypoints are given in."""

    p_m: FloatArray  # (N, 3) position [m]
    v_mps: FloatArray  # (N, 3) linear velocity [m/s]
    a_mps2: FloatArray  # (N, 3) linear acceleration [m/s^2]
    quat_wxyz: FloatArray  # (N, 4) orientation, unit quaternion (w, x, y, z)
    omega_radps: FloatArray  # (N, 3) angular velocity [rad/s]
    alpha_radps2: FloatArray  # (N, 3) angular acceleration [rad/s^2]


def minjerk_scaling(tau: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Minimum-jerk time scaling and its derivatives in normalised time.

    Args:
        tau: normalised times (N,); values outside [0, 1] are clamped (rest before and after).

    Returns:
        ``(s, ds_dtau, d2s_dtau2)``, each (N,): s goes 0 -> 1 with zero slope and curvature at both
        ends.
    """
    tau = np.clip(np.asarray(tau, dtype=np.float64), 0.0, 1.0)
    s = tau**3 * (10.0 + tau * (-15.0 + 6.0 * tau))
    ds = 30.0 * tau**2 * (1.0 - tau) ** 2
    dds = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau)
    return s, ds, dds


def minjerk_waypoints(
    t_s: ArrayLike,
    *,
    wp_t_s: ArrayLike,
    wp_hold_s: ArrayLike,
    wp_p_m: ArrayLike,
    wp_quat_wxyz: ArrayLike,
) -> PoseSample:
    """Sample a minimum-jerk SE(3) path through waypoints at arbitrary times.

    Args:
        t_s: query times (N,) [s], any order; times outside the waypoints' span rest.
        wp_t_s: waypoint arrival times (K,) [s]; ``wp_t_s[k] + wp_hold_s[k] < wp_t_s[k+1]``.
        wp_hold_s: hold after each arrival (K,) [s], >= 0.
        wp_p_m: waypoint positions (K, 3) [m].
        wp_quat_wxyz: waypoint orientations (K, 4), unit quaternions (w, x, y, z).

    Returns:
        The path at ``t_s``; ``omega`` and ``alpha`` are in the frame in which the waypoint
        orientations are left-multiplied (the world frame for world-frame offsets).
    """
    t = np.atleast_1d(np.asarray(t_s, dtype=np.float64))
    arrive = np.asarray(wp_t_s, dtype=np.float64)
    depart = arrive + np.asarray(wp_hold_s, dtype=np.float64)
    p = np.asarray(wp_p_m, dtype=np.float64).reshape(-1, 3)
    q = np.array(wp_quat_wxyz, dtype=np.float64).reshape(-1, 4)
    K = len(arrive)
    if K == 0:
        raise ValueError("minjerk_waypoints needs at least one waypoint")
    for j in range(1, K):  # same hemisphere as the previous one: segments end exactly on q[j]
        if np.dot(q[j], q[j - 1]) < 0.0:
            q[j] = -q[j]

    # Segment k runs from depart[k] to arrive[k+1]; a pseudo-segment K-1 rests at the last one.
    nxt = np.minimum(np.arange(K) + 1, K - 1)
    seg_dt = np.where(np.arange(K) < K - 1, arrive[nxt] - depart, 1.0)  # (K,) [s]
    dp = p[nxt] - p  # (K, 3) [m]
    phi = quat_to_rotvec(quat_mul(q[nxt], quat_conj(q)))  # (K, 3) [rad], world-frame step

    k = np.clip(np.searchsorted(depart, t, side="right") - 1, 0, K - 1)  # (N,)
    dt = seg_dt[k]
    s, ds, dds = minjerk_scaling((t - depart[k]) / dt)
    ds = ds / dt  # [1/s]
    dds = dds / dt**2  # [1/s^2]

    return PoseSample(
        p_m=p[k] + s[:, None] * dp[k],
        v_mps=ds[:, None] * dp[k],
        a_mps2=dds[:, None] * dp[k],
        quat_wxyz=quat_mul(quat_from_rotvec(s[:, None] * phi[k]), q[k]),
        omega_radps=ds[:, None] * phi[k],
        alpha_radps2=dds[:, None] * phi[k],
    )
