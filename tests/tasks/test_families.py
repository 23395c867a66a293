"""The five task families: valid tasks, starts at the initial pose, config-driven ranges, and a
transport arc that keeps the hands' relative pose."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from ambit_lab.tasks import (
    DURATION_RANGE_S,
    FAMILY_NAMES,
    TaskSuiteCfg,
    TransportArcRanges,
    build_task,
    sample_task,
)
from ambit_lab.tasks.so3 import quat_angle_rad, quat_from_rotvec, quat_to_matrix

CFG = TaskSuiteCfg()
N_PER_FAMILY = 40


def _pose(rotvec: list[float], p_m: list[float]) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = quat_to_matrix(quat_from_rotvec(rotvec))
    T[:3, 3] = p_m
    return T


@pytest.mark.parametrize("family", FAMILY_NAMES)
def test_family_tasks_are_valid(family: str) -> None:
    """Every family draws tasks with T in [3, 6] s that start at zero offset, at rest, end by T,
    and move (a hand goes at least 5 cm or 5 deg)."""
    rng = np.random.default_rng(1)
    for _ in range(N_PER_FAMILY):
        task = sample_task(CFG, family, rng)
        assert task.family == family
        assert DURATION_RANGE_S[0] <= task.duration_s <= DURATION_RANGE_S[1]
        t = task.control_times_s(0.01)
        s = task.sample(t)
        moved = 0.0
        for hand in (s.left, s.right):
            np.testing.assert_allclose(hand.p_m[0], 0.0, atol=1e-15)
            np.testing.assert_allclose(hand.quat_wxyz[0], [1, 0, 0, 0], atol=1e-15)
            np.testing.assert_allclose(hand.v_mps[[0, -1]], 0.0, atol=1e-12)
            moved = max(moved, np.linalg.norm(hand.p_m, axis=1).max() / 0.05)
            moved = max(moved, quat_angle_rad(hand.quat_wxyz).max() / np.radians(5))
            assert np.all(np.isfinite(hand.a_mps2))
        assert moved >= 1.0
        assert max(task.left.end_time_s, task.right.end_time_s) <= task.duration_s


def test_sampling_is_deterministic_in_the_rng() -> None:
    """The same rng state gives the same task; parameters alone rebuild it."""
    for family in FAMILY_NAMES:
        a = sample_task(CFG, family, np.random.default_rng(7))
        b = sample_task(CFG, family, np.random.default_rng(7))
        c = build_task(family, json.loads(json.dumps(dict(a.params))), duration_s=a.duration_s)
        for other in (b, c):
            assert dict(other.params) == dict(a.params)
            assert a.left.same_waypoints(other.left) and a.right.same_waypoints(other.right)
            np.testing.assert_array_equal(a.left.pivot_m, other.left.pivot_m)


def test_forward_reach_distance_follows_config() -> None:
    """The forward offset is drawn from the config's range: a custom range is respected."""
    cfg = dataclasses.replace(
        CFG, forward_reach=dataclasses.replace(CFG.forward_reach, forward_m=(0.5, 0.5))
    )
    task = sample_task(cfg, "forward_reach", np.random.default_rng(0))
    final = task.sample([task.duration_s])
    mean_x = 0.5 * (final.left.p_m[0, 0] + final.right.p_m[0, 0])
    assert mean_x == pytest.approx(0.5)


def test_low_reach_goes_down() -> None:
    """Low targets end within the configured drop range (mean of the hands) below the initial
    hand height."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        task = sample_task(CFG, "low_reach", rng)
        s = task.sample([task.duration_s])
        drop = -0.5 * (s.left.p_m[0, 2] + s.right.p_m[0, 2])
        lo, hi = CFG.low_reach.drop_m
        assert lo - 1e-12 <= drop <= hi + 1e-12


@pytest.mark.parametrize("hand_sep_m", [0.30, 0.22, 0.41])
def test_transport_arc_keeps_relative_pose(hand_sep_m: float) -> None:
    """The hands' relative pose T_left^-1 T_right stays constant to 1e-9 in the world targets,
    whatever the actual initial hand separation."""
    rng = np.random.default_rng(5)
    T_l0 = _pose([0.1, -0.3, 0.2], [0.32, 0.5 * hand_sep_m, 0.85])
    T_r0 = _pose([-0.2, 0.1, -0.1], [0.30, -0.5 * hand_sep_m, 0.87])
    for _ in range(10):
        task = sample_task(CFG, "transport_arc", rng)
        assert task.rigid
        T_l, T_r = task.targets_world(T_l0, T_r0, task.control_times_s(0.01))
        rel = np.linalg.inv(T_l) @ T_r
        np.testing.assert_allclose(rel, np.broadcast_to(rel[0], rel.shape), atol=1e-9)
        # The box turns about a vertical axis: the hands' final yaw offset is the arc angle.
        R_end = T_l[-1, :3, :3] @ T_l0[:3, :3].T
        yaw = np.degrees(np.arctan2(R_end[1, 0], R_end[0, 0]))
        assert yaw == pytest.approx(task.params["arc_deg"])
        lo, hi = CFG.transport_arc.arc_deg
        assert lo <= abs(yaw) <= hi


def test_transport_arc_sample_is_rigid_at_nominal_separation() -> None:
    """Task.sample (stored pivots) is rigid for hands at the nominal separation."""
    task = sample_task(CFG, "transport_arc", np.random.default_rng(2))
    sep = TransportArcRanges().hand_sep_y_m
    s = task.sample(task.control_times_s(0.01))
    d = (np.array([0, -sep, 0]) + s.right.p_m - s.left.p_m)[:, None, :]  # (N, 1, 3) world
    d_left = (d @ quat_to_matrix(s.left.quat_wxyz))[:, 0, :]  # R_rel^T d: in the start frame
    np.testing.assert_allclose(d_left, np.broadcast_to([0, -sep, 0], d_left.shape), atol=1e-12)


def test_narrow_ranges_are_inside_main_ranges() -> None:
    """The narrow suite's every range is the central half of the main one's."""
    narrow = CFG.narrow()
    for family in FAMILY_NAMES:
        main_r, narrow_r = CFG.ranges(family), narrow.ranges(family)
        for name, value in vars(main_r).items():
            if isinstance(value, tuple):
                lo, hi = getattr(narrow_r, name)
                assert value[0] <= lo <= hi <= value[1]
                assert hi - lo == pytest.approx(0.5 * (value[1] - value[0]))
    assert narrow.duration_range_s == CFG.duration_range_s


def test_cfg_round_trips_through_json() -> None:
    """TaskSuiteCfg.to_dict / from_dict round-trip through JSON, narrow variant included."""
    for cfg in (CFG, CFG.narrow()):
        assert TaskSuiteCfg.from_dict(json.loads(json.dumps(cfg.to_dict()))) == cfg


def test_bad_cfg_is_refused() -> None:
    """A duration range outside [3, 6] s, an empty range, a fraction above 1 and an infeasible
    traversal timing are refused."""
    with pytest.raises(ValueError, match="duration_range_s"):
        TaskSuiteCfg(duration_range_s=(2.0, 6.0))
    fr = CFG.forward_reach
    with pytest.raises(ValueError, match=r"forward_reach\.forward_m: empty range"):
        TaskSuiteCfg(forward_reach=dataclasses.replace(fr, forward_m=(0.4, 0.1)))
    with pytest.raises(ValueError, match="reach_frac"):
        TaskSuiteCfg(forward_reach=dataclasses.replace(fr, reach_frac=(0.5, 1.2)))
    tr = dataclasses.replace(CFG.traversal, easy_hold_s=(0.2, 2.0))
    with pytest.raises(ValueError, match="traversal: easy_frac"):
        TaskSuiteCfg(traversal=tr)
