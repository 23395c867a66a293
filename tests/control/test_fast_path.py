"""The compiled fast path (:mod:`ambit_lab.control.fast`) against the Python reference: the
same QP solutions, step by step from identical inputs, on the real robot models.

Skipped when the extension is not built, except under ``AMBIT_REQUIRE_FAST=1`` (``make test``
sets it), where a missing build fails.
"""

from __future__ import annotations

import os

import numpy as np
import pinocchio as pin
import pytest

from ambit_lab.control import (
    BodyRef,
    BodyState,
    Mode,
    Strategy,
    WbikCfg,
    WholeBodyIK,
    hand_references,
)
from ambit_lab.control import fast as fast_path
from ambit_lab.control.record import RolloutRecord
from ambit_lab.control.rollout import rollout
from ambit_lab.control.torque_qp import TorqueQP, TorqueQpCfg
from ambit_lab.control.wbik import HandsRef, StepResult
from ambit_lab.model import Robot
from ambit_lab.tasks import Task, TaskSuiteCfg, make_shard

TOL = 1e-8  # the acceptance bar on every compared quantity
N_EPISODES = 20  # main-shard episodes driven in b1 and soft (R1)

if not fast_path.available():
    if os.environ.get("AMBIT_REQUIRE_FAST") == "1":
        raise RuntimeError(fast_path.build_hint())
    pytest.skip(fast_path.build_hint(), allow_module_level=True)

from ambit_lab.control.fast import FastTorqueQP, FastWholeBodyIK  # noqa: E402


def _shard_tasks(robot: str, count: int) -> list[Task]:
    shard = make_shard(robot, TaskSuiteCfg(), seed=0, count=count)
    return [shard.task(i) for i in range(count)]


@pytest.fixture(scope="module")
def r1_tasks() -> list[Task]:
    return _shard_tasks("r1", N_EPISODES)


def _worst(a: StepResult, b: StepResult) -> float:
    assert a.status == b.status
    return max(float(np.abs(getattr(a, f) - getattr(b, f)).max()) for f in ("x", "q_next", "v"))


def _drive(
    robot: Robot,
    task: Task,
    mode: Mode,
    strategy: Strategy | None = None,
    cfg: WbikCfg | None = None,
) -> tuple[float, np.ndarray, np.ndarray]:
    """Drive the Python diff-IK kinematically over the task; at every step the fast one gets
    the same q and the same carried state (previous pelvis velocity). Returns the largest
    difference in x, q_next and v, the Python trajectory (T, nq) and the statuses (T - 1,)."""
    py, fa = WholeBodyIK(robot, cfg), FastWholeBodyIK(robot, cfg)
    q = robot.q_home.copy()
    home = py.body_state(robot.q_home)
    py.reset(q, home=home)
    fa.reset(q, home=home)
    t = task.control_times_s(py.cfg.dt_s)
    hands = hand_references(robot, task, t, q)
    body = strategy.sample(np.append(t, t[-1] + py.cfg.dt_s)) if strategy else None
    frozen = py.body_state(q)
    worst = 0.0
    qs, status = [q], []
    for k in range(len(t) - 1):
        fa.v_pelvis_prev = py.v_pelvis_prev
        if mode in ("hard", "arms_only"):
            nxt = _body_state(body, k + 1) if body is not None else frozen
            a = py.step(q, hands.at(k), mode, body_next=nxt)
            b = fa.step(q, hands.at(k), mode, body_next=nxt)
        else:
            cur = _body_state(body, k) if body is not None else None
            a = py.step(q, hands.at(k), mode, body=cur)
            b = fa.step(q, hands.at(k), mode, body=cur)
        worst = max(worst, _worst(a, b))
        q = a.q_next
        qs.append(q)
        status.append(a.status)
    return worst, np.array(qs), np.array(status)


def _body_state(ref: BodyRef, k: int) -> BodyState:
    return BodyState(
        ref.T_world_pelvis[k], ref.waist_rad[k], ref.twist_world[k], ref.waist_radps[k]
    )


def _delayed_plan(robot: Robot, qs: np.ndarray, dt_s: float, delay_steps: int = 20) -> Strategy:
    """The body trajectory of a run, delayed (so that soft and hard steps differ from b1)."""
    qs = np.concatenate([qs[:1].repeat(delay_steps, 0), qs])
    T = np.tile(np.eye(4), (len(qs), 1, 1))
    T[:, :3, 3] = qs[:, :3]
    T[:, :3, :3] = [pin.Quaternion(qq[3:7]).toRotationMatrix() for qq in qs]
    waist = qs[:, WholeBodyIK(robot).waist_q]
    return Strategy.from_body_trajectory(
        dt_s * np.arange(len(qs)),
        T,
        waist,
        p_world_pelvis_home_m=T[0, :3, 3],
        R_world_pelvis_home=T[0, :3, :3],
        waist_home_rad=waist[0],
    )


def test_extension_is_available_and_models_agree(r1: Robot) -> None:
    """The extension loads; its copy of the pinocchio model has the same frames (ids) and
    dimensions; the fast classes expose the attributes the simulation loop uses."""
    assert fast_path.available() and fast_path.build_hint() == ""
    ik = FastWholeBodyIK(r1)
    tq = FastTorqueQP(r1)
    names = [f.name for f in r1.pin_model.frames]
    assert list(ik._fast.frame_names()) == names == list(tq._fast.frame_names())
    ik.reset(r1.q_home.copy())
    assert ik.home is not None and ik.cfg == WbikCfg()
    assert len(ik.waist_q) == 2 and len(ik.arm_q) == 10
    assert ik.body_state(r1.q_home).waist_rad.shape == (2,)
    assert tq.tau_max.shape == (24,)


def test_diff_ik_b1_and_soft_equal_python_on_shard_episodes(
    r1: Robot, r1_tasks: list[Task]
) -> None:
    """Over every step of 20 main-shard episodes (R1), in b1 and in soft mode (following the
    episode's own b1 body trajectory delayed by 0.2 s), the fast diff-IK returns the Python
    x, q_next and v to 1e-8 and the same status."""
    dt = WbikCfg().dt_s
    worst = 0.0
    for task in r1_tasks:
        d_b1, qs, _ = _drive(r1, task, "b1")
        d_soft, _, _ = _drive(r1, task, "soft", strategy=_delayed_plan(r1, qs, dt))
        worst = max(worst, d_b1, d_soft)
    assert worst < TOL


def test_diff_ik_hard_and_arms_only_equal_python(r1: Robot, r1_tasks: list[Task]) -> None:
    """Hard (a delayed b1 body plan) and arms_only (frozen body, and following a plan) on
    three episodes: the same solutions to 1e-8."""
    dt = WbikCfg().dt_s
    for task in r1_tasks[:3]:
        _, qs, _ = _drive(r1, task, "b1")
        plan = _delayed_plan(r1, qs, dt)
        assert _drive(r1, task, "hard", strategy=plan)[0] < TOL
        assert _drive(r1, task, "arms_only")[0] < TOL
        assert _drive(r1, task, "arms_only", strategy=plan)[0] < TOL


def test_diff_ik_equal_python_on_g1(g1: Robot) -> None:
    """The G1 (other kinematics, other polygon) in b1 and soft on three episodes: 1e-8."""
    dt = WbikCfg().dt_s
    for task in _shard_tasks("g1", 3):
        d_b1, qs, _ = _drive(g1, task, "b1")
        d_soft, _, _ = _drive(g1, task, "soft", strategy=_delayed_plan(g1, qs, dt))
        assert max(d_b1, d_soft) < TOL


def test_diff_ik_fallbacks_equal_python(r1: Robot, r1_tasks: list[Task]) -> None:
    """Infeasible steps take the same fallback with the same solution: a previous pelvis
    velocity far above the speed cap makes the acceleration slabs contradictory (status -1,
    the acceleration cap dropped); the pelvis 10 cm off its anchored pose makes the feet's
    correction drive the CoM out faster than the caps can compensate (status -2, the CoM rows
    dropped too); joint-limit margins wider than the ranges make every joint bound and leg row
    contradictory (status -3, x = 0)."""
    task = r1_tasks[0]
    t = task.control_times_s(WbikCfg().dt_s)
    hands = hand_references(r1, task, t, r1.q_home)
    cases = [  # (cfg, previous pelvis velocity [m/s], pelvis offset [m], expected status)
        (WbikCfg(), np.array([1.0, 0.0, 0.0]), 0.0, -1),
        (WbikCfg(), None, -0.1, -2),
        (WbikCfg(joint_limit_margin_rad=5.0), None, 0.0, -3),
    ]
    for cfg, v_prev, dx, expected in cases:
        py, fa = WholeBodyIK(r1, cfg), FastWholeBodyIK(r1, cfg)
        py.reset(r1.q_home.copy())
        fa.reset(r1.q_home.copy())
        q = r1.q_home.copy()
        q[0] += dx
        if v_prev is not None:
            py.v_pelvis_prev = v_prev.copy()
            fa.v_pelvis_prev = v_prev.copy()
        a, b = py.step(q, hands.at(30)), fa.step(q, hands.at(30))
        assert a.status == expected
        assert _worst(a, b) < TOL


def test_fast_diff_ik_refuses_like_python(r1: Robot) -> None:
    """Unknown modes and missing body references raise ValueError, as in Python."""
    ik = FastWholeBodyIK(r1)
    ik.reset(r1.q_home.copy())
    ref = HandsRef(np.tile(np.eye(4), (2, 1, 1)), np.zeros((2, 6)))
    with pytest.raises(ValueError, match="unknown mode"):
        ik.step(r1.q_home.copy(), ref, "nope")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="body"):
        ik.step(r1.q_home.copy(), ref, "soft")
    with pytest.raises(ValueError, match="body_next"):
        ik.step(r1.q_home.copy(), ref, "hard")


@pytest.fixture(scope="module", params=["r1", "g1"])
def rollout_record(request: pytest.FixtureRequest) -> tuple[Robot, RolloutRecord]:
    """A full-dynamics b1 rollout of the first main-shard episode (torque executor)."""
    robot = request.getfixturevalue(request.param)
    task = _shard_tasks(request.param, 1)[0]
    return robot, rollout(robot, task, "b1", measure_bare_physics=False)


def _compare_torque(
    robot: Robot,
    rec: RolloutRecord,
    cfg: TorqueQpCfg | None = None,
    a_ref: bool = False,
    steps: int | None = None,
) -> float:
    """Feed both torque QPs the states and references of a rollout, in order (each keeps its
    own warm start). Returns the largest difference in tau, a and the corner forces."""
    py, fa = TorqueQP(robot, cfg), FastTorqueQP(robot, cfg)
    py.reset(rec.q[0])
    fa.reset(rec.q[0])
    worst = 0.0
    for k in range(min(len(rec.q) - 1, steps or len(rec.q))):
        args = (rec.q[k], rec.v[k], rec.q_ref[k + 1], rec.v_ref[k + 1])
        extra = 0.1 * rec.v_ref[k + 1] if a_ref else None
        a, b = py.solve(*args, extra), fa.solve(*args, extra)
        assert a.status == b.status
        for f in ("tau_nm", "a", "f_corners_n"):
            worst = max(worst, float(np.abs(getattr(a, f) - getattr(b, f)).max()))
    return worst


def test_torque_qp_equals_python_on_rollout_states(
    rollout_record: tuple[Robot, RolloutRecord],
) -> None:
    """On every state of a full-dynamics rollout (q, v and the diff-IK reference the rollout
    handed the torque QP), the fast torque QP returns the Python torques, accelerations and
    corner forces to 1e-8 (absolute: N m, rad/s^2, N) and the same status."""
    robot, rec = rollout_record
    assert len(rec.q) > 400 and not rec.fell.any()
    assert _compare_torque(robot, rec) < TOL


def test_torque_qp_variants_equal_python(rollout_record: tuple[Robot, RolloutRecord]) -> None:
    """The feed-forward acceleration and the soft-feet variant (feet as weighted tasks, not
    equalities) also match to 1e-8."""
    robot, rec = rollout_record
    assert _compare_torque(robot, rec, a_ref=True, steps=150) < TOL
    assert _compare_torque(robot, rec, TorqueQpCfg(hard_feet=False), steps=150) < TOL
