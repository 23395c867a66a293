"""Analysis of an encoder log against the command file it executed (paper Sec. V-F, Table V).

Everything is computed over the trajectory phase of the file (between the ramps) unless noted;
the plan is the file's joint trajectory interpolated at the log's times.

- Pelvis excursion, feet as the fixed frame: the pelvis position the leg joints imply with
  both feet at their home placement (:mod:`ambit_lab.hardware.feet_frame`), its distance from
  the home pelvis position; commanded (plan) and measured (encoders) peaks.
- Hand error: forward kinematics of the encoders against forward kinematics of the plan, both
  with the feet as the fixed frame; position (both hands pooled: mean, p95, max) and rotation.
- Joint error ``|q_plan - q|`` over all 24 joints (median, max) and over the 10 arm joints.
- Correlations (Pearson, over samples) of the worse hand's error, and of the mean arm-joint
  error, with the commanded arm joint speed ``|dq_arm|`` and with the arm's gravity load
  ``sum |tau_g|`` over the arm joints.
- Gravity offset: a PD joint at rest holding ``tau_g`` settles at ``(tau_g - tau_ff) / kp``;
  predicted from the model (the encoders and the IMU orientation give the pose), observed as
  ``q_cmd - q``; medians of their magnitudes over the arm joints and samples, and the slope of
  observed on predicted (least squares through the origin; 1 when tau / kp explains it all).
- Support check over the whole log: peak ankle-pitch torque estimate and peak pelvis tilt from
  the vertical (IMU); the support carried the weight when both stay under the thresholds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd
import pinocchio as pin

from ambit_lab.hardware.command_file import CommandFile
from ambit_lab.hardware.exceptions import HardwareError
from ambit_lab.hardware.feet_frame import FeetFixedKinematics
from ambit_lab.hardware.log_schema import EncoderLog
from ambit_lab.model import Robot

ARM_GROUPS = ("left_arm", "right_arm")


@dataclass(frozen=True, kw_only=True)
class AnalysisCfg:
    """Thresholds of the support check (the paper measured 2.7 N m and 0.078 rad).

    Attributes:
        ankle_pitch_torque_max_nm: the support carried the weight if the peak ankle-pitch
            torque stays below this [N m] (standing, the ankles carry about m g x 3 cm).
        tilt_max_rad: ... and the pelvis tilt from the vertical stays below this [rad].
    """

    ankle_pitch_torque_max_nm: float = 5.0
    tilt_max_rad: float = 0.1


@dataclass(frozen=True, kw_only=True, eq=False)
class AnalysisSeries:
    """Per-sample series of an analysis (all at the log's times).

    Attributes:
        t_s: times (N,) [s].
        trajectory: mask (N,) of the trajectory phase.
        pelvis_cmd_m, pelvis_meas_m: pelvis excursion (N,) [m], plan and encoders.
        p_world_pelvis_cmd_m, p_world_pelvis_meas_m: pelvis positions (N, 3) [m], feet fixed.
        p_world_hand_cmd_m, p_world_hand_meas_m: hand positions (N, 2, 3) [m], feet fixed.
        hand_err_m: hand position errors (N, 2) [m], left then right.
        hand_rot_err_rad: hand rotation errors (N, 2) [rad].
        joint_err_rad: ``q_plan - q`` (N, 24) [rad].
        offset_pred_rad: predicted gravity offset ``(tau_g - tau_ff) / kp`` (N, 24) [rad].
        offset_obs_rad: observed offset ``q_cmd - q`` (N, 24) [rad].
        arm_gravity_nm: arm gravity load ``sum |tau_g|`` (N,) [N m].
        arm_speed_radps: commanded arm joint speed ``|dq_arm|`` (N,) [rad/s].
    """

    t_s: np.ndarray
    trajectory: np.ndarray
    pelvis_cmd_m: np.ndarray
    pelvis_meas_m: np.ndarray
    p_world_pelvis_cmd_m: np.ndarray
    p_world_pelvis_meas_m: np.ndarray
    p_world_hand_cmd_m: np.ndarray
    p_world_hand_meas_m: np.ndarray
    hand_err_m: np.ndarray
    hand_rot_err_rad: np.ndarray
    joint_err_rad: np.ndarray
    offset_pred_rad: np.ndarray
    offset_obs_rad: np.ndarray
    arm_gravity_nm: np.ndarray
    arm_speed_radps: np.ndarray


@dataclass(frozen=True, kw_only=True, eq=False)
class HardwareAnalysis:
    """The figures of one log (SI units; see the module docstring for each definition)."""

    command_sha256: str
    source_episode: str
    source_strategy: str
    simulated: bool
    supported: bool
    feedforward: bool
    duration_s: float
    pelvis_cmd_peak_m: float
    pelvis_meas_peak_m: float
    pelvis_undershoot: float
    hand_err_mean_m: float
    hand_err_p95_m: float
    hand_err_max_m: float
    hand_err_median_m: float
    hand_rot_err_mean_rad: float
    joint_err_median_rad: float
    joint_err_max_rad: float
    arm_err_median_rad: float
    arm_err_max_rad: float
    corr_err_speed: float
    corr_err_gravity: float
    corr_joint_err_speed: float
    corr_joint_err_gravity: float
    gravity_offset_pred_median_rad: float
    gravity_offset_obs_median_rad: float
    gravity_prediction_error: float
    gravity_offset_slope: float
    command_vs_plan_max_rad: float
    ankle_pitch_torque_peak_nm: float
    tilt_peak_rad: float
    support_carried_weight: bool
    series: AnalysisSeries = field(repr=False)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready figures (no series)."""
        return {k: getattr(self, k) for k in self.__dataclass_fields__ if k != "series"}

    def row(self) -> dict[str, Any]:
        """One row of the Table V-like table (display units)."""
        return {
            "episode": self.source_episode,
            "strategy": self.source_strategy,
            "log": "sim" if self.simulated else "robot",
            "ff": self.feedforward,
            "pelvis cmd [cm]": 100 * self.pelvis_cmd_peak_m,
            "pelvis meas [cm]": 100 * self.pelvis_meas_peak_m,
            "dur [s]": self.duration_s,
            "joint err med [mrad]": 1e3 * self.joint_err_median_rad,
            "joint err max [mrad]": 1e3 * self.joint_err_max_rad,
            "EE mean [mm]": 1e3 * self.hand_err_mean_m,
            "EE p95 [mm]": 1e3 * self.hand_err_p95_m,
            "EE max [mm]": 1e3 * self.hand_err_max_m,
            "rot mean [deg]": math.degrees(self.hand_rot_err_mean_rad),
            "arm err med [mrad]": 1e3 * self.arm_err_median_rad,
            "arm err max [mrad]": 1e3 * self.arm_err_max_rad,
            "grav pred med [mrad]": 1e3 * self.gravity_offset_pred_median_rad,
            "grav obs med [mrad]": 1e3 * self.gravity_offset_obs_median_rad,
            "grav slope obs/pred": self.gravity_offset_slope,
            "corr(err, speed)": self.corr_err_speed,
            "corr(err, grav)": self.corr_err_gravity,
            "corr(arm err, grav)": self.corr_joint_err_gravity,
            "ankle pitch peak [N m]": self.ankle_pitch_torque_peak_nm,
            "tilt peak [rad]": self.tilt_peak_rad,
        }


def _pearson(x: np.ndarray, y: np.ndarray) -> float:
    if len(x) < 3 or np.std(x) < 1e-12 or np.std(y) < 1e-12:
        return float("nan")
    return float(np.corrcoef(x, y)[0, 1])


def _check_pair(robot: Robot, log: EncoderLog, cmd: CommandFile) -> None:
    h = log.header
    if h.command_sha256 != cmd.sha256:
        raise HardwareError(
            f"the log executed command {h.command_sha256[:16]}..., the plan given is "
            f"{cmd.sha256[:16]}...: pass the command file this log was recorded with"
        )
    names = tuple(robot.index.joint_names)
    if h.robot != robot.name or tuple(h.joint_names) != names:
        raise HardwareError(
            f"the log is for {h.robot!r} with joints {list(h.joint_names)}; the analysis "
            f"robot is {robot.name!r} with joints {list(names)}"
        )


def gravity_torque_nm(robot: Robot, q_joints_rad: np.ndarray, quat_wxyz: np.ndarray) -> np.ndarray:
    """Model gravity torques (N, 24) [N m] of joint vectors (N, 24) with the pelvis orientation
    of the IMU (N, 4) (the ``imu`` site sits at the pelvis origin, axes aligned)."""
    out = np.zeros_like(q_joints_rad)
    q = np.zeros(robot.nq)
    for k in range(len(q_joints_rad)):
        q[3:7] = quat_wxyz[k, [1, 2, 3, 0]]
        q[robot.index.pin_q] = q_joints_rad[k]
        g = pin.computeGeneralizedGravity(robot.pin_model, robot.pin_data, q)
        out[k] = g[robot.index.pin_v]
    return out


def analyze(
    robot: Robot, log: EncoderLog, cmd: CommandFile, cfg: AnalysisCfg | None = None
) -> HardwareAnalysis:
    """Analyse a log against the command file it executed.

    Raises:
        HardwareError: the log did not execute this file (seal mismatch) or is for another
            robot or joint order.
    """
    cfg = cfg or AnalysisCfg()
    _check_pair(robot, log, cmd)
    t = log.t_s
    traj = cmd.trajectory_mask(t)
    if not traj.any():
        raise HardwareError(
            f"the log ({t[0]:.3f} to {t[-1]:.3f} s) does not cover the file's trajectory phase "
            f"({cmd.header.trajectory_start_s} to {cmd.header.trajectory_end_s} s)"
        )
    q_plan, dq_plan, _ = cmd.interpolate(t)
    idx = robot.index
    arm = np.array([i for g in ARM_GROUPS for i in idx.groups[g]])

    feet = FeetFixedKinematics(robot)
    qf_plan, _ = feet.trajectory(q_plan)
    qf_meas, _ = feet.trajectory(log.q_rad)
    p_home = feet.q_full(robot.q_home[idx.pin_q])[0][:3]
    pelvis_cmd = np.linalg.norm(qf_plan[:, :3] - p_home, axis=1)
    pelvis_meas = np.linalg.norm(qf_meas[:, :3] - p_home, axis=1)
    H_plan, H_meas = feet.hand_poses(qf_plan), feet.hand_poses(qf_meas)
    hand_err = np.linalg.norm(H_plan[..., :3, 3] - H_meas[..., :3, 3], axis=-1)  # (N, 2)
    R_err = np.einsum("nhij,nhkj->nhik", H_plan[..., :3, :3], H_meas[..., :3, :3])
    rot_err = np.array([[np.linalg.norm(pin.log3(R)) for R in Rs] for Rs in R_err])

    joint_err = q_plan - log.q_rad
    g = gravity_torque_nm(robot, log.q_rad, log.imu_quat_wxyz)
    offset_pred = (g - log.tau_ff_nm) / log.kp_nm_per_rad
    offset_obs = log.q_cmd_rad - log.q_rad
    arm_gravity = np.abs(g[:, arm]).sum(axis=1)
    arm_speed = np.linalg.norm(dq_plan[:, arm], axis=1)
    worse_hand = hand_err.max(axis=1)
    arm_err = np.abs(joint_err[:, arm]).mean(axis=1)

    he = hand_err[traj].ravel()
    je = np.abs(joint_err[traj])
    pred_med = float(np.median(np.abs(offset_pred[traj][:, arm])))
    obs_med = float(np.median(np.abs(offset_obs[traj][:, arm])))
    x, y = offset_pred[traj][:, arm].ravel(), offset_obs[traj][:, arm].ravel()
    slope = float(x @ y / (x @ x)) if x @ x > 0 else float("nan")
    cmd_peak = float(pelvis_cmd[traj].max())
    meas_peak = float(pelvis_meas[traj].max())

    ankle = [i for i, n in enumerate(idx.joint_names) if "ankle_pitch" in n]
    R_imu = np.array([pin.Quaternion(*qw).toRotationMatrix() for qw in log.imu_quat_wxyz])
    tilt = np.arccos(np.clip(R_imu[:, 2, 2], -1.0, 1.0))
    ankle_peak = float(np.abs(log.tau_est_nm[:, ankle]).max())
    tilt_peak = float(tilt.max())
    h = cmd.header
    series = AnalysisSeries(
        t_s=t,
        trajectory=traj,
        pelvis_cmd_m=pelvis_cmd,
        pelvis_meas_m=pelvis_meas,
        p_world_pelvis_cmd_m=qf_plan[:, :3],
        p_world_pelvis_meas_m=qf_meas[:, :3],
        p_world_hand_cmd_m=H_plan[..., :3, 3],
        p_world_hand_meas_m=H_meas[..., :3, 3],
        hand_err_m=hand_err,
        hand_rot_err_rad=rot_err,
        joint_err_rad=joint_err,
        offset_pred_rad=offset_pred,
        offset_obs_rad=offset_obs,
        arm_gravity_nm=arm_gravity,
        arm_speed_radps=arm_speed,
    )
    return HardwareAnalysis(
        command_sha256=cmd.sha256,
        source_episode=h.source_episode,
        source_strategy=h.source_strategy,
        simulated=log.header.simulated,
        supported=log.header.supported,
        feedforward=bool(np.any(np.abs(log.tau_ff_nm[traj]) > 1e-9)),
        duration_s=float(h.trajectory_end_s - h.trajectory_start_s),
        pelvis_cmd_peak_m=cmd_peak,
        pelvis_meas_peak_m=meas_peak,
        pelvis_undershoot=1.0 - meas_peak / cmd_peak if cmd_peak > 0 else float("nan"),
        hand_err_mean_m=float(he.mean()),
        hand_err_p95_m=float(np.percentile(he, 95)),
        hand_err_max_m=float(he.max()),
        hand_err_median_m=float(np.median(he)),
        hand_rot_err_mean_rad=float(rot_err[traj].mean()),
        joint_err_median_rad=float(np.median(je)),
        joint_err_max_rad=float(je.max()),
        arm_err_median_rad=float(np.median(je[:, arm])),
        arm_err_max_rad=float(je[:, arm].max()),
        corr_err_speed=_pearson(worse_hand[traj], arm_speed[traj]),
        corr_err_gravity=_pearson(worse_hand[traj], arm_gravity[traj]),
        corr_joint_err_speed=_pearson(arm_err[traj], arm_speed[traj]),
        corr_joint_err_gravity=_pearson(arm_err[traj], arm_gravity[traj]),
        gravity_offset_pred_median_rad=pred_med,
        gravity_offset_obs_median_rad=obs_med,
        gravity_prediction_error=pred_med / obs_med - 1.0 if obs_med > 0 else float("nan"),
        gravity_offset_slope=slope,
        command_vs_plan_max_rad=float(np.abs(log.q_cmd_rad - q_plan).max()),
        ankle_pitch_torque_peak_nm=ankle_peak,
        tilt_peak_rad=tilt_peak,
        support_carried_weight=bool(
            ankle_peak <= cfg.ankle_pitch_torque_max_nm and tilt_peak <= cfg.tilt_max_rad
        ),
        series=series,
    )


def results_table(analyses: list[HardwareAnalysis]) -> pd.DataFrame:
    """The Table V-like table: one row per analysed log."""
    return pd.DataFrame([a.row() for a in analyses])


def table_markdown(table: pd.DataFrame, digits: int = 3) -> str:
    """A results table as GitHub markdown (floats to ``digits`` significant digits)."""

    def cell(v: Any) -> str:
        return f"{v:.{digits}g}" if isinstance(v, float) else str(v)

    lines = ["| " + " | ".join(map(str, table.columns)) + " |"]
    lines.append("|" + "---|" * len(table.columns))
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in table.itertuples(False)]
    return "\n".join(lines) + "\n"


def feedforward_effect(without: HardwareAnalysis, with_ff: HardwareAnalysis) -> dict[str, Any]:
    """Arm-joint error of the same file without and with gravity feed-forward.

    Raises:
        HardwareError: the two analyses are of different command files, or the first has
            feed-forward and the second has none.
    """
    if without.command_sha256 != with_ff.command_sha256:
        raise HardwareError("feed-forward effect: the two logs executed different files")
    if without.feedforward or not with_ff.feedforward:
        raise HardwareError(
            "feed-forward effect: pass the log without feed-forward first, then the one with"
        )
    return {
        "episode": without.source_episode,
        "strategy": without.source_strategy,
        "arm_err_median_mrad": [1e3 * without.arm_err_median_rad, 1e3 * with_ff.arm_err_median_rad],
        "arm_err_max_mrad": [1e3 * without.arm_err_max_rad, 1e3 * with_ff.arm_err_max_rad],
        "median_ratio": with_ff.arm_err_median_rad / without.arm_err_median_rad,
        "max_ratio": with_ff.arm_err_max_rad / without.arm_err_max_rad,
        "hand_err_median_mm": [1e3 * without.hand_err_median_m, 1e3 * with_ff.hand_err_median_m],
    }
