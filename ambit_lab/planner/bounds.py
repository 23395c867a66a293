"""Test-time constraints as rows of the diff-IK QP (for B1, and optionally for the planner's
tracker).

Each :class:`~ambit_lab.planner.LinearBound` ``a . x <= b`` on a body quantity becomes one row
of the diff-IK QP on the reduced velocities (:class:`~ambit_lab.control.wbik.ExtraRows`):

- pelvis position ``p`` [m]: ``a . v <= min(room / dt, sqrt(2 a_stop room))`` with
  ``room = b - a . p`` (``a`` normalised): the speed from which the pelvis can still stop
  before the bound at the QP's braking deceleration, as the QP's own fence does;
- pelvis z-axis ``z_p``: ``d(a . z_p)/dt = (z_p x a) . omega <= (b - a . z_p) / dt``;
- waist angles ``w`` [rad]: ``a . w_rate <= (b - a . w) / dt``.

A state already beyond a bound may only move back toward it (the room is clipped at zero).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import pinocchio as pin

from ambit_lab.control.config import WbikCfg
from ambit_lab.control.speed_polytope import inner_scale
from ambit_lab.control.wbik import N_X, ExtraRows
from ambit_lab.planner.constraints import ConstraintSet, LinearBound

NO_LOWER = -1e9


def bound_rows(
    bounds: Sequence[LinearBound], waist_q: np.ndarray, wbik: WbikCfg | None = None
) -> ExtraRows:
    """The diff-IK rows (see the module docstring) of linear bounds on the body."""
    cfg = wbik or WbikCfg()
    a_stop = 0.5 * inner_scale() * cfg.a_pelvis_max_mps2  # the QP fence's braking [m/s^2]
    rows = list(bounds)

    def extra_rows(q: np.ndarray, dt_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        A = np.zeros((len(rows), N_X))
        hi = np.zeros(len(rows))
        R = pin.Quaternion(q[3:7]).toRotationMatrix()
        for i, bnd in enumerate(rows):
            a = np.asarray(bnd.a, dtype=float)
            if bnd.quantity == "p_world_pelvis":
                n = float(np.linalg.norm(a))
                room = max((bnd.b - a @ q[:3]) / n, 0.0)
                A[i, 0:3] = a / n
                hi[i] = min(room / dt_s, float(np.sqrt(2.0 * a_stop * room)))
            elif bnd.quantity == "z_world_pelvis":
                z_p = R[:, 2]
                A[i, 3:6] = np.cross(z_p, a)
                hi[i] = max(bnd.b - a @ z_p, 0.0) / dt_s
            elif bnd.quantity == "waist_rad":
                A[i, 6:8] = a
                hi[i] = max(bnd.b - a @ q[waist_q], 0.0) / dt_s
            else:
                raise ValueError(f"bound_rows: unknown quantity {bnd.quantity!r}")
        return A, np.full(len(rows), NO_LOWER), hi

    return extra_rows


def live_bound_rows(
    constraints: Callable[[], ConstraintSet],
    p_ref_m: np.ndarray,
    waist_q: np.ndarray,
    wbik: WbikCfg | None = None,
) -> ExtraRows:
    """Rows of whatever constraint set ``constraints()`` returns at each step (rebuilt when the
    set changes, e.g. a shift mid-run); ``p_ref_m`` picks the free side of a keep-out box."""
    cache: dict[str, object] = {}

    def extra_rows(q: np.ndarray, dt_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        cs = constraints()
        if cache.get("set") is not cs:
            bounds = cs.qp_bounds(p_ref_m)
            cache["set"] = cs
            cache["rows"] = bound_rows(bounds, waist_q, wbik) if bounds else None
        rows = cache["rows"]
        if rows is None:
            return np.zeros((0, N_X)), np.zeros(0), np.zeros(0)
        return rows(q, dt_s)  # type: ignore[operator]

    return extra_rows


__all__ = ["NO_LOWER", "bound_rows", "live_bound_rows"]
