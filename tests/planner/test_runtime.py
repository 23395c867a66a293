"""The receding-horizon runtime in full dynamics: forced switches, hysteresis, fallback,
blending, simulated latency, determinism."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ambit_lab.control import HandReferences, Strategy
from ambit_lab.learn import Sampler
from ambit_lab.model import Robot
from ambit_lab.planner import (
    ConstraintSet,
    FixedPlans,
    ForbiddenLean,
    LatencyCfg,
    PelvisKeepOutBox,
    Runtime,
    RuntimeCfg,
    Selector,
    SelectorCfg,
    TorsoObstacle,
    executed_constraints,
    stack_candidates,
)
from ambit_lab.planner.baselines.b1 import run_b1
from ambit_lab.tasks import Task
from tests.planner.conftest import CKPT, box_ahead


def test_box_that_the_incumbent_violates_forces_a_switch(
    r1: Robot, task: Task, plan_forward: Strategy, plan_behind: Strategy
) -> None:
    """A keep-out box drawn at 0.5 s in front of the pelvis strikes out the incumbent (which
    moves forward later): the runtime switches to the plan that stays behind, and the executed
    pelvis never enters the box, under hard execution (the body follows the plan) and under
    soft execution with the box's bounds in the tracker."""
    lean = ConstraintSet((ForbiddenLean(max_deg=1.0),))  # excludes plan_behind at first
    box = ConstraintSet((box_ahead(r1),))
    assert lean.filter([plan_forward, plan_behind]).tolist() == [True, False]
    assert box.filter([plan_forward, plan_behind]).tolist() == [False, True]
    sel = Selector(r1, FixedPlans([plan_forward, plan_behind]), constraints=lean)
    cfg = RuntimeCfg(replan_s=0.5, execution="hard")
    res = Runtime(r1, sel, cfg).run(task, shifts=[(0.5, box)])
    first, second = res.events[0], res.events[1]
    assert first.selection.index == 0 and first.selection.source == "sample"
    assert second.selection.feasible[second.selection.index] and second.switched
    assert second.selection.counts["struck_out"] >= 2  # plan_forward and the incumbent's segment
    assert res.switches >= 1 and res.fallbacks == 0
    assert executed_constraints(res.record, r1, box)["violation"] < 2e-3  # [m]
    assert sel.constraints is lean  # the shift does not outlive the run
    soft = Runtime(r1, sel, RuntimeCfg(replan_s=0.5, bounds_in_tracker=True))
    res_soft = soft.run(task, shifts=[(0.5, box)])
    assert res_soft.switches >= 1
    assert executed_constraints(res_soft.record, r1, box)["violation"] < 2e-3


def test_hysteresis_keeps_the_incumbent_against_a_ten_percent_cheaper_challenger(
    r1: Robot, task: Task, hands: HandReferences, plan_forward: Strategy, plan_lower: Strategy
) -> None:
    """With both plans verified, a challenger 10% cheaper does not displace the incumbent; one
    20% cheaper does."""
    sel = Selector(r1, None)
    t0 = 0.5
    cands = stack_candidates([plan_forward, plan_lower], sel.window(task, t0), incumbent=0)
    q = r1.q_home
    keep = sel.select(cands, task, hands, t0, q, costs=np.array([1.0, 0.9]))
    assert keep.index == 0 and keep.source == "incumbent" and not keep.switched
    assert [i for i, _ in keep.verdicts] == [1, 0] and all(v.passed for _, v in keep.verdicts)
    take = sel.select(cands, task, hands, t0, q, costs=np.array([1.0, 0.8]))
    assert take.index == 1 and take.source == "sample" and take.switched
    assert take.counts["verified"] == 1


def test_constraint_that_excludes_every_sample_falls_back_to_home(r1: Robot, task: Task) -> None:
    """A torso obstacle 10 cm below the home pelvis strikes out every sample: each replan
    falls back, says so, the body reference stays at home, and the run is exactly B1's (the
    reactive tracker holds home); with the "hold" fallback it is not."""
    cap = ConstraintSet((TorsoObstacle(z_max_m=float(r1.q_home[2]) - 0.1),))
    sel = Selector(r1, Sampler.from_path(CKPT), SelectorCfg(k=4), constraints=cap)
    res = Runtime(r1, sel, RuntimeCfg(replan_s=1.0)).run(task)
    assert [e.t_s for e in res.events] == [0.0, 1.0, 2.0]  # 1 s or more left
    for e in res.events:
        assert e.selection.fallback and e.selection.source == "home"
        assert e.selection.counts["survivors"] == 0 and e.selection.counts["verified"] == 0
    assert res.fallbacks == 3 and res.summary()["fallbacks"] == 3
    assert np.abs(res.body_reference_dev).max() < 1e-9
    assert np.array_equal(res.record.q, run_b1(r1, task).q)
    hold = Runtime(r1, sel, RuntimeCfg(replan_s=1.0, fallback_tracker="hold")).run(task)
    assert hold.fallbacks == 3 and not np.array_equal(hold.record.q, res.record.q)


def test_blended_reference_is_continuous_at_a_switch(
    r1: Robot, task: Task, plan_forward: Strategy, plan_lower: Strategy
) -> None:
    """At a switch the body reference blends over 0.3 s: no step-to-step jump, although the two
    plans differ by 15 mm where the switch happens."""
    z_home = float(r1.q_home[2])
    floor = ConstraintSet(  # strikes out plan_lower (1.5 cm lower) until 1 s
        (PelvisKeepOutBox(center_m=(0.0, 0.0, z_home - 0.038 - 0.3), size_m=(1.0, 1.0, 0.6)),)
    )
    z_f = float(plan_forward.sample([1.0]).T_world_pelvis[0, 2, 3])
    cap = ConstraintSet((TorsoObstacle(z_max_m=z_f - 0.0075),))  # from 1 s: plan_lower only
    assert floor.filter([plan_forward, plan_lower]).tolist() == [True, False]
    sel = Selector(r1, FixedPlans([plan_forward, plan_lower]), constraints=floor)
    res = Runtime(r1, sel, RuntimeCfg(replan_s=0.5)).run(task, shifts=[(1.0, cap)])
    ev = next(e for e in res.events if e.switched)
    assert ev.t_s == 1.0 and ev.t_effect_s == 1.0
    gap = np.abs(plan_forward.coords([1.0])[0] - plan_lower.coords([1.0])[0]).max()
    assert gap > 0.014
    k = 100  # the switch step
    dev = res.body_reference_dev
    steps = np.abs(np.diff(dev[k - 10 : k + 40], axis=0)).max(axis=0)  # (8,) per coordinate
    assert steps[2] < 0.0015, steps  # a 15 mm jump would show as one 15 mm step
    assert abs(dev[k + 35, 2] - (plan_lower.coords([1.35])[0][0, 2])) < 1e-6  # blend done


def test_simulated_latency_delays_the_plan(r1: Robot, task: Task, plan_lower: Strategy) -> None:
    """With a fixed latency of 0.3 s, each plan computed from the state at t takes effect at
    t + 0.3 s; until then the robot keeps executing the previous (home) reference."""
    sel = Selector(r1, FixedPlans([plan_lower]))
    cfg = RuntimeCfg(replan_s=0.5, latency=LatencyCfg(mode="fixed", fixed_s=0.3))
    res = Runtime(r1, sel, cfg).run(task)
    for e in res.events:
        assert e.t_effect_s is not None
        assert abs(e.t_effect_s - e.t_s - 0.3) < 1e-9 and e.delay_s == 0.3
    dev = res.body_reference_dev
    assert np.abs(dev[:31]).max() < 1e-12  # home until t = 0.3 s
    assert np.abs(dev[35]).max() > 1e-5  # the blend into the plan has begun


def test_run_is_deterministic_for_a_seed(r1: Robot, task: Task) -> None:
    """Two runs with the same seed (CVAE sampler, zero latency) give identical trajectories and
    choices."""
    sampler = Sampler.from_path(CKPT)

    def run() -> tuple[np.ndarray, list]:
        sel = Selector(r1, sampler, SelectorCfg(k=6))
        res = Runtime(r1, sel, RuntimeCfg(replan_s=1.0, seed=3)).run(task)
        return res.record.q, [(e.selection.index, e.selection.fallback) for e in res.events]

    (q1, c1), (q2, c2) = run(), run()
    assert np.array_equal(q1, q2) and c1 == c2


def test_variants_run_with_any_checkpoint_kind(
    r1: Robot, task: Task, flow_no_preview_ckpt: Path
) -> None:
    """The runtime's variants are configuration: a no-preview coupling flow, K = 4, hard
    execution without fallback, a single plan at t = 0 all run closed loop."""
    from ambit_lab.planner.methods import MethodCfg, run_method

    cfg = MethodCfg(
        ckpt=flow_no_preview_ckpt,
        sampler_kind="flow",
        k=4,
        replan_s=None,
        execution="hard",
        fallback=False,
    )
    rec, s = run_method(r1, task, cfg)
    assert s["sampler"] == "flow" and s["preview"] is False and s["plans"] == 1
    assert s["execution"] == "hard" and s["fallbacks"] == 0 and len(rec) == 301
