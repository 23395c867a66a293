"""A simulated robot that is not the planning model: the ways a real robot differs from its
model, drawn once per robot from a seed and applied to the SIMULATED robot only.

The planner, the command files, the gravity feed-forward (pinocchio, nominal model) and the
analysis keep the nominal model; only the supported-robot simulation
(:class:`ambit_lab.hardware.supported_sim.SupportedRobot`, ``SupportedSimCfg(mismatch=...)``)
executes the perturbed one. The ranges and the reason for each:

- link masses x U(0.9, 1.1) on the waist, torso and arm links (inertia scaled with them): CAD
  masses leave out cables, connectors, grease and fasteners, and the published link masses of
  humanoids of this class are off by several percent;
- link CoMs moved by U(-1, 1) cm per axis on the same links: the CAD CoM of a link that holds a
  motor, a gearbox and a cable bundle is uncertain at the centimetre level;
- joint dry friction x U(2, 4) on every joint (the model's 0.1 N m on the waist and arms becomes
  0.2-0.4 N m): gearbox static friction of actuators of this size is a few tenths of a N m and
  rises with the load; the model's value is an idealisation;
- joint armature x U(1, 2) on every joint: reflected rotor inertia is known only from the
  datasheet's rotor inertia and gear ratio;
- encoder offsets N(0, 5 mrad) per joint, fixed per robot: the zero calibration of a joint
  (a jig, or the mechanical stop) is repeatable to a few mrad; the PD and the log see the
  encoder, not the true angle;
- a control delay of 1 or 2 physics steps (2-4 ms at 500 Hz): the torque computed from the
  state at step k is applied at step k + delay (bus transfer and the driver's cycle);
- actuator torque constant x U(0.95, 1.05) per joint: the motor constant varies from unit to
  unit and with temperature.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import mujoco
import numpy as np

from ambit_lab.hardware.exceptions import HardwareError
from ambit_lab.model import Robot

#: The joint groups whose links get the mass and CoM perturbations (arm and torso links).
MASS_GROUPS = ("waist", "left_arm", "right_arm")


@dataclass(frozen=True, kw_only=True)
class RobotMismatch:
    """How the simulated robot differs from the planning model (ranges in the module docstring).

    Attributes:
        seed: seed of the draw; one seed is one robot.
        mass_scale: link-mass factor range (uniform) on the ``mass_groups`` links.
        com_offset_m: CoM shift per axis, uniform in [-x, x], on the same links [m].
        mass_groups: joint groups whose child links are perturbed.
        friction_scale: dry-friction (``frictionloss``) factor range (uniform), every joint.
        armature_scale: armature factor range (uniform), every joint.
        encoder_offset_std_rad: std of the per-joint encoder offset [rad].
        delay_steps: the control delay is drawn from these [physics steps].
        torque_constant_scale: actuator torque-constant factor range (uniform), every joint.
    """

    seed: int = 0
    mass_scale: tuple[float, float] = (0.9, 1.1)
    com_offset_m: float = 0.01
    mass_groups: tuple[str, ...] = MASS_GROUPS
    friction_scale: tuple[float, float] = (2.0, 4.0)
    armature_scale: tuple[float, float] = (1.0, 2.0)
    encoder_offset_std_rad: float = 0.005
    delay_steps: tuple[int, ...] = (1, 2)
    torque_constant_scale: tuple[float, float] = (0.95, 1.05)

    def __post_init__(self) -> None:
        for name in ("mass_scale", "friction_scale", "armature_scale", "torque_constant_scale"):
            lo, hi = getattr(self, name)
            if not (0.0 < lo <= hi):
                raise ValueError(f"RobotMismatch.{name}: expected 0 < lo <= hi, got {(lo, hi)}")
        if self.com_offset_m < 0 or self.encoder_offset_std_rad < 0:
            raise ValueError("RobotMismatch: com_offset_m and encoder_offset_std_rad must be >= 0")
        if not self.delay_steps or min(self.delay_steps) < 0:
            raise ValueError(
                f"RobotMismatch.delay_steps: expected steps >= 0, got {self.delay_steps}"
            )

    def draw(self, robot: Robot) -> MismatchDraw:
        """The perturbations of one robot (deterministic in ``seed``)."""
        m = robot.mj_model
        idx = robot.index
        unknown = [g for g in self.mass_groups if g not in idx.groups]
        if unknown:
            raise HardwareError(
                f"RobotMismatch: unknown joint groups {unknown}; groups: {list(idx.groups)}"
            )
        joints = [i for g in self.mass_groups for i in idx.groups[g]]
        jnt_ids = m.dof_jntid[np.asarray(idx.mj_dof)[joints]]
        bodies = tuple(dict.fromkeys(m.body(b).name for b in m.jnt_bodyid[jnt_ids]))
        rng = np.random.default_rng(self.seed)
        n_j, n_b = len(idx.joint_names), len(bodies)
        return MismatchDraw(
            bodies=bodies,
            mass_factor=rng.uniform(*self.mass_scale, n_b),
            com_offset_m=rng.uniform(-self.com_offset_m, self.com_offset_m, (n_b, 3)),
            friction_factor=rng.uniform(*self.friction_scale, n_j),
            armature_factor=rng.uniform(*self.armature_scale, n_j),
            encoder_offset_rad=rng.normal(0.0, self.encoder_offset_std_rad, n_j),
            delay_steps=int(rng.choice(np.asarray(self.delay_steps))),
            torque_constant_factor=rng.uniform(*self.torque_constant_scale, n_j),
        )

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True)
class MismatchDraw:
    """One drawn robot: the factors and offsets, per link (``bodies``) or per joint (the
    robot's joint order)."""

    bodies: tuple[str, ...]
    mass_factor: np.ndarray  # (B,)
    com_offset_m: np.ndarray  # (B, 3) [m], in the body frame
    friction_factor: np.ndarray  # (J,)
    armature_factor: np.ndarray  # (J,)
    encoder_offset_rad: np.ndarray  # (J,) [rad]: encoder reading = true angle + offset
    delay_steps: int  # torques are applied this many physics steps late
    torque_constant_factor: np.ndarray  # (J,): applied torque = factor x commanded

    def apply(self, robot: Robot, spec: mujoco.MjSpec) -> None:
        """Edit a copy of the robot's MjSpec: link masses, inertias, CoMs; joint friction and
        armature; actuator gears (the torque constant)."""
        for name, f, dc in zip(self.bodies, self.mass_factor, self.com_offset_m, strict=True):
            body = spec.body(name)
            if not body.explicitinertial:
                raise HardwareError(f"RobotMismatch: body {name!r} has no explicit inertial")
            body.mass = body.mass * float(f)
            body.inertia = np.asarray(body.inertia) * float(f)
            if not np.isnan(body.fullinertia[0]):
                body.fullinertia = np.asarray(body.fullinertia) * float(f)
            body.ipos = np.asarray(body.ipos) + dc
        m = robot.mj_model
        for j, name in enumerate(robot.index.joint_names):
            joint = spec.joint(name)
            joint.frictionloss = float(joint.frictionloss) * float(self.friction_factor[j])
            joint.armature = float(joint.armature) * float(self.armature_factor[j])
        for j, a in enumerate(robot.index.mj_actuator):
            act = spec.actuator(m.actuator(int(a)).name)
            gear = np.asarray(act.gear, dtype=float).copy()
            gear[0] *= float(self.torque_constant_factor[j])
            act.gear = gear

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready, for log metadata and summaries."""
        return {
            "bodies": list(self.bodies),
            "mass_factor": self.mass_factor.round(4).tolist(),
            "com_offset_mm": (1e3 * self.com_offset_m).round(2).tolist(),
            "friction_factor": self.friction_factor.round(3).tolist(),
            "armature_factor": self.armature_factor.round(3).tolist(),
            "encoder_offset_mrad": (1e3 * self.encoder_offset_rad).round(3).tolist(),
            "delay_steps": self.delay_steps,
            "torque_constant_factor": self.torque_constant_factor.round(4).tolist(),
        }


__all__ = ["MASS_GROUPS", "MismatchDraw", "RobotMismatch"]
