"""Baselines in full dynamics: B1 with a shift as QP bounds, B2 through the runtime, B4
re-optimisation (B3, the per-pose CVAE: tests/planner/test_b3.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ambit_lab.model import Robot
from ambit_lab.planner import ConstraintSet, PlannerError, WaistRange, executed_constraints
from ambit_lab.planner.baselines.b1 import run_b1
from ambit_lab.planner.baselines.b4 import B4, B4Cfg
from ambit_lab.tasks import Task
from tests.planner.conftest import CKPT, box_ahead


def test_b1_with_a_keep_out_box_as_bounds_stays_out_of_the_box(r1: Robot, task: Task) -> None:
    """Unbounded, B1's pelvis moves into a box 1.5 cm ahead; with the box as a QP bound it
    stays out (to the executed overshoot, under 2 mm) and the hands still track."""
    box = ConstraintSet((box_ahead(r1),))
    free = run_b1(r1, task)
    assert executed_constraints(free, r1, box)["violation"] > 0.01
    bounded = run_b1(r1, task, box)
    assert bounded.meta["qp_bounds"] == 1
    assert executed_constraints(bounded, r1, box)["violation"] < 2e-3
    assert bounded.err_pos_m.max() < 0.02 and not bounded.fell.any()


def test_b1_without_constraints_is_the_plain_reactive_qp(r1: Robot, task: Task) -> None:
    """An empty constraint set leaves B1 bit-identical to the unbounded run."""
    a, b = run_b1(r1, task), run_b1(r1, task, ConstraintSet())
    assert np.array_equal(a.q, b.q)


def test_b4_picks_the_cheapest_surviving_restart(r1: Robot, task: Task) -> None:
    """B4 tracks its restarts, strikes out those that violate the constraints and executes the
    cheapest survivor; its latency is measured."""
    free = B4(r1, B4Cfg(n_restarts=4)).plan(task, seed=1)
    peak = [float(np.abs(p.z_dev[:, 6:8]).max()) for p in free.strategies]
    lim = float(np.median(peak))  # strikes out about half of the restarts
    cs = ConstraintSet((WaistRange(lo_rad=(-lim, -lim), hi_rad=(lim, lim)),))
    b4 = B4(r1, B4Cfg(n_restarts=4), constraints=cs)
    rec, plan = b4.run(task, seed=1)
    assert len(plan.strategies) == 4 and plan.wall_s > 0.0
    assert plan.feasible.tolist() == cs.filter(plan.strategies).tolist()
    assert 0 < plan.feasible.sum() < 4
    assert plan.index is not None and plan.feasible[plan.index]
    assert plan.costs[plan.index] == plan.costs[plan.feasible].min()
    assert rec.meta["b4"]["index"] == plan.index


def test_b2_runs_the_regressor_once_per_replan_through_the_runtime(
    r1: Robot, task: Task, regressor_ckpt: Path
) -> None:
    """B2 is the same runtime with the regressor's single output (K = 1): every replan has one
    sample (plus the incumbent), and a CVAE checkpoint is refused for B2."""
    from ambit_lab.planner.methods import MethodCfg, run_method

    _, s = run_method(r1, task, MethodCfg(method="b2", ckpt=regressor_ckpt, replan_s=1.0))
    assert s["sampler"] == "regressor" and s["k"] == 1 and s["plans"] == 3
    assert all(e["counts"]["sampled"] == 1 for e in s["replans"])
    with pytest.raises(PlannerError, match="not regressor"):
        run_method(r1, task, MethodCfg(method="b2", ckpt=CKPT))


def test_b4_with_a_payload_filters_restarts_by_the_loaded_com(r1: Robot, task: Task) -> None:
    """A payload the support polygon cannot hold (15 kg per wrist, hands ahead of the feet)
    removes every restart (the home fallback); none removes none; and the unloaded check passes
    standing at home."""
    from ambit_lab.planner.verify import PayloadComCheck

    assert PayloadComCheck(r1, (0.0, 0.0), 0.01).ok_trajectory(r1.q_home[None])
    cfg = B4Cfg(n_restarts=3)
    free = B4(r1, cfg).plan(task, seed=0)
    heavy = B4(r1, cfg, payload_kg=(15.0, 15.0)).plan(task, seed=0)
    assert free.feasible.all() and free.chosen is not None
    assert not heavy.feasible.any() and heavy.chosen is None
