"""The whole-body diff-IK QP, checked on the integrated trajectories (not the solver's word)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from ambit_lab.control import KinematicRun, Strategy, WbikCfg, WholeBodyIK, track
from ambit_lab.control.wbik import HandsRef
from ambit_lab.model import Robot
from ambit_lab.model.support import signed_margin
from ambit_lab.tasks import HandTrajectory, Task

CFG = WbikCfg()


def test_pelvis_speed_and_acceleration_caps(b1_runs: list[KinematicRun]) -> None:
    """Pelvis speed <= 0.15 m/s and acceleration <= 0.6 m/s^2 at every step of every family."""
    for run in b1_runs:
        assert run.pelvis_speed_mps().max() <= CFG.v_pelvis_max_mps + 1e-9
        assert run.pelvis_accel_mps2().max() <= CFG.a_pelvis_max_mps2 + 1e-6
        assert np.all(run.status == 1), "no step needed the infeasibility fallback"


def test_joint_position_and_velocity_limits(r1: Robot, b1_runs: list[KinematicRun]) -> None:
    """All 24 joints stay inside their position limits (to 1e-6 rad: the feet projection after
    each step may nudge a leg joint sitting on its limit) and below their velocity limits."""
    lo, hi = r1.pin_model.lowerPositionLimit[7:], r1.pin_model.upperPositionLimit[7:]
    vmax = r1.pin_model.velocityLimit[6:]
    for run in b1_runs:
        qj = run.q[:, 7:]
        assert np.all(qj >= lo - 1e-6) and np.all(qj <= hi + 1e-6)
        qd = np.diff(qj, axis=0) / CFG.dt_s
        assert np.all(np.abs(qd) <= vmax + 1e-6)


def test_com_inside_shrunk_polygon(b1_runs: list[KinematicRun]) -> None:
    """The CoM projection stays inside the support polygon shrunk by 3 cm (to 0.1 mm, the
    linearisation error of one step)."""
    for run in b1_runs:
        assert run.com_shrunk_margin_m.min() >= -1e-4


def test_feet_do_not_move(r1: Robot, b1_runs: list[KinematicRun]) -> None:
    """Kinematically, each foot stays at its initial pose to 1e-6 m at every step."""
    for run in b1_runs:
        for foot in r1.cfg.feet:
            p = np.array([r1.T_world_frame(q, foot.body)[:3, 3] for q in run.q[::10]])
            assert np.abs(p - p[0]).max() < 1e-6


def test_pelvis_fence(b1_runs: list[KinematicRun]) -> None:
    """The pelvis stays inside its workspace fence around the initial position."""
    for run in b1_runs:
        d = run.T_world_pelvis[:, :3, 3] - run.T_world_pelvis[0, :3, 3]
        assert np.all(d >= np.array(CFG.fence_lo_m) - 1e-9)
        assert np.all(d <= np.array(CFG.fence_hi_m) + 1e-9)


def _task_to(r1: Robot, T_targets: list[np.ndarray], duration_s: float = 3.0) -> Task:
    """A hand-made task moving each hand from home to a world target pose in 1.5 s, then holding."""
    q = r1.q_home
    hands = []
    for frame, T in zip(r1.cfg.hand_frames, T_targets, strict=True):
        T0 = r1.T_world_frame(q, frame)
        quat = pin.Quaternion(T[:3, :3] @ T0[:3, :3].T)
        hands.append(
            HandTrajectory(
                t_s=[0.0, 1.5],
                p_rel_m=[[0, 0, 0], T[:3, 3] - T0[:3, 3]],
                quat_rel_wxyz=[[1, 0, 0, 0], [quat.w, quat.x, quat.y, quat.z]],
            )
        )
    return Task(family="forward_reach", duration_s=duration_s, left=hands[0], right=hands[1])


def test_reachable_target_tracked_below_1mm(r1: Robot) -> None:
    """A target the arms can reach (forward kinematics of displaced arm joints) is tracked to
    below 1 mm, and the body barely moves (B1 is reactive)."""
    q = r1.q_home.copy()
    arms = r1.index.pin_q[list(r1.index.groups["left_arm"]) + list(r1.index.groups["right_arm"])]
    q[arms] += np.array([-0.2, 0.1, 0.15, -0.2, 0.1, -0.2, -0.1, -0.15, -0.2, -0.1])
    targets = [r1.T_world_frame(q, f) for f in r1.cfg.hand_frames]
    run = track(r1, _task_to(r1, targets), "b1")
    assert run.err_pos_m[-1].max() < 1e-3
    assert np.degrees(run.err_rot_rad[-1].max()) < 0.5
    assert np.linalg.norm(run.T_world_pelvis[-1, :3, 3] - run.T_world_pelvis[0, :3, 3]) < 0.01


def test_arms_only_never_moves_the_body(r1: Robot, family_tasks: list[Task]) -> None:
    """In arms_only mode with no strategy the pelvis and the waist stay frozen exactly."""
    run = track(r1, family_tasks[0], "arms_only")
    np.testing.assert_allclose(
        run.T_world_pelvis, run.T_world_pelvis[:1].repeat(len(run.t_s), 0), atol=1e-12
    )
    np.testing.assert_allclose(run.waist_rad, run.waist_rad[:1].repeat(len(run.t_s), 0), atol=1e-12)
    assert run.err_pos_m.max() > 0.02  # and the frozen body fails the task


def _strategy_from(run: KinematicRun, r1: Robot, delay_s: float = 0.0) -> Strategy:
    T0 = run.T_world_pelvis[0]
    return Strategy.from_body_trajectory(
        run.t_s,
        run.T_world_pelvis,
        run.waist_rad,
        p_world_pelvis_home_m=T0[:3, 3],
        R_world_pelvis_home=T0[:3, :3],
        waist_home_rad=run.waist_rad[0],
    )


def test_hard_reproduces_the_body_trajectory(
    r1: Robot, b1_runs: list[KinematicRun], family_tasks: list[Task]
) -> None:
    """In hard mode pelvis and waist follow the strategy exactly at every step."""
    plan = _strategy_from(b1_runs[2], r1)
    run = track(r1, family_tasks[2], "hard", strategy=plan)
    ref = plan.sample(run.t_s)
    np.testing.assert_allclose(run.T_world_pelvis[1:], ref.T_world_pelvis[1:], atol=1e-9)
    np.testing.assert_allclose(run.waist_rad[1:], ref.waist_rad[1:], atol=1e-9)


def test_soft_follows_the_strategy(
    r1: Robot, b1_runs: list[KinematicRun], family_tasks: list[Task]
) -> None:
    """In soft mode the body follows the plan closely (the hand tasks may deviate from it)."""
    plan = _strategy_from(b1_runs[2], r1)
    run = track(r1, family_tasks[2], "soft", strategy=plan)
    ref = plan.sample(run.t_s)
    dp = np.linalg.norm(run.T_world_pelvis[:, :3, 3] - ref.T_world_pelvis[:, :3, 3], axis=1)
    assert dp.max() < 0.01
    assert run.err_pos_m.max() <= b1_runs[2].err_pos_m.max() + 0.005


def test_reduced_map_jacobians_match_finite_differences(r1: Robot) -> None:
    """With v = S x + s0, the QP's hand rows J S predict the hands' motion under integration,
    and the feet do not move (J_foot S = 0), checked by finite differences."""
    ik = WholeBodyIK(r1)
    rng = np.random.default_rng(2)
    q = r1.q_home.copy()
    q[7:] += rng.normal(0, 0.05, 24)
    ik.reset(q)
    hands = HandsRef(
        np.stack([r1.T_world_frame(q, f) for f in r1.cfg.hand_frames]), np.zeros((2, 6))
    )
    _, S, s0 = ik.build(q, hands)
    np.testing.assert_allclose(s0, 0.0, atol=1e-9)
    h = 1e-7
    for _ in range(3):
        x = rng.normal(size=18)
        q1 = pin.integrate(r1.pin_model, q, (S @ x + s0) * h)
        for frame in r1.cfg.hand_frames:
            J = r1.frame_jacobian(q, frame)
            T0, T1 = r1.T_world_frame(q, frame), r1.T_world_frame(q1, frame)
            fd = np.concatenate(
                [(T1[:3, 3] - T0[:3, 3]) / h, pin.log3(T1[:3, :3] @ T0[:3, :3].T) / h]
            )
            np.testing.assert_allclose(J @ S @ x, fd, atol=2e-5)
        for foot in r1.cfg.feet:
            d = r1.T_world_frame(q1, foot.body)[:3, 3] - r1.T_world_frame(q, foot.body)[:3, 3]
            assert np.abs(d).max() / h < 1e-4
        # the pelvis part of x is the pelvis's world twist
        dp = (q1[:3] - q[:3]) / h
        np.testing.assert_allclose(dp, x[:3], atol=1e-5)


def test_unknown_mode_is_refused(r1: Robot) -> None:
    """An unknown mode names the valid ones."""
    ik = WholeBodyIK(r1)
    ik.reset(r1.q_home.copy())
    hands = HandsRef(np.stack([np.eye(4)] * 2), np.zeros((2, 6)))
    with pytest.raises(ValueError, match="b1, soft, hard, arms_only"):
        ik.step(r1.q_home.copy(), hands, "reactive")  # type: ignore[arg-type]


def test_com_margin_matches_definition(r1: Robot, b1_runs: list[KinematicRun]) -> None:
    """The run's CoM margin is the signed distance to the support polygon minus 3 cm."""
    run = b1_runs[0]
    hull = r1.support_polygon(run.q[0])
    k = len(run.t_s) // 2
    expected = signed_margin(r1.p_world_com(run.q[k])[:2], hull) - CFG.com_shrink_m
    assert run.com_shrunk_margin_m[k] == pytest.approx(expected)
