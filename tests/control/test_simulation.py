"""The steppable simulation and its body references: switching references between steps,
blends, the step API's contract, and independent simulations side by side."""

from __future__ import annotations

import threading

import numpy as np
import pinocchio as pin
import pytest

from ambit_lab.control import (
    BlendReference,
    HoldReference,
    PlanReference,
    RolloutCfg,
    Simulation,
    Strategy,
    fast,
)
from ambit_lab.control.record import RolloutRecord
from ambit_lab.control.strategy import STRATEGY_DT_S
from ambit_lab.control.track import track
from ambit_lab.control.validity import validity_all
from ambit_lab.model import Robot
from ambit_lab.tasks import HandTrajectory, Task

DT = 0.01


def _task(duration_s: float = 3.0) -> Task:
    def hand(p):
        return HandTrajectory(
            t_s=[0.0, 1.2], p_rel_m=[[0, 0, 0], p], quat_rel_wxyz=[[1, 0, 0, 0], [1, 0, 0, 0]]
        )

    return Task(
        family="forward_reach",
        duration_s=duration_s,
        left=hand([0.10, 0.0, -0.02]),
        right=hand([0.10, 0.0, -0.02]),
    )


def _plan(robot: Robot, dp: tuple[float, float, float], waist_yaw: float) -> Strategy:
    """A smooth ramp of the pelvis by ``dp`` [m] and the waist yaw over 1.5 s."""
    t = STRATEGY_DT_S * np.arange(int(3.5 / STRATEGY_DT_S) + 1)
    s = np.clip(t / 1.5, 0.0, 1.0)
    ramp = s * s * (3 - 2 * s)
    z = np.zeros((len(t), 8))
    z[:, :3] = ramp[:, None] * np.asarray(dp)
    z[:, 7] = ramp * waist_yaw
    q = robot.q_home
    R = pin.Quaternion(q[3:7]).toRotationMatrix()
    return Strategy(t, z, q[:3].copy(), R, q[robot.index.waist_q].copy())


def _run(sim: Simulation, task: Task, refs) -> RolloutRecord:
    """Drive ``sim`` with ``refs(t)``: the reference object to use at each step."""
    sim.reset(task)
    while not sim.done:
        sim.step(refs(sim.k * DT))
    return sim.record()


@pytest.fixture(scope="module")
def plans(r1: Robot) -> tuple[PlanReference, PlanReference]:
    a = PlanReference(_plan(r1, (0.0, 0.02, -0.01), 0.0), DT, t_end_s=3.1)
    b = PlanReference(_plan(r1, (0.03, 0.0, -0.03), 0.15), DT, t_end_s=3.1)
    return a, b


def test_switch_mid_rollout_equals_the_single_switched_reference(
    r1: Robot, plans: tuple[PlanReference, PlanReference]
) -> None:
    """Plan A, then at 0.8 s a 0.3 s blend into plan B, the reference object replaced between
    two steps of a full-dynamics run, gives exactly the run of one reference that encodes the
    same switch from the start (nothing of the loop depends on which object answers)."""
    a, b = plans
    task = _task()
    switched = BlendReference(a, b, t_start_s=0.8, duration_s=0.3)
    rec_swap = _run(Simulation(r1, "soft"), task, lambda t: a if t < 0.8 - 1e-9 else switched)
    rec_one = _run(Simulation(r1, "soft"), task, lambda t: switched)
    assert len(rec_swap) == len(rec_one) == len(task.control_times_s(DT))
    np.testing.assert_array_equal(rec_swap.q, rec_one.q)
    np.testing.assert_array_equal(rec_swap.tau_nm, rec_one.tau_nm)
    # and it differs from plan A alone: the switch did something
    rec_a = _run(Simulation(r1, "soft"), task, lambda t: a)
    assert np.abs(rec_a.q[-1, :3] - rec_one.q[-1, :3]).max() > 5e-3
    assert not rec_one.fell.any()


def test_blend_is_continuous_and_exact_at_both_ends(
    plans: tuple[PlanReference, PlanReference],
) -> None:
    """The blended reference equals A before the blend and B after it, and pose, waist and
    their rates change by no more than their rates allow between 1 ms samples through it."""
    a, b = plans
    blend = BlendReference(a, b, t_start_s=0.8, duration_s=0.3)
    for t, ref in ((0.8, a), (0.5, a), (1.1, b), (1.7, b)):
        got, want = blend.at(t), ref.at(t)
        np.testing.assert_allclose(got.T_world_pelvis, want.T_world_pelvis, atol=1e-12)
        np.testing.assert_allclose(got.twist_world, want.twist_world, atol=1e-12)
    ts = np.arange(0.75, 1.15, 1e-3)
    states = [blend.at(float(t)) for t in ts]
    p = np.array([s.T_world_pelvis[:3, 3] for s in states])
    v = np.array([s.twist_world[:3] for s in states])
    w = np.array([s.waist_rad for s in states])
    wd = np.array([s.waist_radps for s in states])
    assert np.abs(np.diff(p, axis=0)).max() < 1e-3 * (np.abs(v).max() + 1e-3) * 1.5
    assert np.abs(np.diff(v, axis=0)).max() < 2e-3  # no velocity jump [m/s per ms]
    assert np.abs(np.diff(w, axis=0)).max() < 1e-3 * (np.abs(wd).max() + 1e-3) * 1.5
    # the rates are the derivatives of the poses (central differences)
    v_fd = (p[2:] - p[:-2]) / 2e-3
    np.testing.assert_allclose(v[1:-1], v_fd, atol=2e-3)


def test_step_api_contract(r1: Robot, plans: tuple[PlanReference, PlanReference]) -> None:
    """A step returns what it recorded; soft mode without a reference and a step past the end
    are refused with a message."""
    task = _task()
    sim = Simulation(r1, "soft", executor="kinematic")
    m0 = sim.reset(task)
    assert m0.k == 0 and m0.t_s == 0.0
    with pytest.raises(ValueError, match="soft mode needs a body reference"):
        sim.step(None)
    sim.reset(task)
    last = m0
    while not sim.done:
        last = sim.step(plans[0])
    rec = sim.record()
    assert last.k == len(rec) - 1
    np.testing.assert_array_equal(rec.q[-1], last.q)
    np.testing.assert_array_equal(rec.err_pos_m[-1], last.err_pos_m)
    with pytest.raises(RuntimeError, match="the run is over"):
        sim.step(plans[0])


def test_hold_reference_in_arms_only_is_the_frozen_body(r1: Robot) -> None:
    """Arms-only with no reference holds the body where it started, as does an explicit hold of
    the initial body state: identical runs, and the pelvis does not move."""
    task = _task()
    sim = Simulation(r1, "arms_only", executor="kinematic")
    rec_none = _run(sim, task, lambda t: None)
    hold = HoldReference(sim.ik.body_state(r1.q_home))
    rec_hold = _run(Simulation(r1, "arms_only", executor="kinematic"), task, lambda t: hold)
    np.testing.assert_array_equal(rec_none.q, rec_hold.q)
    assert np.abs(rec_none.q[:, :7] - r1.q_home[:7]).max() < 1e-9


def test_simulations_side_by_side_in_threads(
    r1: Robot, plans: tuple[PlanReference, PlanReference]
) -> None:
    """Two simulations of one robot stepping in two threads at once give the results each gives
    alone: no component shares scratch data."""
    task = _task()
    alone = [track(r1, task, "b1").q, _run(Simulation(r1, "soft"), task, lambda t: plans[1]).q]
    out: list[np.ndarray | None] = [None, None]

    def kin() -> None:
        out[0] = track(r1, task, "b1").q

    def dyn() -> None:
        out[1] = _run(Simulation(r1, "soft"), task, lambda t: plans[1]).q

    threads = [threading.Thread(target=kin), threading.Thread(target=dyn)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    np.testing.assert_array_equal(out[0], alone[0])
    np.testing.assert_array_equal(out[1], alone[1])


@pytest.mark.skipif(not fast.available(), reason=fast.build_hint() or "fast path built")
def test_fast_and_python_backends_give_the_same_rollout(
    r1: Robot, plans: tuple[PlanReference, PlanReference]
) -> None:
    """A soft-mode full-dynamics rollout with the compiled QPs and measurement follows the
    Python reference's trajectory to round-off (no chaotic divergence over 3 s), measures the
    same hand errors, CoM, foot displacement and velocities, and gives the same labels."""
    task = _task()
    recs = {
        b: _run(Simulation(r1, "soft", cfg=RolloutCfg(backend=b)), task, lambda t: plans[1])
        for b in ("python", "fast")
    }
    assert recs["fast"].meta["backend"] == "fast" and recs["python"].meta["backend"] == "python"
    np.testing.assert_allclose(recs["fast"].q, recs["python"].q, atol=1e-8)
    np.testing.assert_allclose(recs["fast"].tau_nm, recs["python"].tau_nm, atol=1e-6)
    for name in ("v", "err_pos_m", "err_rot_rad", "p_world_com_m", "foot_disp_m"):
        np.testing.assert_allclose(
            getattr(recs["fast"], name), getattr(recs["python"], name), atol=1e-8, err_msg=name
        )
    labels = [{k: v.valid for k, v in validity_all(recs[b], r1).items()} for b in recs]
    assert labels[0] == labels[1]
