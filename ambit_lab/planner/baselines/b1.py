"""B1, the reactive whole-body QP, with a test-time shift applied as QP bounds where it can be
(paper E3: keep-out box, forbidden lean, waist range; the torso obstacle's height cap too).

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

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from ambit_lab.control.config import WbikCfg
from ambit_lab.control.model_changes import ModelChange
from ambit_lab.control.record import RolloutRecord
from ambit_lab.control.simulation import RolloutCfg, Simulation
from ambit_lab.control.speed_polytope import inner_scale
from ambit_lab.control.wbik import N_X, ExtraRows
from ambit_lab.model import Robot
from ambit_lab.planner.constraints import ConstraintSet, LinearBound
from ambit_lab.tasks import Task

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


def b1_simulation(
    robot: Robot,
    constraints: ConstraintSet | None = None,
    *,
    cfg: RolloutCfg | None = None,
    changes: tuple[ModelChange, ...] = (),
    executor: str = "torque",
) -> Simulation:
    """A b1 simulation with the constraints' QP bounds (those that have them; the reference
    side of a keep-out box is the home pelvis position)."""
    cfg = cfg or RolloutCfg()
    bounds = (constraints or ConstraintSet()).qp_bounds(robot.q_home[:3])
    rows = bound_rows(bounds, robot.index.waist_q, cfg.wbik) if bounds else None
    return Simulation(
        robot,
        "b1",
        executor=executor,
        cfg=cfg,
        changes=changes,
        extra_rows=rows,  # type: ignore[arg-type]
    )


def run_b1(
    robot: Robot,
    task: Task,
    constraints: ConstraintSet | None = None,
    *,
    cfg: RolloutCfg | None = None,
    changes: tuple[ModelChange, ...] = (),
) -> RolloutRecord:
    """B1 in full dynamics with the constraints as QP bounds."""
    sim = b1_simulation(robot, constraints, cfg=cfg, changes=changes)
    sim.reset(task)
    while not sim.done:
        sim.step()
    n = len((constraints or ConstraintSet()).qp_bounds(robot.q_home[:3]))
    return sim.record(baseline="b1", qp_bounds=n)


__all__ = ["b1_simulation", "bound_rows", "run_b1"]
