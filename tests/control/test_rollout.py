"""Full-dynamics rollouts in MuJoCo under the torque QP and the PD executor, and their
validity labels."""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ambit_lab.control.model_changes import WristPayload
from ambit_lab.control.record import RolloutRecord
from ambit_lab.control.rollout import Push, rollout
from ambit_lab.control.tolerance import MILD, STRICT
from ambit_lab.control.validity import validity, validity_all
from ambit_lab.model import Robot
from ambit_lab.tasks import HandTrajectory, Task, save_task_file

STILL = HandTrajectory(t_s=[0.0], p_rel_m=[[0, 0, 0]], quat_rel_wxyz=[[1, 0, 0, 0]])


def _move(p_left, p_right, t_reach: float = 1.5, duration_s: float = 3.0) -> Task:
    def hand(p):
        return HandTrajectory(
            t_s=[0.0, t_reach], p_rel_m=[[0, 0, 0], p], quat_rel_wxyz=[[1, 0, 0, 0], [1, 0, 0, 0]]
        )

    return Task(
        family="forward_reach", duration_s=duration_s, left=hand(p_left), right=hand(p_right)
    )


@pytest.fixture(scope="module")
def standing(r1: Robot) -> RolloutRecord:
    task = Task(family="forward_reach", duration_s=5.0, left=STILL, right=STILL)
    return rollout(r1, task, "b1")


@pytest.fixture(scope="module")
def reach_task() -> Task:
    """A 12 cm forward reach: B1 recruits the body a little and tracks it."""
    return _move([0.12, 0.0, 0.0], [0.12, 0.0, 0.0])


@pytest.fixture(scope="module")
def reach(r1: Robot, reach_task: Task) -> RolloutRecord:
    return rollout(r1, reach_task, "b1")


def test_standing_still(r1: Robot, standing: RolloutRecord) -> None:
    """Standing for 5 s under the torque QP: pelvis drift below 1 mm, no foot slip, and the
    vertical contact force MuJoCo applies sums to the robot's weight within 1%."""
    drift = np.linalg.norm(standing.q[:, :3] - standing.q[0, :3], axis=1).max()
    assert drift < 1e-3
    assert standing.foot_disp_m.max() < 1e-3
    fz = standing.f_feet_n[-100:, :, 2].sum(axis=1).mean()
    assert fz == pytest.approx(r1.mass_kg * 9.81, rel=0.01)
    assert all(v.valid for v in validity_all(standing, r1).values())


def test_reach_within_mild(r1: Robot, reach: RolloutRecord) -> None:
    """A forward reach that B1 can do is executed within the mild tolerance, every criterion
    passing; the body was recruited (the pelvis moved)."""
    v = validity(reach, r1, MILD)
    assert v.valid, v.failed
    assert np.linalg.norm(reach.q[-1, :3] - reach.q[0, :3]) > 0.01


def test_pd_executor_falls(r1: Robot, reach_task: Task) -> None:
    """The same recruiting task under the joint PD executor topples the robot; the record says
    so ("no_fall" fails, with its time)."""
    rec = rollout(r1, reach_task, "b1", executor="pd")
    assert rec.fell.any()
    v = validity(rec, r1, MILD)
    assert not v.valid and "no_fall" in v.failed
    fall = next(c for c in v.criteria if c.name == "no_fall")
    assert fall.first_fail_s is not None and 0.0 < fall.first_fail_s < reach_task.duration_s


def test_push_that_topples_is_a_fall(r1: Robot) -> None:
    """A 0.1 s, 400 N push on the pelvis knocks the standing robot over: labelled fallen."""
    task = Task(family="forward_reach", duration_s=3.0, left=STILL, right=STILL)
    rec = rollout(r1, task, "b1", push=Push(t_s=0.5, force_n=(400.0, 0.0, 0.0), duration_s=0.1))
    assert rec.fell.any()
    v = validity(rec, r1, MILD)
    assert "no_fall" in v.failed and "com_inside_support" in v.failed
    assert rec.meta["fall_time_s"] > 0.5


def test_small_push_is_rejected(r1: Robot) -> None:
    """A small push is absorbed: no fall, still valid."""
    task = Task(family="forward_reach", duration_s=3.0, left=STILL, right=STILL)
    rec = rollout(r1, task, "b1", push=Push(t_s=0.5, force_n=(20.0, 0.0, 0.0), duration_s=0.1))
    assert not rec.fell.any()
    assert validity(rec, r1, STRICT).valid


def test_unreachable_target_fails_only_the_hands(r1: Robot) -> None:
    """A 45 cm forward reach is beyond the whole body at 0.15 m/s: the hand criterion fails
    (with its time) while balance, contacts and limits pass."""
    rec = rollout(r1, _move([0.45, 0.0, 0.0], [0.45, 0.0, 0.0]), "b1")
    v = validity(rec, r1, MILD)
    assert v.failed == ["hands_within_tolerance"]
    hands = v.criteria[0]
    assert hands.first_fail_s is not None and hands.value > MILD.pos_m


def test_hands_into_the_thighs_collide(r1: Robot) -> None:
    """Hands driven down and inward into the thighs make robot-robot contacts: self-collision
    fails (the diff-IK has no collision avoidance), and the record names the bodies that
    touched: first a shoulder against the torso (a fraction of a millimetre), then each wrist
    against its knee."""
    rec = rollout(r1, _move([0.0, -0.1, -0.3], [0.0, 0.1, -0.3]), "b1")
    v = validity(rec, r1, MILD)
    assert rec.self_collisions.max() > 0
    assert "no_self_collision" in v.failed
    report = rec.meta["self_collision"]
    first = report["first"]
    assert first["t_s"] == pytest.approx(rec.t_s[np.argmax(rec.self_collisions > 0)])
    pairs = {tuple(p["bodies"]) for p in report["pairs"]}
    assert tuple(first["bodies"]) in pairs
    assert {
        ("left_knee_link", "left_wrist_roll_link"),
        ("right_knee_link", "right_wrist_roll_link"),
    } <= pairs
    for p in report["pairs"]:
        assert 0 < p["steps"] <= int((rec.self_collisions > 0).sum())
        assert p["max_depth_m"] > 0


def test_standing_has_no_self_collision_report(standing: RolloutRecord) -> None:
    """A run without robot-robot contact records no colliding bodies."""
    assert standing.self_collisions.max() == 0
    assert standing.meta["self_collision"] is None


def test_heavy_payload_saturates_torques(r1: Robot, reach_task: Task) -> None:
    """An unmodelled 6 kg payload on each wrist drives arm torques to their limits in more than
    5% of the steps."""
    rec = rollout(r1, reach_task, "b1", changes=(WristPayload(mass_kg=6.0),))
    v = validity(rec, r1, MILD)
    assert "torque_saturation" in v.failed
    assert rec.meta["changes"][0]["mass_kg"] == 6.0


@pytest.mark.parametrize(
    ("field", "value", "criterion"),
    [
        ("com_support_margin_m", -0.01, "com_inside_support"),
        ("foot_disp_m", 0.025, "no_slip"),
        ("fell", True, "no_fall"),
        ("self_collisions", 1, "no_self_collision"),
    ],
)
def test_each_criterion_on_an_edited_record(
    r1: Robot, reach: RolloutRecord, field: str, value: object, criterion: str
) -> None:
    """The verdict logic on a valid record edited to break one criterion from t = 1.0 s: that
    criterion alone fails, first at 1.0 s."""
    arrays = {
        f.name: np.copy(getattr(reach, f.name))
        for f in dataclasses.fields(reach)
        if f.name != "meta"
    }
    k = int(np.argmin(np.abs(reach.t_s - 1.0)))
    arrays[field][k:] = value
    edited = RolloutRecord(**arrays, meta=reach.meta)
    v = validity(edited, r1, MILD)
    assert v.failed == [criterion]
    failed = next(c for c in v.criteria if c.name == criterion)
    assert failed.first_fail_s == pytest.approx(reach.t_s[k])


def test_joint_limits_on_an_edited_record(r1: Robot, reach: RolloutRecord) -> None:
    """A joint past its position limit, or faster than its velocity limit, fails that check."""
    hi = r1.pin_model.upperPositionLimit[7 + 3]
    q = reach.q.copy()
    q[200:, 7 + 3] = hi + 0.05
    v_edit = reach.v.copy()
    v_edit[300, 6 + 5] = r1.pin_model.velocityLimit[6 + 5] + 1.0
    edited = dataclasses.replace(reach, q=q, v=v_edit)
    failed = validity(edited, r1, MILD).failed
    assert "joint_position_limits" in failed and "joint_velocity_limits" in failed


def test_record_round_trip(reach: RolloutRecord, tmp_path: Path) -> None:
    """A record saves and loads unchanged, with its configuration."""
    path = reach.save(tmp_path / "rec.npz")
    back = RolloutRecord.load(path)
    np.testing.assert_array_equal(back.q, reach.q)
    np.testing.assert_array_equal(back.tau_saturated, reach.tau_saturated)
    assert back.meta["cfg"]["torque"]["mu"] == 0.7 and back.meta["mode"] == "b1"
    assert not list(tmp_path.glob(".*"))  # no temporary files left


def test_rollout_cli(reach_task: Task, tmp_path: Path) -> None:
    """`ambit rollout --json --record --rrd` prints validity, timings, and writes both files."""
    task_path = tmp_path / "task.json"
    save_task_file(reach_task, task_path)
    out = subprocess.run(
        [
            str(Path(sys.executable).parent / "ambit"),
            "rollout",
            "--task-file",
            str(task_path),
            "--mode",
            "b1",
            "--json",
            "--record",
            str(tmp_path / "r.npz"),
            "--rrd",
            str(tmp_path / "r.rrd"),
        ],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "COLUMNS": "200"},
    )
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout)
    assert summary["validity"]["mild"]["valid"]
    assert summary["wall_time_s"] > summary["bare_physics_s"] > 0
    assert (tmp_path / "r.npz").is_file() and (tmp_path / "r.rrd").stat().st_size > 10_000
