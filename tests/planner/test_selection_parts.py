"""The selector's parts on the real R1: cost terms against exact kinematics, verification
verdicts, latency parsing, commitment rules."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from ambit_lab.control import HandReferences, Strategy, hand_references
from ambit_lab.model import Robot
from ambit_lab.planner import (
    CostModel,
    LatencyCfg,
    PlannerError,
    Verdict,
    Verifier,
    commit,
    effect_step,
)
from ambit_lab.planner.cost import body_configuration
from ambit_lab.planner.selector import anchor
from ambit_lab.tasks import Task
from tests.planner.conftest import reach_task


@pytest.fixture(scope="module")
def cost_model(r1: Robot) -> CostModel:
    return CostModel(r1)


def test_shoulders_and_com_model_match_exact_kinematics(r1: Robot, cost_model: CostModel) -> None:
    """The vectorised shoulder chain equals pinocchio's forward kinematics; the linear CoM
    model is within 3 mm of the exact CoM for a 5 cm / 9 deg / 17 deg body deviation."""
    z = np.array([0.03, -0.02, -0.05, 0.05, 0.15, 0.1, 0.2, -0.3])
    q = body_configuration(r1, z)
    data = r1.pin_model.createData()
    pin.framesForwardKinematics(r1.pin_model, data, q)
    sh = cost_model.shoulders_world(z[None, None])[0, 0]
    for h, group in enumerate(("left_arm", "right_arm")):
        root = r1.pin_model.idx_vs.tolist().index(int(r1.index.group_v(group)[0]))
        assert np.allclose(sh[h], data.oMi[root].translation, atol=1e-9)
    com = pin.centerOfMass(r1.pin_model, data, q)[:2]
    assert np.linalg.norm(cost_model.com_xy(z[None, None])[0, 0] - com) < 3e-3


def test_cost_terms_rank_reach_motion_and_balance(r1: Robot, cost_model: CostModel) -> None:
    """Targets beyond the arms' reach cost C_EE, faster plans cost more C_motion, a plan that
    pushes the CoM toward the polygon edge costs C_balance; a still plan at home with targets
    in reach costs nothing."""
    t = 0.05 * np.arange(41)
    T0 = [r1.T_world_frame(r1.q_home, f) for f in r1.cfg.hand_frames]
    near = np.stack([np.stack([T[:3, 3] for T in T0])] * len(t))  # (N, 2, 3) the home hands
    far = near + np.array([0.6, 0.0, 0.0])
    still = np.zeros((1, len(t), 8))
    moving = np.zeros((1, len(t), 8))
    moving[0, :, 0] = 0.1 * np.sin(np.pi * t / t[-1])  # forward and back by 10 cm
    terms_still = cost_model.terms(still, 0.05, near)
    assert terms_still.total[0] == 0.0
    assert cost_model.terms(still, 0.05, far).ee[0] > 0.1
    tm = cost_model.terms(moving, 0.05, near)
    assert tm.motion[0] > 0.1 and tm.balance[0] > 0.0


def test_verification_passes_a_tracking_plan_and_fails_a_frozen_body(
    r1: Robot, task: Task, hands: HandReferences, plan_forward: Strategy
) -> None:
    """The B1 body motion passes the arms-only pass over 1 s; on a reach 25 cm ahead the
    frozen body fails it (hands beyond 2 cm), and heavy wrist payloads fail the quasi-static
    CoM check."""
    v = Verifier(r1)
    ok = v.verify(plan_forward, task, hands, 0.5, r1.q_home, blend=False)
    assert ok.passed and ok.steps == 100 and ok.worst_pos_err_m < 0.02
    far = reach_task(dx_m=0.25, dz_m=-0.05, task_id="far")
    far_hands = hand_references(r1, far, far.control_times_s(0.01), r1.q_home)
    frozen = Strategy(
        plan_forward.t_s,
        np.zeros_like(plan_forward.z_dev),
        plan_forward.p_world_pelvis_home_m,
        plan_forward.R_world_pelvis_home,
        plan_forward.waist_home_rad,
    )
    bad = v.verify(frozen, far, far_hands, 0.0, r1.q_home)
    assert not bad.passed and bad.reason == "hands" and bad.fail_t_s is not None
    heavy = Verifier(r1, payload_kg=(15.0, 15.0))  # the hands are well ahead of the CoM
    out = heavy.verify(plan_forward, task, hands, 0.5, r1.q_home, blend=False)
    assert not out.passed and out.reason == "payload_com"


def test_anchor_starts_plans_at_the_measured_body() -> None:
    """Anchoring removes a plan's offset at t0 and leaves it unchanged after anchor_s."""
    t = 0.05 * np.arange(30)
    z = np.ones((2, 30, 8))
    out = anchor(z, t, np.zeros(8), 0.5)
    assert np.allclose(out[:, 0], 0.0) and np.allclose(out[:, 10:], 1.0)


def _verdict(passed: bool) -> Verdict:
    return Verdict(passed, 0.0, None, "", 1, 0.0)


def test_commit_rules() -> None:
    """Cost order, at most max_verify challengers, a failing incumbent is replaced by any
    passing challenger, nothing passing is a fallback."""
    costs = np.array([1.0, 2.0, 3.0, 0.5])
    feasible = np.array([True, True, True, True])
    passes = {0: False, 1: True, 2: True, 3: False}
    c = commit(costs, feasible, 3, lambda i: _verdict(passes[i]))
    assert c.index == 1 and c.switched and [i for i, _ in c.verdicts] == [3, 0, 1]
    none = commit(costs, feasible, None, lambda i: _verdict(False), max_verify=2)
    assert none.index is None and len(none.verdicts) == 2


def test_latency_parsing() -> None:
    """zero / measured / seconds; a plan lands on the first step at or after t + latency."""
    assert LatencyCfg.parse("zero").delay_s(0.2) == 0.0
    assert LatencyCfg.parse("measured").delay_s(0.2) == 0.2
    assert LatencyCfg.parse("0.3").delay_s(0.2) == 0.3
    assert effect_step(50, 0.3, 0.01) == 80 and effect_step(50, 0.0123, 0.01) == 52
    with pytest.raises(PlannerError, match="zero, measured or a number"):
        LatencyCfg.parse("soon")
