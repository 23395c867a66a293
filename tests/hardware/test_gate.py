"""The gate: a file that respects every inflated margin passes; one that violates a margin is
refused with that reason (check, joint, time, margin); a broken seal is refused first."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from ambit_lab.hardware import (
    CommandFile,
    GateReport,
    SealError,
    gate_command,
    gate_file,
    make_command_file,
    save_command_file,
)
from ambit_lab.model import Robot


def _checks(report: GateReport) -> set[tuple[str, str | None]]:
    return {(f.check, f.joint) for f in report.failures}


def _variant(cmd: CommandFile, **arrays: object) -> CommandFile:
    """The same file with some arrays replaced, resealed (as a careless tool would write it)."""
    fields = {
        "t_s": cmd.t_s,
        "q_rad": cmd.q_rad,
        "dq_radps": cmd.dq_radps,
        "tau_ff_nm": cmd.tau_ff_nm,
        "kp_nm_per_rad": cmd.kp_nm_per_rad,
        "kd_nms_per_rad": cmd.kd_nms_per_rad,
    }
    return make_command_file(cmd.header, **{**fields, **arrays})


def test_file_within_all_margins_passes(r1: Robot, arm_bump: CommandFile) -> None:
    """An arm lift within every limit passes with a positive margin on every check."""
    report = gate_command(r1, arm_bump)
    assert report.passed, [f.message() for f in report.failures]
    assert all(m >= 0 for m, _ in report.worst_margin.values())
    assert {
        "gains",
        "home",
        "position",
        "velocity",
        "step",
        "torque",
        "contact",
        "balance",
        "feet",
    } <= set(report.worst_margin)


def test_home_violation(r1: Robot, arm_bump: CommandFile) -> None:
    """A file whose every sample is offset by 0.05 rad on one joint does not start at home."""
    j = r1.index.joint_names.index("left_wrist_roll_joint")
    q = arm_bump.q_rad.copy()
    q[:, j] += 0.05
    report = gate_command(r1, _variant(arm_bump, q_rad=q))
    assert _checks(report) == {("home", "left_wrist_roll_joint")}
    (f,) = report.failures
    assert f.time_s == 0.0 and f.margin == pytest.approx(0.02 - 0.05, abs=1e-6)


def test_position_violation(make_bump: Callable[..., CommandFile], r1: Robot) -> None:
    """An elbow bent to 2.1 rad (inside its 2.185 rad limit, outside the 10%-shrunk one) is
    refused on position, at the peak of the motion."""
    report = gate_command(r1, make_bump({"left_elbow_joint": 0.7}))
    assert _checks(report) == {("position", "left_elbow_joint")}
    (f,) = report.failures
    lo, hi = r1.joint_limits()
    j = r1.index.joint_names.index("left_elbow_joint")
    assert f.limit == 0.0 and f.margin == pytest.approx(hi[j] - 0.05 * (hi[j] - lo[j]) - 2.1, 1e-3)


def test_velocity_violation(r1: Robot, arm_bump: CommandFile) -> None:
    """A commanded velocity above half the limit on one joint, for three samples, is refused
    on velocity with the joint and the time of the worst sample."""
    j = r1.index.joint_names.index("right_shoulder_yaw_joint")
    dq = arm_bump.dq_radps.copy()
    v_half = 0.5 * r1.cfg.joints[j].v_max_radps
    dq[50:53, j] = [0.9 * v_half, 1.2 * v_half, 1.1 * v_half]
    report = gate_command(r1, _variant(arm_bump, dq_radps=dq))
    assert _checks(report) == {("velocity", "right_shoulder_yaw_joint")}
    (f,) = report.failures
    assert f.n_samples == 2 and f.time_s == pytest.approx(arm_bump.t_s[51])
    assert f.margin == pytest.approx(-0.2 * v_half, rel=1e-4)


def test_step_violation(r1: Robot, arm_bump: CommandFile) -> None:
    """A jump of 0.2 rad between two samples of a wrist (more than 0.5 v_max dt = 0.167 rad)
    is refused on step, whatever the file's dq says."""
    j = r1.index.joint_names.index("left_wrist_roll_joint")
    q = arm_bump.q_rad.copy()
    q[60:, j] += 0.2
    report = gate_command(r1, _variant(arm_bump, q_rad=q))
    assert ("step", "left_wrist_roll_joint") in _checks(report)
    step = next(f for f in report.failures if f.check == "step")
    assert step.n_samples == 1 and step.time_s == pytest.approx(arm_bump.t_s[60])
    assert {f.check for f in report.failures} <= {"step", "torque"}


def test_torque_violation(make_bump: Callable[..., CommandFile], r1: Robot) -> None:
    """A fast squat (hips -0.6, knees +1.0, ankles -0.4 rad and back in 1 s) needs more knee
    torque than 60% of the limit by inverse dynamics standing on the feet (held still, the
    same pose needs less): refused on torque for both knees."""
    offsets: dict[str, float] = {}
    for side in ("left", "right"):
        offsets |= {
            f"{side}_hip_pitch_joint": -0.6,
            f"{side}_knee_joint": 1.0,
            f"{side}_ankle_pitch_joint": -0.4,
        }
    assert gate_command(r1, make_bump(offsets, duration_s=3.0)).passed
    report = gate_command(r1, make_bump(offsets, duration_s=1.0))
    assert _checks(report) == {("torque", "left_knee_joint"), ("torque", "right_knee_joint")}
    f = report.failures[0]
    assert f.limit == pytest.approx(0.6 * 60.0) and f.value > f.limit


def test_balance_violation(make_bump: Callable[..., CommandFile], r1: Robot) -> None:
    """A slow lean on the ankles (0.06 rad over 3 s) keeps the CoM inside the feet but within
    1.5 x the planner's 3 cm margin of their edge: refused on balance only."""
    report = gate_command(
        r1, make_bump({"left_ankle_pitch_joint": 0.06, "right_ankle_pitch_joint": 0.06}, 3.0)
    )
    assert _checks(report) == {("balance", None)}
    (f,) = report.failures
    assert 0.0 < f.value < f.limit == pytest.approx(0.045)


def test_feedforward_violation(r1: Robot, arm_bump: CommandFile) -> None:
    """A feed-forward torque above 60% of an arm joint's limit is refused."""
    tau = np.zeros_like(arm_bump.q_rad)
    j = r1.index.joint_names.index("left_elbow_joint")
    tau[40, j] = 20.0
    report = gate_command(r1, _variant(arm_bump, tau_ff_nm=tau))
    assert _checks(report) == {("feedforward", "left_elbow_joint")}


def test_stiffer_gains_are_refused(r1: Robot, arm_bump: CommandFile) -> None:
    """A file asking for three times the hardware stiffness on one joint is refused on gains."""
    kp = arm_bump.kp_nm_per_rad.copy()
    kp[3] *= 3.0
    report = gate_command(r1, _variant(arm_bump, kp_nm_per_rad=kp))
    assert _checks(report) == {("gains", r1.index.joint_names[3])}
    assert report.failures[0].value == pytest.approx(3.0)


def test_wrong_robot_is_refused(r1: Robot, arm_bump: CommandFile) -> None:
    """A file written for another robot is refused on its header, naming both robots."""
    other = replace(arm_bump.header, robot="g1")
    report = gate_command(r1, _variant(CommandFile(**{**arm_bump.__dict__, "header": other})))
    assert _checks(report) == {("header", None)}
    assert "'g1'" in report.failures[0].message() and "'r1'" in report.failures[0].message()


def test_broken_seal_is_refused_before_anything(
    r1: Robot, arm_bump: CommandFile, tmp_path: Path
) -> None:
    """A file with a broken seal never reaches the checks: gate_file raises SealError."""
    path = save_command_file(arm_bump, tmp_path / "c.json")
    raw = path.read_bytes()
    path.write_bytes(raw.replace(b'"robot":"r1"', b'"robot":"r2"'))
    with pytest.raises(SealError):
        gate_file(r1, path)
