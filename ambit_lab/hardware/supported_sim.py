"""A supported robot in MuJoCo executing a command file under joint PD: encoder logs without a
robot, marked ``simulated`` in their header.

The scene is the robot's own (same bodies, joints, armature, dry friction and torque limits) with
three edits: the pelvis is welded to the world (a stiff soft constraint, ``support_solref``) at
the home pose raised by ``clearance_m``, so the feet hang free and the support carries the
weight; and an IMU (orientation, gyro, accelerometer) sits at the pelvis's ``imu`` site.

Execution, one physics step per control cycle (the scene's 2 ms: 500 Hz):

- the command is the file's q, dq and tau_ff interpolated linearly at the cycle time;
- the joint PD runs on the true joint state, as a motor driver does on its rotor encoder:
  ``tau = kp (q_cmd - q) + kd (dq_cmd - dq) + tau_ff``, clipped to the torque limits, with the
  file's per-joint gains (the robot's hardware gains);
- with ``feedforward`` the model's gravity torque of the waist and arm joints at the commanded
  pose (pelvis at the support pose; pinocchio ``computeGeneralizedGravity``) is added to tau_ff,
  and the log records the sum as the commanded feed-forward;
- what the log records: q quantised to ``encoder_bits`` per revolution after Gaussian noise,
  dq and the torque estimate with Gaussian noise, the IMU with noise on rates and specific
  force. All noise comes from one seeded generator.

A position-controlled joint holding a gravity torque ``tau_g`` at rest settles where
``kp (q_cmd - q) = tau_g``: an offset ``tau_g / kp`` (give or take the joint's dry friction
over kp), which is the hardware effect of Sec. V-F.

With ``mismatch`` (:class:`~ambit_lab.hardware.mismatch.RobotMismatch`) the executed robot is
not the planning model: its link masses, CoMs, joint friction, armature and torque constants
are perturbed in the compiled scene, the PD and the log see encoders with per-joint offsets
(encoder = true angle + offset), and each torque is applied ``delay_steps`` physics steps
after the state it was computed from. The gravity feed-forward stays the nominal model's, as
on hardware. The log's metadata records the mismatch and its draw. Default: no mismatch.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import mujoco
import numpy as np
import pinocchio as pin

from ambit_lab.hardware.command_file import CommandFile
from ambit_lab.hardware.exceptions import GateRefusedError, HardwareError
from ambit_lab.hardware.gate import GateCfg, gate_command
from ambit_lab.hardware.log_schema import EncoderLog, LogHeader
from ambit_lab.hardware.mismatch import RobotMismatch
from ambit_lab.model import Robot

IMU_SITE = "imu"
DEFAULT_GATE = GateCfg()


@dataclass(frozen=True, kw_only=True)
class SupportedSimCfg:
    """Every number of the supported-robot simulation.

    Attributes:
        clearance_m: the support holds the pelvis this far above its home height [m].
        support_solref: weld constraint (time constant [s], damping ratio) of the support.
        encoder_bits: encoder resolution per joint revolution [bits].
        q_noise_rad: position noise std before quantisation [rad].
        dq_noise_radps: velocity noise std [rad/s].
        tau_noise_nm: torque-estimate noise std [N m].
        gyro_noise_radps: gyro noise std [rad/s].
        acc_noise_mps2: accelerometer noise std [m/s^2].
        feedforward: add the model's waist and arm gravity torque to the command.
        feedforward_groups: joint groups that receive the gravity feed-forward.
        seed: seed of the noise generator.
        mismatch: how the simulated robot differs from the planning model (None: it is the
            planning model).
    """

    clearance_m: float = 0.10
    support_solref: tuple[float, float] = (0.01, 1.0)
    encoder_bits: int = 14
    q_noise_rad: float = 1e-4
    dq_noise_radps: float = 0.01
    tau_noise_nm: float = 0.05
    gyro_noise_radps: float = 1e-3
    acc_noise_mps2: float = 0.02
    feedforward: bool = False
    feedforward_groups: tuple[str, ...] = ("waist", "left_arm", "right_arm")
    seed: int = 0
    mismatch: RobotMismatch | None = None


class SupportedRobot:
    """The supported scene of a robot, compiled once, reusable for many command files."""

    def __init__(self, robot: Robot, cfg: SupportedSimCfg | None = None) -> None:
        self.robot = robot
        self.cfg = cfg = cfg or SupportedSimCfg()
        free = [j for j in range(robot.mj_model.njnt) if robot.mj_model.jnt_type[j] == 0]
        if len(free) != 1:
            raise HardwareError(f"supported sim: expected one free joint, found {len(free)}")
        self.pelvis_body = robot.mj_model.body(robot.mj_model.jnt_bodyid[free[0]]).name
        # the support pose: home, raised by the clearance
        self.qpos_support = robot.qpos_home.copy()
        self.qpos_support[2] += cfg.clearance_m
        spec = robot.spec.copy()
        self.draw = None if cfg.mismatch is None else cfg.mismatch.draw(robot)
        if self.draw is not None:
            self.draw.apply(robot, spec)
        body = spec.body(self.pelvis_body)
        body.pos = self.qpos_support[:3]
        body.quat = self.qpos_support[3:7]
        weld = spec.add_equality(
            type=mujoco.mjtEq.mjEQ_WELD,
            objtype=mujoco.mjtObj.mjOBJ_BODY,
            name1=self.pelvis_body,
            name2="world",
            solref=list(cfg.support_solref),
        )
        # weld data: anchor (3) at the world origin, relpose (7) all zero (= as at qpos0, the
        # support pose set above), torquescale 1
        weld.data = np.zeros_like(weld.data)
        weld.data[10] = 1.0
        site = mujoco.mjtObj.mjOBJ_SITE
        spec.add_sensor(type=mujoco.mjtSensor.mjSENS_FRAMEQUAT, objtype=site, objname=IMU_SITE)
        spec.add_sensor(type=mujoco.mjtSensor.mjSENS_GYRO, objtype=site, objname=IMU_SITE)
        spec.add_sensor(type=mujoco.mjtSensor.mjSENS_ACCELEROMETER, objtype=site, objname=IMU_SITE)
        self.mj_model = spec.compile()
        self.dt_s = float(self.mj_model.opt.timestep)
        idx = robot.index
        self._qpos_i, self._dof_i, self._act_i = idx.mj_qpos, idx.mj_dof, idx.mj_actuator
        self.tau_max_nm = np.array([j.tau_max_nm for j in robot.cfg.joints])
        ff_joints = [i for g in cfg.feedforward_groups for i in idx.groups[g]]
        self.ff_mask = np.zeros(len(idx.joint_names), dtype=bool)
        self.ff_mask[ff_joints] = True

    def __repr__(self) -> str:
        return f"SupportedRobot({self.robot.name!r}, {self.cfg})"

    def q_full_supported(self, q_joints_rad: np.ndarray) -> np.ndarray:
        """pinocchio configuration (31,) of joints (24,) with the pelvis at the support pose."""
        qpos = self.qpos_support.copy()
        qpos[self._qpos_i] = q_joints_rad
        return self.robot.q_from_qpos(qpos)

    def gravity_torque_nm(self, q_joints_rad: np.ndarray) -> np.ndarray:
        """Model gravity torque (N, 24) [N m] of joint vectors (N, 24) at the support pose:
        the torque each joint must supply to hold its distal bodies still."""
        robot = self.robot
        out = np.zeros_like(np.asarray(q_joints_rad, dtype=float))
        for k, qj in enumerate(np.asarray(q_joints_rad, dtype=float)):
            g = pin.computeGeneralizedGravity(
                robot.pin_model, robot.pin_data, self.q_full_supported(qj)
            )
            out[k] = g[robot.index.pin_v]
        return out

    def run(self, cmd: CommandFile, *, gate: GateCfg | None = DEFAULT_GATE) -> EncoderLog:
        """Execute a command file on the supported robot; return its encoder log.

        Args:
            cmd: a sealed, loaded command file for this robot.
            gate: the gate the file must pass first (None skips it: only for tests of the
                physics on files built for the purpose).

        Raises:
            GateRefusedError: the file fails the gate (``failures`` lists why).
        """
        robot, cfg = self.robot, self.cfg
        if cmd.header.robot != robot.name or tuple(cmd.header.joint_names) != tuple(
            robot.index.joint_names
        ):
            raise HardwareError(
                f"supported sim: the file is for {cmd.header.robot!r} with joints "
                f"{list(cmd.header.joint_names)}; this is {robot.name!r}"
            )
        if gate is not None:
            report = gate_command(robot, cmd, gate)
            if not report.passed:
                lines = "\n  ".join(f.message() for f in report.failures)
                raise GateRefusedError(f"the gate refuses the file:\n  {lines}", report.failures)
        model = self.mj_model
        data = mujoco.MjData(model)
        rng = np.random.default_rng(cfg.seed)
        dt_ns = round(self.dt_s * 1e9)
        n = int(np.floor(cmd.duration_s / self.dt_s + 1e-9)) + 1
        t_ns = np.arange(n, dtype=np.int64) * dt_ns
        t_s = t_ns / 1e9
        q_c, dq_c, tau_c = cmd.interpolate(t_s)
        if cfg.feedforward:
            tau_c = tau_c + self.gravity_torque_nm(q_c) * self.ff_mask
        kp, kd = cmd.kp_nm_per_rad, cmd.kd_nms_per_rad

        n_j = len(kp)
        draw = self.draw
        q_off = np.zeros(n_j) if draw is None else draw.encoder_offset_rad  # encoder - true
        delay = 0 if draw is None else draw.delay_steps
        data.qpos[:] = self.qpos_support
        data.qpos[self._qpos_i] = q_c[0] - q_off  # the encoders read the first command
        mujoco.mj_forward(model, data)
        q_true = np.zeros((n, n_j))
        dq_true = np.zeros((n, n_j))
        tau_pd = np.zeros((n, n_j))  # the PD's output at each cycle
        tau = np.zeros((n, n_j))  # the torque applied (the driver's estimate, nominal constant)
        sens = np.zeros((n, model.nsensordata))
        for k in range(n):
            q_true[k] = data.qpos[self._qpos_i]
            dq_true[k] = data.qvel[self._dof_i]
            u = kp * (q_c[k] - q_true[k] - q_off) + kd * (dq_c[k] - dq_true[k]) + tau_c[k]
            tau_pd[k] = np.clip(u, -self.tau_max_nm, self.tau_max_nm)
            tau[k] = tau_pd[max(k - delay, 0)]  # applied now, computed at k - delay
            data.ctrl[self._act_i] = tau[k]
            mujoco.mj_step(model, data)  # computes the sensors at t_k, then integrates
            sens[k] = data.sensordata
        q_true = q_true + q_off  # from here on: what the encoders read

        step = 2 * np.pi / 2**cfg.encoder_bits
        q_meas = np.round((q_true + rng.normal(0.0, cfg.q_noise_rad, q_true.shape)) / step) * step
        dq_meas = dq_true + rng.normal(0.0, cfg.dq_noise_radps, dq_true.shape)
        tau_est = tau + rng.normal(0.0, cfg.tau_noise_nm, tau.shape)
        quat = sens[:, 0:4] / np.linalg.norm(sens[:, 0:4], axis=1, keepdims=True)
        gyro = sens[:, 4:7] + rng.normal(0.0, cfg.gyro_noise_radps, (n, 3))
        acc = sens[:, 7:10] + rng.normal(0.0, cfg.acc_noise_mps2, (n, 3))
        meta: dict[str, Any] = {
            "sim": {**asdict(self.cfg), "rate_hz": 1.0 / self.dt_s},
            "support": f"pelvis welded to the world, {cfg.clearance_m} m above home",
            "feedforward": cfg.feedforward,
            "pd": "on the encoder state, file gains, clipped to the torque limits",
            "mismatch": None
            if draw is None
            else {"cfg": cfg.mismatch.to_dict() if cfg.mismatch else None, "draw": draw.to_dict()},
        }
        header = LogHeader(
            robot=robot.name,
            joint_names=tuple(robot.index.joint_names),
            command_sha256=cmd.sha256,
            supported=True,
            simulated=True,
            source="ambit_lab.hardware.supported_sim",
            meta=meta,
        )
        return EncoderLog(
            header=header,
            t_s=t_s,
            q_rad=q_meas,
            dq_radps=dq_meas,
            tau_est_nm=tau_est,
            q_cmd_rad=q_c,
            dq_cmd_radps=dq_c,
            tau_ff_nm=tau_c,
            kp_nm_per_rad=np.tile(kp, (n, 1)),
            kd_nms_per_rad=np.tile(kd, (n, 1)),
            imu_quat_wxyz=quat,
            imu_gyro_radps=gyro,
            imu_acc_mps2=acc,
        )


def simulate_supported(
    robot: Robot,
    cmd: CommandFile,
    cfg: SupportedSimCfg | None = None,
    *,
    gate: GateCfg | None = DEFAULT_GATE,
) -> EncoderLog:
    """Gate a command file, then execute it on the supported robot (see :class:`SupportedRobot`).

    Raises:
        GateRefusedError: the file fails the gate.
    """
    return SupportedRobot(robot, cfg).run(cmd, gate=gate)
