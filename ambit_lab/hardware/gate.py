"""The pre-execution gate: a sealed command file is re-checked against inflated margins.

Order: the seal first (a broken seal is refused before anything else is read), then the header
(robot and joint order must be this robot's), then every margin check over every sample. Each
check yields a margin ``limit - value`` in its unit: negative is a violation. A failure is
reported once per (check, joint) at its worst sample, with the number of violating samples.

Checks (defaults from the paper, Sec. V-F; ``GateCfg`` holds every number):

- ``gains``: the file's kp and kd at most ``max_gain_ratio`` times the robot's hardware gains
  (a stiffer controller than the one the margins were set for is not this gate's to allow).
- ``home``: the first sample within ``home_tol_rad`` of the home pose, per joint.
- ``position``: inside the joint limits shrunk by 10% of each joint's range (5% at each end).
- ``velocity``: ``|dq| <= 0.5 v_max``.
- ``step``: ``|q[k+1] - q[k]| <= 0.5 v_max * control_period_s`` (no jump the inflated
  velocity limit would not allow, whatever dq says).
- ``feedforward``: ``|tau_ff| <= 0.6 tau_max`` where the file carries feed-forward torques.
- ``torque``: ``|tau| <= 0.6 tau_max``, tau from inverse dynamics of the planned motion standing
  on both feet (:mod:`ambit_lab.hardware.inverse_dynamics`: least-norm corner forces, unilateral,
  friction pyramid).
- ``contact``: the base wrench of the motion is carried by unilateral sole-corner forces
  (residual below 1% of the robot's weight).
- ``balance``: the CoM projection at least 1.5 x the planner's CoM margin inside the support
  polygon of the feet (feet as the fixed frame).
- ``feet``: both legs place the pelvis at the same point (closure error below
  ``feet_closure_tol_m``): a file whose legs disagree would strain the robot standing.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ambit_lab.control import WbikCfg
from ambit_lab.hardware.command_file import CommandFile, load_command_file
from ambit_lab.hardware.feet_frame import FeetFixedKinematics
from ambit_lab.hardware.inverse_dynamics import ContactCfg, planned_joint_torques
from ambit_lab.model import Robot
from ambit_lab.model.support import signed_margin

CHECKS: tuple[str, ...] = (
    "header",
    "gains",
    "home",
    "position",
    "velocity",
    "step",
    "feedforward",
    "torque",
    "contact",
    "balance",
    "feet",
)


@dataclass(frozen=True, kw_only=True)
class GateCfg:
    """Every number of the gate.

    Attributes:
        com_margin_factor: the planner's CoM margin is inflated by this [-].
        planner_com_shrink_m: the planner's CoM shrink distance [m] (``WbikCfg.com_shrink_m``).
        joint_range_shrink: share of each joint's range removed, half at each end [-].
        velocity_factor: velocity limits are scaled by this [-].
        torque_factor: torque limits are scaled by this [-].
        home_tol_rad: largest distance of the first sample from home, per joint [rad].
        max_gain_ratio: largest file gain over the config's hardware gain, kp and kd [-].
        feet_closure_tol_m: largest disagreement of the two legs on the pelvis position [m].
        contact_residual_share: largest base wrench the contacts may leave unsupplied, as a
            share of the robot's weight [-] (applied to the wrench norm in N and N m).
        contact: contact model of the torque distribution.
    """

    com_margin_factor: float = 1.5
    planner_com_shrink_m: float = WbikCfg().com_shrink_m
    joint_range_shrink: float = 0.10
    velocity_factor: float = 0.5
    torque_factor: float = 0.6
    home_tol_rad: float = 0.02
    max_gain_ratio: float = 1.0
    feet_closure_tol_m: float = 0.005
    contact_residual_share: float = 0.01
    contact: ContactCfg = field(default_factory=ContactCfg)


@dataclass(frozen=True, kw_only=True)
class GateFailure:
    """One failed check at its worst sample.

    Attributes:
        check: which check (one of :data:`CHECKS`).
        joint: the joint, or None for a whole-body check.
        time_s: time of the worst sample [s].
        value: the checked quantity there (|dq|, |tau|, CoM margin, ...).
        limit: the inflated limit it was held to.
        margin: ``limit - value`` (negative: by how much it is violated), in ``unit``.
        unit: unit of value, limit and margin.
        n_samples: how many samples violate the check for this joint.
        detail: what is wrong, where the numbers do not say it (the header check).
    """

    check: str
    joint: str | None
    time_s: float
    value: float
    limit: float
    margin: float
    unit: str
    n_samples: int
    detail: str = ""

    def message(self) -> str:
        who = self.joint or "whole body"
        if self.detail:
            return f"{self.check}: {self.detail}"
        return (
            f"{self.check}: {who} at t = {self.time_s:.3f} s: {self.value:.4g} against limit "
            f"{self.limit:.4g} {self.unit} (margin {self.margin:.4g} {self.unit}; "
            f"{self.n_samples} sample{'s' if self.n_samples != 1 else ''})"
        )

    def to_dict(self) -> dict[str, Any]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


@dataclass(frozen=True, kw_only=True)
class GateReport:
    """The gate's verdict on one command file.

    Attributes:
        sha256: the file's seal.
        passed: True when no check failed.
        failures: every failure, in check order.
        worst_margin: per check, the smallest margin over joints and samples, and its unit.
        n_samples: samples checked.
    """

    sha256: str
    passed: bool
    failures: tuple[GateFailure, ...]
    worst_margin: dict[str, tuple[float, str]]
    n_samples: int

    def to_dict(self) -> dict[str, Any]:
        return {
            "sha256": self.sha256,
            "passed": self.passed,
            "n_samples": self.n_samples,
            "failures": [f.to_dict() for f in self.failures],
            "worst_margin": {
                k: {"margin": m, "unit": u} for k, (m, u) in self.worst_margin.items()
            },
        }


class _Collector:
    def __init__(self, t_s: np.ndarray) -> None:
        self.t_s = t_s
        self.failures: list[GateFailure] = []
        self.worst: dict[str, tuple[float, str]] = {}

    def add(
        self,
        check: str,
        joint: str | None,
        value: np.ndarray,
        limit: np.ndarray | float,
        unit: str,
        t_s: np.ndarray | None = None,
        *,
        lower_is_worse: bool = False,
    ) -> None:
        """Record one check of one joint: ``value`` (M,) against ``limit``; the margin is
        ``limit - value``, or ``value - limit`` when a low value is the violation."""
        value = np.asarray(value, dtype=float)
        limit_arr = np.broadcast_to(np.asarray(limit, dtype=float), value.shape)
        margin = value - limit_arr if lower_is_worse else limit_arr - value
        t = self.t_s if t_s is None else t_s
        k = int(np.argmin(margin))
        m = float(margin[k])
        if check not in self.worst or m < self.worst[check][0]:
            self.worst[check] = (m, unit)
        n_bad = int(np.sum(margin < 0))
        if n_bad:
            self.failures.append(
                GateFailure(
                    check=check,
                    joint=joint,
                    time_s=float(t[k]),
                    value=float(value[k]),
                    limit=float(limit_arr[k]),
                    margin=m,
                    unit=unit,
                    n_samples=n_bad,
                )
            )


def gate_command(robot: Robot, cmd: CommandFile, cfg: GateCfg | None = None) -> GateReport:
    """Run every check on a (sealed, loaded) command file; see the module docstring."""
    cfg = cfg or GateCfg()
    t = cmd.t_s
    col = _Collector(t)
    names = robot.index.joint_names
    h = cmd.header
    if h.robot != robot.name or tuple(h.joint_names) != tuple(names):
        col.failures.append(
            GateFailure(
                check="header",
                joint=None,
                time_s=0.0,
                value=0.0,
                limit=0.0,
                margin=-1.0,
                unit="-",
                n_samples=len(t),
                detail=(
                    f"the file is for robot {h.robot!r} with joints {list(h.joint_names)}; "
                    f"this gate checks robot {robot.name!r} with joints {list(names)}"
                ),
            )
        )
        return GateReport(
            sha256=cmd.sha256,
            passed=False,
            failures=tuple(col.failures),
            worst_margin={"header": (-1.0, "-")},
            n_samples=len(t),
        )
    q, dq = cmd.q_rad, cmd.dq_radps
    q_home = robot.q_home[robot.index.pin_q]
    lo, hi = robot.joint_limits()
    shrink = 0.5 * cfg.joint_range_shrink * (hi - lo)
    lo_s, hi_s = lo + shrink, hi - shrink
    v_max = np.array([j.v_max_radps for j in robot.cfg.joints]) * cfg.velocity_factor
    tau_max = np.array([j.tau_max_nm for j in robot.cfg.joints]) * cfg.torque_factor
    dt_s = h.control_period_s

    kp_hw = np.array([j.kp for j in robot.cfg.joints])
    kd_hw = np.array([j.kd for j in robot.cfg.joints])
    for j, name in enumerate(names):
        ratio = max(cmd.kp_nm_per_rad[j] / kp_hw[j], cmd.kd_nms_per_rad[j] / kd_hw[j])
        col.add("gains", name, np.array([ratio]), cfg.max_gain_ratio, "x hardware", t[:1])
    for j, name in enumerate(names):
        col.add("home", name, np.abs(q[:1, j] - q_home[j]), cfg.home_tol_rad, "rad", t[:1])
    for j, name in enumerate(names):
        # distance inside the shrunk range: min(q - lo', hi' - q) >= 0
        inside = np.minimum(q[:, j] - lo_s[j], hi_s[j] - q[:, j])
        col.add("position", name, inside, 0.0, "rad", lower_is_worse=True)
    for j, name in enumerate(names):
        col.add("velocity", name, np.abs(dq[:, j]), v_max[j], "rad/s")
    for j, name in enumerate(names):
        step = np.abs(np.diff(q[:, j]))
        col.add("step", name, step, v_max[j] * dt_s, "rad", t[1:])
    if cmd.tau_ff_nm is not None:
        for j, name in enumerate(names):
            col.add("feedforward", name, np.abs(cmd.tau_ff_nm[:, j]), tau_max[j], "N m")

    feet = FeetFixedKinematics(robot)
    q_full, closure = feet.trajectory(q)
    torques = planned_joint_torques(robot, t, q_full, cfg.contact)
    for j, name in enumerate(names):
        col.add("torque", name, np.abs(torques.tau_joints_nm[:, j]), tau_max[j], "N m")
    residual_tol = cfg.contact_residual_share * robot.mass_kg * 9.81
    col.add("contact", None, torques.wrench_residual, residual_tol, "N|N m")
    hull = robot.support_polygon(robot.q_home)
    com_margin = np.array([signed_margin(robot.p_world_com(qf)[:2], hull) for qf in q_full])
    required = cfg.com_margin_factor * cfg.planner_com_shrink_m
    col.add("balance", None, com_margin, required, "m", lower_is_worse=True)
    col.add("feet", None, closure, cfg.feet_closure_tol_m, "m")

    order = {c: i for i, c in enumerate(CHECKS)}
    failures = sorted(col.failures, key=lambda f: (order[f.check], f.margin))
    return GateReport(
        sha256=cmd.sha256,
        passed=not failures,
        failures=tuple(failures),
        worst_margin=dict(sorted(col.worst.items(), key=lambda kv: order[kv[0]])),
        n_samples=len(t),
    )


def gate_file(robot: Robot, path: str | Path, cfg: GateCfg | None = None) -> GateReport:
    """Load a command file (its seal checked first: :class:`SealError` if broken) and gate it."""
    return gate_command(robot, load_command_file(path), cfg)
