"""The analysis recovers what is put into a log, and flags logs that do not match their plan."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ambit_lab.hardware import (
    CommandFile,
    EncoderLog,
    HardwareError,
    LogHeader,
    SupportedRobot,
    SupportedSimCfg,
    analyze,
    feedforward_effect,
    results_table,
)
from ambit_lab.hardware.figures import feedforward_figure, gravity_offset_figure, hardware_figure
from ambit_lab.hardware.rerun_log import write_rrd
from ambit_lab.model import Robot


def _perfect_log(r1: Robot, cmd: CommandFile, offset_rad: dict[str, float]) -> EncoderLog:
    """A log at 500 Hz that tracks the plan exactly except for constant joint offsets."""
    t = np.arange(0, round(cmd.duration_s * 500) + 1) * 2_000_000 / 1e9
    q, dq, tau = cmd.interpolate(t)
    q_meas = q.copy()
    for name, value in offset_rad.items():
        q_meas[:, r1.index.joint_names.index(name)] -= value
    n = len(t)
    return EncoderLog(
        header=LogHeader(
            robot="r1",
            joint_names=r1.index.joint_names,
            command_sha256=cmd.sha256,
            supported=True,
            simulated=True,
            source="test",
        ),
        t_s=t,
        q_rad=q_meas,
        dq_radps=dq,
        tau_est_nm=np.zeros_like(q),
        q_cmd_rad=q,
        dq_cmd_radps=dq,
        tau_ff_nm=tau,
        kp_nm_per_rad=np.tile(cmd.kp_nm_per_rad, (n, 1)),
        kd_nms_per_rad=np.tile(cmd.kd_nms_per_rad, (n, 1)),
        imu_quat_wxyz=np.tile([1.0, 0, 0, 0], (n, 1)),
        imu_gyro_radps=np.zeros((n, 3)),
        imu_acc_mps2=np.tile([0, 0, 9.81], (n, 1)),
    )


def test_recovers_an_injected_constant_joint_offset(r1: Robot, arm_bump: CommandFile) -> None:
    """A constant 10 mrad offset injected on the left elbow comes back as that joint's error
    (and nowhere else), moves only the left hand, and leaves the pelvis on its plan."""
    a = analyze(r1, _perfect_log(r1, arm_bump, {"left_elbow_joint": 0.010}), arm_bump)
    j = r1.index.joint_names.index("left_elbow_joint")
    err = a.series.joint_err_rad
    assert np.allclose(err[:, j], 0.010, atol=1e-12)
    assert np.allclose(np.delete(err, j, axis=1), 0.0, atol=1e-12)
    assert a.joint_err_max_rad == pytest.approx(0.010)
    assert a.joint_err_median_rad == 0.0  # 23 of 24 joints are exact
    hand = a.series.hand_err_m
    assert np.all(hand[:, 1] < 1e-12) and np.all(hand[:, 0] > 1e-3)
    assert a.pelvis_meas_peak_m == pytest.approx(a.pelvis_cmd_peak_m, abs=1e-12)
    assert a.command_vs_plan_max_rad < 1e-12


def test_leg_offset_moves_the_pelvis(r1: Robot, arm_bump: CommandFile) -> None:
    """An offset on both knees shows up as pelvis excursion with the feet as the fixed frame."""
    log = _perfect_log(r1, arm_bump, {"left_knee_joint": 0.05, "right_knee_joint": 0.05})
    a = analyze(r1, log, arm_bump)
    assert a.pelvis_meas_peak_m > 0.005 > a.pelvis_cmd_peak_m


def test_refuses_a_log_of_another_file(r1: Robot, arm_bump: CommandFile, make_bump: object) -> None:
    """Analysing a log against a plan it did not execute is refused, naming both seals."""
    other = make_bump({"left_elbow_joint": -0.2})  # type: ignore[operator]
    with pytest.raises(HardwareError, match="command file this log was recorded with"):
        analyze(r1, _perfect_log(r1, arm_bump, {}), other)


def test_simulated_run_table_figures_and_rrd(
    r1: Robot, arm_bump: CommandFile, tmp_path: Path
) -> None:
    """A simulated pair (without, with feed-forward) gives a table row each, feed-forward lowers
    the arm error, the gravity prediction explains the offsets, and the figures and the rerun
    recording are written."""
    runs = [
        analyze(r1, SupportedRobot(r1, SupportedSimCfg(feedforward=ff)).run(arm_bump), arm_bump)
        for ff in (False, True)
    ]
    table = results_table(runs)
    assert list(table["ff"]) == [False, True] and len(table) == 2
    effect = feedforward_effect(*runs)
    assert effect["median_ratio"] < 0.5
    assert runs[0].gravity_offset_slope == pytest.approx(1.0, abs=0.2)
    assert runs[0].support_carried_weight
    assert len(hardware_figure(runs).data) == 6
    assert gravity_offset_figure(runs[0], r1.index.groups).data
    assert feedforward_figure([effect]).data
    log = SupportedRobot(r1).run(arm_bump)
    path = write_rrd(log, arm_bump, runs[0], tmp_path / "run.rrd")
    assert path.stat().st_size > 10_000
