"""Full-dynamics rollouts: the diff-IK QP produces joint and pelvis references at 100 Hz, an
executor realises them on the free-standing robot in MuJoCo (2 ms physics).

Executors:

- ``torque``: the whole-body torque QP (:mod:`ambit_lab.control.torque_qp`) at 100 Hz, its
  torques held over the 5 physics steps of each control period (zero-order hold);
- ``pd``: joint-space PD toward the reference at every physics step, the pelvis unactuated
  (kept to show that it topples the robot once the body moves).

The diff-IK runs on its own reference state (it integrates its velocities), not on the
measured state: the executor closes the loop. Hand errors, CoM, contacts and the fall detector
are measured on the simulated robot. The robot has fallen when a geom other than a foot touches
the floor, the pelvis drops below 60% of its initial height, or the pelvis orientation is more
than 30 deg off its reference (control lost).
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field
from typing import Literal

import mujoco
import numpy as np
import pinocchio as pin

from ambit_lab.control.config import Mode, WbikCfg
from ambit_lab.control.model_changes import ModelChange, executed_model
from ambit_lab.control.record import SLIP_M, RolloutRecord
from ambit_lab.control.strategy import Strategy
from ambit_lab.control.tolerance import Tolerance
from ambit_lab.control.torque_qp import TorqueQP, TorqueQpCfg
from ambit_lab.control.track import HandReferences, _body_state, hand_references
from ambit_lab.control.wbik import WholeBodyIK
from ambit_lab.model import Robot
from ambit_lab.model.indexing import v_pin_from_qvel
from ambit_lab.model.support import halfplanes
from ambit_lab.tasks import Task

Executor = Literal["torque", "pd"]
EXECUTORS: tuple[str, ...] = ("torque", "pd")


@dataclass(frozen=True, kw_only=True)
class PdGains:
    """Joint PD of the ``pd`` executor: the hardware gains scaled by ``scale`` [-]. At 1x-4x the
    free-standing robot cannot even stand still; at 8x it stands (1.4 cm sag on the R1)."""

    scale: float = 8.0


@dataclass(frozen=True, kw_only=True)
class RolloutCfg:
    """Configuration of a rollout."""

    wbik: WbikCfg = field(default_factory=WbikCfg)
    torque: TorqueQpCfg = field(default_factory=TorqueQpCfg)
    pd: PdGains = field(default_factory=PdGains)
    substeps: int = 5  # physics steps per control step (2 ms x 5 = 10 ms)
    fall_height_frac: float = 0.6  # pelvis below this share of its initial height: fallen
    fall_tilt_deg: float = 30.0  # pelvis orientation this far from its reference: fallen
    stop_after_fall_s: float = 0.3  # keep simulating this long after a fall, then stop
    tau_saturation_frac: float = 0.99  # |tau| at this share of its limit counts as saturated


@dataclass(frozen=True, kw_only=True)
class Push:
    """An external force on the pelvis body (world axes) over a time window."""

    t_s: float
    force_n: tuple[float, float, float]
    duration_s: float = 0.1


class _Contacts:
    """Contact bookkeeping of one MuJoCo model: which geoms are feet, floor, robot."""

    def __init__(self, robot: Robot, model: mujoco.MjModel) -> None:
        self.floor = model.geom("floor").id
        feet = {model.body(f.body).id for f in robot.cfg.feet}
        self.foot_of_body = {model.body(f.body).id: i for i, f in enumerate(robot.cfg.feet)}
        self.foot_geoms = {g for g in range(model.ngeom) if model.geom_bodyid[g] in feet}
        self.model = model
        self._f6 = np.zeros(6)

    def scan(self, data: mujoco.MjData) -> tuple[np.ndarray, int, bool]:
        """Per-foot contact force (2, 3) [N] world axes, robot-robot contacts, and whether a
        non-foot geom touches the floor."""
        f_feet = np.zeros((2, 3))
        n_self = 0
        non_foot_floor = False
        for i in range(data.ncon):
            c = data.contact[i]
            g1, g2 = int(c.geom1), int(c.geom2)
            if self.floor in (g1, g2):
                other = g2 if g1 == self.floor else g1
                if other not in self.foot_geoms:
                    non_foot_floor = True
                    continue
                mujoco.mj_contactForce(self.model, data, i, self._f6)
                frame = c.frame.reshape(3, 3)
                f_world = frame.T @ self._f6[:3]  # force of geom1 on geom2, world axes
                sign = 1.0 if g2 == other else -1.0
                foot = self.foot_of_body[int(self.model.geom_bodyid[other])]
                f_feet[foot] += sign * f_world
            else:
                n_self += 1
        return f_feet, n_self, non_foot_floor


def _hand_errors(robot: Robot, T_ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Errors (2,), (2,) of the hands on ``robot.pin_data`` (frames updated) vs targets."""
    ep, er = np.zeros(2), np.zeros(2)
    for h, frame in enumerate(robot.cfg.hand_frames):
        M = robot.pin_data.oMf[robot.frame_id(frame)]
        ep[h] = np.linalg.norm(T_ref[h, :3, 3] - M.translation)
        er[h] = np.linalg.norm(pin.log3(T_ref[h, :3, :3] @ M.rotation.T))
    return ep, er


def rollout(
    robot: Robot,
    task: Task,
    mode: Mode = "b1",
    *,
    strategy: Strategy | None = None,
    executor: Executor = "torque",
    changes: tuple[ModelChange, ...] = (),
    cfg: RolloutCfg | None = None,
    push: Push | None = None,
    measure_bare_physics: bool = True,
    stop_on_failure: Tolerance | None = None,
    hands: HandReferences | None = None,
) -> RolloutRecord:
    """Execute a task in full dynamics.

    Args:
        robot: the robot (its pinocchio model is the controller's model).
        task: the bimanual task.
        mode: diff-IK mode (``b1``, ``soft``, ``hard``, ``arms_only``).
        strategy: the body plan for soft / hard / arms_only.
        executor: ``torque`` (torque QP) or ``pd`` (joint PD).
        changes: changes to the executed model only (e.g. a wrist payload).
        cfg: rollout configuration.
        push: an external force on the pelvis (tests of the fall detector).
        measure_bare_physics: also time bare ``mj_step`` for the same steps (replayed torques).
        stop_on_failure: stop at the first step where the rollout can no longer be valid at
            this tolerance (hands outside it, a fall, slip, the CoM outside the support
            polygon); the record then ends there and ``meta["stopped_early"]`` is True. The
            oracle uses the loose tolerance: the labels at every tolerance are unchanged.
        hands: precomputed hand references on the task's control grid from the home pose.

    Returns:
        The rollout record (stops early ``stop_after_fall_s`` after a fall).
    """
    if executor not in EXECUTORS:
        raise ValueError(f"unknown executor {executor!r}; executors: {', '.join(EXECUTORS)}")
    if mode in ("soft", "hard") and strategy is None:
        raise ValueError(f"mode {mode!r} needs a strategy")
    cfg = cfg or RolloutCfg()
    wall0 = time.perf_counter()
    model = executed_model(robot, changes)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    contacts = _Contacts(robot, model)
    pelvis_body = model.body(robot.mj_model.body(1).name).id
    idx = robot.index
    dt = cfg.wbik.dt_s
    if abs(dt - cfg.substeps * model.opt.timestep) > 1e-12:
        raise ValueError(
            f"control period {dt} s is not {cfg.substeps} physics steps of {model.opt.timestep} s"
        )

    q0 = robot.q_from_qpos(data.qpos)
    ik = WholeBodyIK(robot, cfg.wbik)
    ik.reset(q0.copy(), home=ik.body_state(robot.q_home))
    tq = TorqueQP(robot, cfg.torque)
    tq.reset(q0)
    t = task.control_times_s(dt)
    if hands is None:
        hands = hand_references(robot, task, t, q0)
    body = strategy.sample(np.append(t, t[-1] + dt)) if strategy is not None else None
    frozen = ik.body_state(q0)
    tau_max = tq.tau_max
    kp = np.array([j.kp for j in robot.cfg.joints]) * cfg.pd.scale
    kd = np.array([j.kd for j in robot.cfg.joints]) * cfg.pd.scale
    robot.forward(q0)
    feet0 = np.array(
        [robot.pin_data.oMf[robot.frame_id(f.body)].translation for f in robot.cfg.feet]
    )
    A_hull, b_hull = halfplanes(robot.support_polygon(q0))
    z0 = q0[2]

    n = len(t)
    rec = {
        "q": np.zeros((n, robot.nq)),
        "v": np.zeros((n, robot.nv)),
        "q_ref": np.zeros((n, robot.nq)),
        "v_ref": np.zeros((n, robot.nv)),
        "err_pos_m": np.zeros((n, 2)),
        "err_rot_rad": np.zeros((n, 2)),
        "p_world_com_m": np.zeros((n, 3)),
        "com_margin_m": np.zeros(n),
        "f_corners_n": np.zeros((n, 8, 3)),
        "f_feet_n": np.zeros((n, 2, 3)),
        "tau_nm": np.zeros((n, 24)),
        "tau_saturated": np.zeros((n, 24), dtype=bool),
        "foot_disp_m": np.zeros((n, 2)),
        "self_collisions": np.zeros(n, dtype=int),
        "fell": np.zeros(n, dtype=bool),
        "qp_status": np.ones(n, dtype=int),
        "wbik_step_s": np.zeros(n),
        "exec_step_s": np.zeros(n),
    }
    q_ref, v_ref = q0.copy(), np.zeros(robot.nv)
    ctrl_log = np.zeros((n, model.nu))
    fall_step: int | None = None
    last = n - 1
    stopped_early = False
    for k in range(n):
        q = robot.q_from_qpos(data.qpos)
        v = v_pin_from_qvel(idx, data.qpos, data.qvel)
        robot.forward(q)
        rec["q"][k], rec["v"][k], rec["q_ref"][k], rec["v_ref"][k] = q, v, q_ref, v_ref
        rec["err_pos_m"][k], rec["err_rot_rad"][k] = _hand_errors(robot, hands.T_world_hand[k])
        feet = np.array(
            [robot.pin_data.oMf[robot.frame_id(f.body)].translation for f in robot.cfg.feet]
        )
        rec["foot_disp_m"][k] = np.linalg.norm(feet - feet0, axis=1)
        com = robot.p_world_com(q)
        rec["p_world_com_m"][k] = com
        rec["com_margin_m"][k] = float(np.min(b_hull - A_hull @ com[:2]))
        f_feet, n_self, non_foot_floor = contacts.scan(data)
        rec["f_feet_n"][k], rec["self_collisions"][k] = f_feet, n_self
        R_err = (
            pin.Quaternion(q[3:7]).toRotationMatrix().T
            @ pin.Quaternion(q_ref[3:7]).toRotationMatrix()
        )
        tilt = math.degrees(float(np.linalg.norm(pin.log3(R_err))))
        fallen = non_foot_floor or q[2] < cfg.fall_height_frac * z0 or tilt > cfg.fall_tilt_deg
        if fallen and fall_step is None:
            fall_step = k
        rec["fell"][k] = fall_step is not None
        if k == n - 1 or (fall_step is not None and (k - fall_step) * dt >= cfg.stop_after_fall_s):
            last = k
            break
        if stop_on_failure is not None and (
            fall_step is not None
            or not stop_on_failure.within(rec["err_pos_m"][k], rec["err_rot_rad"][k])
            or rec["foot_disp_m"][k].max() >= SLIP_M
            or rec["com_margin_m"][k] < 0.0
        ):
            last, stopped_early = k, True
            break

        # reference: one diff-IK step on the reference state
        t_ik = time.perf_counter()
        if mode in ("hard", "arms_only"):
            nxt = _body_state(body, k + 1) if body is not None else frozen
            res = ik.step(q_ref, hands.at(k), mode, body_next=nxt)
        else:
            res = ik.step(q_ref, hands.at(k), mode, body=_body_state(body, k) if body else None)
        q_ref_next, v_ref = res.q_next, res.v
        t_ex = time.perf_counter()
        rec["wbik_step_s"][k] = t_ex - t_ik
        if executor == "torque":
            cmd = tq.solve(q, v, q_ref_next, v_ref)
            rec["exec_step_s"][k] = time.perf_counter() - t_ex
            tau = cmd.tau_nm
            rec["f_corners_n"][k], rec["qp_status"][k] = cmd.f_corners_n, cmd.status
            data.ctrl[idx.mj_actuator] = tau
            for _ in range(cfg.substeps):
                _apply_push(data, pelvis_body, push)
                mujoco.mj_step(model, data)
        else:
            for _ in range(cfg.substeps):
                qj = data.qpos[idx.mj_qpos]
                vj = data.qvel[idx.mj_dof]
                tau = np.clip(kp * (q_ref_next[7:] - qj) + kd * (v_ref[6:] - vj), -tau_max, tau_max)
                data.ctrl[idx.mj_actuator] = tau
                _apply_push(data, pelvis_body, push)
                mujoco.mj_step(model, data)
        rec["tau_nm"][k] = tau
        rec["tau_saturated"][k] = np.abs(tau) >= cfg.tau_saturation_frac * tau_max
        ctrl_log[k] = data.ctrl
        q_ref = q_ref_next
    wall = time.perf_counter() - wall0
    m = last + 1
    bare = _bare_physics_s(model, ctrl_log[:m], cfg.substeps) if measure_bare_physics else math.nan
    meta = {
        "robot": robot.name,
        "task_id": task.task_id,
        "family": task.family,
        "duration_s": task.duration_s,
        "mode": mode,
        "executor": executor,
        "strategy": strategy.to_dict() if strategy is not None else None,
        "changes": [asdict(c) | {"type": type(c).__name__} for c in changes],
        "push": asdict(push) if push is not None else None,
        "cfg": asdict(cfg),
        "wall_time_s": wall,
        "bare_physics_s": bare,
        "fall_time_s": float(t[fall_step]) if fall_step is not None else None,
        "stopped_early": stopped_early,
    }
    return RolloutRecord(t_s=t[:m], **{k2: a[:m] for k2, a in rec.items()}, meta=meta)


def _apply_push(data: mujoco.MjData, body: int, push: Push | None) -> None:
    if push is None:
        return
    active = push.t_s <= data.time < push.t_s + push.duration_s
    data.xfrc_applied[body, :3] = push.force_n if active else (0.0, 0.0, 0.0)


def _bare_physics_s(model: mujoco.MjModel, ctrl: np.ndarray, substeps: int) -> float:
    """Wall time of bare ``mj_step`` over the same number of steps, replaying the torques."""
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    t0 = time.perf_counter()
    for row in ctrl:
        data.ctrl[:] = row
        for _ in range(substeps):
            mujoco.mj_step(model, data)
    return time.perf_counter() - t0
