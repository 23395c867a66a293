"""Hand trajectories and tasks: validation, pivots, and world targets from initial hand poses."""

from __future__ import annotations

import numpy as np
import pytest

from ambit_lab.tasks import (
    HandTrajectory,
    Task,
    TaskValidationError,
    UnknownFamilyError,
    Waypoint,
)
from ambit_lab.tasks.so3 import quat_from_rotvec, quat_to_matrix

H_S = 1e-5


def _pose(rotvec: list[float], p_m: list[float]) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = quat_to_matrix(quat_from_rotvec(rotvec))
    T[:3, 3] = p_m
    return T


def _reach(
    p_m: tuple[float, float, float], t_s: float = 2.0, pivot_m: list[float] | None = None
) -> HandTrajectory:
    w, x, y, z = quat_from_rotvec([0.0, 0.4, 0.2]).tolist()
    return HandTrajectory.from_waypoints(
        [Waypoint(t_s=0.0), Waypoint(t_s=t_s, p_rel_m=p_m, quat_rel_wxyz=(w, x, y, z))],
        pivot_m=pivot_m,
    )


def _task(**kw: object) -> Task:
    args: dict[str, object] = {
        "family": "forward_reach",
        "duration_s": 4.0,
        "left": _reach((0.3, 0.0, 0.0)),
        "right": _reach((0.3, 0.0, 0.1)),
    }
    args.update(kw)
    return Task(**args)  # type: ignore[arg-type]


def test_targets_world_compose_offsets() -> None:
    """World targets are p0 + p_rel and R_rel @ R0, starting exactly at the initial poses."""
    task = _task()
    T_l0, T_r0 = _pose([0.1, 0.2, 0.3], [0.3, 0.2, 0.9]), _pose([-0.2, 0.0, 0.1], [0.3, -0.2, 0.9])
    t = task.control_times_s(0.01)
    assert len(t) == 401 and t[-1] == pytest.approx(4.0)
    T_l, T_r = task.targets_world(T_l0, T_r0, t)
    assert T_l.shape == T_r.shape == (401, 4, 4)
    np.testing.assert_allclose(T_l[0], T_l0, atol=1e-15)
    np.testing.assert_allclose(T_r[0], T_r0, atol=1e-15)
    s = task.sample(t)
    np.testing.assert_allclose(T_l[:, :3, 3], T_l0[:3, 3] + s.left.p_m)
    np.testing.assert_allclose(T_r[:, :3, :3], quat_to_matrix(s.right.quat_wxyz) @ T_r0[:3, :3])


def test_pivot_derivatives_match_finite_differences() -> None:
    """With a pivot, the hand's velocity and acceleration match differences of its position."""
    hand = _reach((0.1, 0.0, 0.05), pivot_m=[0.2, -0.15, 0.0])
    t = np.array([1.0 - H_S, 1.0, 1.0 + H_S])
    s = hand.sample(t)
    np.testing.assert_allclose(s.v_mps[1], (s.p_m[2] - s.p_m[0]) / (2 * H_S), atol=1e-8)
    np.testing.assert_allclose(s.a_mps2[1], (s.v_mps[2] - s.v_mps[0]) / (2 * H_S), atol=1e-6)
    np.testing.assert_allclose(hand.sample([0.0]).p_m, 0.0, atol=1e-15)


def test_arrays_are_read_only() -> None:
    """Waypoint arrays cannot be changed after construction."""
    hand = _reach((0.1, 0.0, 0.0))
    with pytest.raises(ValueError, match="read-only"):
        hand.p_rel_m[1, 0] = 1.0
    with pytest.raises(AttributeError, match="immutable"):
        hand.t_s = np.zeros(2)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"family": "reach"}, "family"),
        ({"duration_s": 2.5}, "duration_s"),
        ({"duration_s": float("nan")}, "duration_s"),
        ({"left": _reach((0.3, 0.0, 0.0), t_s=4.5)}, "left.waypoints[1].t"),
        ({"rigid": True}, "right.waypoints"),
        ({"params": {"x": [1, 2]}}, "params.x"),
    ],
)
def test_task_refuses_bad_fields(kwargs: dict[str, object], field: str) -> None:
    """An invalid task is refused with an error naming the field."""
    with pytest.raises(TaskValidationError) as info:
        _task(**kwargs)
    assert info.value.field == field
    assert str(info.value).startswith(field)


def test_unknown_family_lists_valid_ones() -> None:
    """An unknown family's error lists the five valid families."""
    with pytest.raises(UnknownFamilyError, match="forward_reach, low_reach, lateral_asym"):
        _task(family="nope")


@pytest.mark.parametrize(
    ("waypoints", "field"),
    [
        ([Waypoint(t_s=0.5)], "waypoints[0].t"),
        ([Waypoint(t_s=0.0, p_rel_m=(0.1, 0.0, 0.0))], "waypoints[0].p"),
        ([Waypoint(t_s=0.0, quat_rel_wxyz=(0.0, 1.0, 0.0, 0.0))], "waypoints[0].quat_wxyz"),
        (
            [Waypoint(t_s=0.0), Waypoint(t_s=1.0, quat_rel_wxyz=(1.3, 0, 0, 0))],
            "waypoints[1].quat_wxyz",
        ),
        ([Waypoint(t_s=0.0, hold_s=1.0), Waypoint(t_s=0.8)], "waypoints[1].t"),
        ([Waypoint(t_s=0.0, hold_s=-1.0)], "waypoints[0].hold_s"),
        ([Waypoint(t_s=0.0), Waypoint(t_s=1.0, p_rel_m=(np.inf, 0, 0))], "waypoints[1].p"),
    ],
)
def test_hand_refuses_bad_waypoints(waypoints: list[Waypoint], field: str) -> None:
    """An invalid waypoint list is refused with an error naming the waypoint and its field."""
    with pytest.raises(TaskValidationError) as info:
        HandTrajectory.from_waypoints(waypoints)
    assert info.value.field == field


def test_near_unit_quaternion_is_normalised() -> None:
    """A quaternion within 1e-3 of unit norm is accepted and normalised."""
    hand = HandTrajectory.from_waypoints(
        [Waypoint(t_s=0.0), Waypoint(t_s=1.0, quat_rel_wxyz=(1.0005, 0.0, 0.0, 0.0))]
    )
    np.testing.assert_allclose(np.linalg.norm(hand.quat_rel_wxyz, axis=1), 1.0, atol=1e-15)


def test_tasks_pickle_round_trip() -> None:
    """Tasks survive pickling (process pools and Ray ship them to workers) unchanged."""
    import pickle

    from ambit_lab.tasks import FAMILY_NAMES, TaskSuiteCfg, sample_task

    rng = np.random.default_rng(7)
    for family in FAMILY_NAMES:
        task = sample_task(TaskSuiteCfg(), family, rng)
        back = pickle.loads(pickle.dumps(task))
        t = np.linspace(0.0, task.duration_s, 37)
        assert back.family == task.family and back.rigid == task.rigid
        assert dict(back.params) == dict(task.params)
        np.testing.assert_array_equal(back.sample(t).left.p_m, task.sample(t).left.p_m)
        np.testing.assert_array_equal(
            back.sample(t).right.quat_wxyz, task.sample(t).right.quat_wxyz
        )
