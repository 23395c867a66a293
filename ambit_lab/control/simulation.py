"""The steppable simulation: one execution loop that every caller drives step by step.

A :class:`Simulation` holds the MuJoCo data, the diff-IK QP, the executor and the record being
written. :meth:`Simulation.reset` puts the robot at its initial state for a task and measures it;
:meth:`Simulation.step` takes the body reference for this control step (any
:class:`~ambit_lab.control.body_reference.BodyReference`: a plan, a hold, a blend; it may change
between any two steps), runs one diff-IK step on the reference state, lets the executor realise
it over one control period and returns what was measured at the next step.

Executors:

- ``torque``: the whole-body torque QP (:mod:`ambit_lab.control.torque_qp`) at 100 Hz, its
  torques held over the 5 physics steps of each control period (zero-order hold);
- ``pd``: joint-space PD toward the reference at every physics step, the pelvis unactuated
  (kept to show that it topples the robot once the body moves);
- ``kinematic``: no physics; the measured state is the diff-IK's reference state (kinematic
  tracking, the frozen-body counterfactual).

The diff-IK runs on its own reference state (it integrates its velocities), not on the measured
state: the executor closes the loop. Hand errors, CoM, contacts and the fall detector are
measured on the simulated robot. The robot has fallen when a geom other than a foot touches the
floor, the pelvis drops below ``fall_height_frac`` of its initial height, or the pelvis
orientation is more than ``fall_tilt_deg`` off its reference (control lost).

Each component owns its pinocchio data (the diff-IK, the torque QP and the measurement here), so
several simulations of one robot can run side by side in threads.

A caller that shows progress or lets a user cancel passes ``on_step`` (a :data:`StepHook`): it
is called after every control step with the steps done and the steps of the run, and whatever
it raises stops the run there (the exception reaches the caller of :meth:`Simulation.step`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any, Literal, NamedTuple

import mujoco
import numpy as np
import pinocchio as pin

from ambit_lab.control import fast
from ambit_lab.control.body_reference import BodyReference, HoldReference
from ambit_lab.control.config import MODES, Mode, WbikCfg
from ambit_lab.control.contacts import ContactScanner
from ambit_lab.control.hands import HandReferences, hand_references
from ambit_lab.control.model_changes import ModelChange, executed_model
from ambit_lab.control.record import SLIP_M, RolloutRecord
from ambit_lab.control.tolerance import Tolerance
from ambit_lab.control.torque_qp import TorqueQP, TorqueQpCfg
from ambit_lab.control.wbik import BodyState, ExtraRows, WholeBodyIK
from ambit_lab.model import Robot
from ambit_lab.model.indexing import v_pin_from_qvel
from ambit_lab.model.support import halfplanes
from ambit_lab.tasks import Task

Executor = Literal["torque", "pd", "kinematic"]
EXECUTORS: tuple[str, ...] = ("torque", "pd", "kinematic")
#: Which implementation solves the two QPs: ``fast`` (the compiled extension of
#: :mod:`ambit_lab.control.fast`, same solutions to round-off), ``python`` (the reference), or
#: ``auto`` (fast when it is built).
Backend = Literal["auto", "fast", "python"]
BACKENDS: tuple[str, ...] = ("auto", "fast", "python")
#: Called after each control step as ``on_step(steps_done, steps_total)``; it may raise to stop
#: the run (a cancel button), the exception propagating to the loop's caller.
StepHook = Callable[[int, int], None]


def resolve_backend(backend: Backend) -> Literal["fast", "python"]:
    """The backend that ``backend`` names here: ``auto`` is ``fast`` when the extension loads."""
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; backends: {', '.join(BACKENDS)}")
    if backend == "python":
        return "python"
    if fast.available():
        return "fast"
    if backend == "fast":
        raise ImportError(fast.build_hint())
    return "python"


@dataclass(frozen=True, kw_only=True)
class PdGains:
    """Joint PD of the ``pd`` executor: the hardware gains scaled by ``scale`` [-]."""

    scale: float = 8.0


@dataclass(frozen=True, kw_only=True)
class RolloutCfg:
    """Configuration of a simulation (a rollout)."""

    wbik: WbikCfg = field(default_factory=WbikCfg)
    torque: TorqueQpCfg = field(default_factory=TorqueQpCfg)
    pd: PdGains = field(default_factory=PdGains)
    substeps: int = 5  # physics steps per control step (2 ms x 5 = 10 ms)
    fall_height_frac: float = 0.6  # pelvis below this share of its initial height: fallen
    fall_tilt_deg: float = 30.0  # pelvis orientation this far from its reference: fallen
    stop_after_fall_s: float = 0.3  # keep simulating this long after a fall, then stop
    tau_saturation_frac: float = 0.99  # |tau| at this share of its limit counts as saturated
    backend: Backend = "auto"  # who solves the QPs (see BACKENDS); the record says which ran


@dataclass(frozen=True, kw_only=True)
class Push:
    """An external force on the pelvis body (world axes) over a time window."""

    t_s: float
    force_n: tuple[float, float, float]
    duration_s: float = 0.1


class Measurement(NamedTuple):
    """What was measured at one control step.

    Attributes:
        k: step index; t_s: time [s].
        q, v: measured state (nq,), (nv,), pinocchio layout.
        q_ref: the diff-IK reference state (nq,).
        err_pos_m, err_rot_rad: hand errors (2,) [m], [rad], left then right.
        p_world_com_m: centre of mass (3,) [m].
        com_support_margin_m: CoM projection margin to the initial support polygon [m]
            (> 0 inside).
        fell: the fall detector fired at or before this step.
    """

    k: int
    t_s: float
    q: np.ndarray
    v: np.ndarray
    q_ref: np.ndarray
    err_pos_m: np.ndarray
    err_rot_rad: np.ndarray
    p_world_com_m: np.ndarray
    com_support_margin_m: float
    fell: bool


def _record_arrays(n: int, nq: int, nv: int, nj: int) -> dict[str, np.ndarray]:
    return {
        "q": np.zeros((n, nq)),
        "v": np.zeros((n, nv)),
        "q_ref": np.zeros((n, nq)),
        "v_ref": np.zeros((n, nv)),
        "err_pos_m": np.zeros((n, 2)),
        "err_rot_rad": np.zeros((n, 2)),
        "p_world_com_m": np.zeros((n, 3)),
        "com_support_margin_m": np.zeros(n),
        "f_corners_n": np.zeros((n, 8, 3)),
        "f_feet_n": np.zeros((n, 2, 3)),
        "tau_nm": np.zeros((n, nj)),
        "tau_saturated": np.zeros((n, nj), dtype=bool),
        "foot_disp_m": np.zeros((n, 2)),
        "self_collisions": np.zeros(n, dtype=int),
        "fell": np.zeros(n, dtype=bool),
        "qp_status": np.ones(n, dtype=int),
        "wbik_status": np.ones(n, dtype=int),
        "wbik_step_s": np.zeros(n),
        "exec_step_s": np.zeros(n),
    }


class Simulation:
    """One robot executing one task, a control step at a time.

    Usage::

        sim = Simulation(robot, "soft")
        sim.reset(task)
        while not sim.done:
            sim.step(reference)  # a BodyReference; may change between steps
        record = sim.record()

    ``extra_rows`` adds linear rows to the diff-IK QP in b1 and soft modes (see
    :class:`~ambit_lab.control.wbik.ExtraRows`; the reactive baseline with a test-time shift
    as bounds). ``on_step`` is called after every step (:data:`StepHook`).
    """

    def __init__(
        self,
        robot: Robot,
        mode: Mode = "b1",
        *,
        executor: Executor = "torque",
        cfg: RolloutCfg | None = None,
        changes: tuple[ModelChange, ...] = (),
        push: Push | None = None,
        extra_rows: ExtraRows | None = None,
        on_step: StepHook | None = None,
    ) -> None:
        if executor not in EXECUTORS:
            raise ValueError(f"unknown executor {executor!r}; executors: {', '.join(EXECUTORS)}")
        if mode not in MODES:
            raise ValueError(f"unknown mode {mode!r}; modes: {', '.join(MODES)}")
        if executor == "kinematic" and (changes or push is not None):
            raise ValueError("the kinematic executor has no physics: no model changes or pushes")
        self.robot, self.mode, self.executor = robot, mode, executor
        self._mode0 = mode
        self.cfg = cfg or RolloutCfg()
        self.changes, self.push = changes, push
        self.on_step = on_step
        self.dt_s = self.cfg.wbik.dt_s
        self.backend = resolve_backend(self.cfg.backend)
        fast_qp = self.backend == "fast"
        # the compiled diff-IK has no extra rows: with them, the Python one solves it
        self.ik: WholeBodyIK = (
            fast.FastWholeBodyIK(robot, self.cfg.wbik)
            if fast_qp and extra_rows is None
            else WholeBodyIK(robot, self.cfg.wbik, extra_rows)
        )
        tq_cls = fast.FastTorqueQP if fast_qp else TorqueQP
        self.tq: TorqueQP | None = tq_cls(robot, self.cfg.torque) if executor == "torque" else None
        self.pin_data = robot.pin_model.createData()
        self._fast_measure = fast.FastMeasure(robot) if self.backend == "fast" else None
        self.model: mujoco.MjModel | None = None
        self.data: mujoco.MjData | None = None
        self.contacts: ContactScanner | None = None
        if executor != "kinematic":
            self.model = executed_model(robot, changes)
            self.data = mujoco.MjData(self.model)
            self.contacts = ContactScanner(robot, self.model)
            self._pelvis_body = self.model.body(robot.mj_model.body(1).name).id
            if abs(self.dt_s - self.cfg.substeps * self.model.opt.timestep) > 1e-12:
                raise ValueError(
                    f"control period {self.dt_s} s is not {self.cfg.substeps} physics steps of "
                    f"{self.model.opt.timestep} s"
                )
        self._hand_ids = [robot.frame_id(h) for h in robot.cfg.hand_frames]
        self._foot_ids = [robot.frame_id(f.body) for f in robot.cfg.feet]
        self.tau_max = np.array([j.tau_max_nm for j in robot.cfg.joints])
        self._cos_fall_tilt = math.cos(math.radians(self.cfg.fall_tilt_deg))
        self._kp = np.array([j.kp for j in robot.cfg.joints]) * self.cfg.pd.scale
        self._kd = np.array([j.kd for j in robot.cfg.joints]) * self.cfg.pd.scale
        self.task: Task | None = None
        self.k = -1

    def __repr__(self) -> str:
        return (
            f"Simulation(robot={self.robot.name!r}, mode={self.mode!r}, "
            f"executor={self.executor!r}, k={self.k})"
        )

    # --- set-up ------------------------------------------------------------------------------
    def reset(
        self,
        task: Task,
        *,
        hands: HandReferences | None = None,
        q0: np.ndarray | None = None,
        home: BodyState | None = None,
        stop_on_failure: Tolerance | None = None,
        t_start_s: float = 0.0,
        t_stop_s: float | None = None,
    ) -> Measurement:
        """Start ``task`` from the home keyframe (physics) or ``q0`` (kinematic) and measure.

        Args:
            task: the bimanual task (its control grid sets the number of steps).
            hands: precomputed hand references on the task's control grid from ``q0``.
            q0: initial configuration of the kinematic executor (default: home); the physics
                executors always start from the scene's home keyframe.
            home: the posture reference of b1 (default: the home posture).
            stop_on_failure: end the run at the first step where it can no longer be valid at
                this tolerance (hands outside it, a fall, slip, the CoM outside the support
                polygon); ``meta["stopped_early"]`` then says so. Labels at this and every
                tighter tolerance are unchanged by stopping.
            t_start_s, t_stop_s: run only the steps of the task's control grid in
                [t_start_s, t_stop_s] [s] (default: the whole task), e.g. a kinematic pass over
                the next second of a plan from a measured ``q0`` (the planner's verification).
                ``hands``, when given, lie on the whole task's grid; steps keep the task's
                times, so body references are queried at absolute task times.
        """
        robot = self.robot
        self._wall0 = time.perf_counter()
        if self.data is not None:
            assert self.model is not None
            mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.key("home").id)
            mujoco.mj_forward(self.model, self.data)
            q = robot.q_from_qpos(self.data.qpos)
        else:
            q = (robot.q_home if q0 is None else q0).copy()
        self.task = task
        self.t = task.control_times_s(self.dt_s)
        self.hands = hands if hands is not None else hand_references(robot, task, self.t, q)
        if len(self.hands.t_s) != len(self.t):
            raise ValueError(
                f"hand references have {len(self.hands.t_s)} steps, the task {len(self.t)}"
            )
        if t_start_s != 0.0 or t_stop_s is not None:
            self.t, self.hands = _window(self.t, self.hands, t_start_s, t_stop_s)
        self.ik.reset(q.copy(), home=home or self.ik.body_state(robot.q_home))
        if self.tq is not None:
            self.tq.reset(q)
        self.frozen = HoldReference(self.ik.body_state(q))
        self.stop_on_failure = stop_on_failure
        pin.framesForwardKinematics(robot.pin_model, self.pin_data, q)
        self._feet0 = np.array([self.pin_data.oMf[f].translation for f in self._foot_ids])
        self._A_hull, self._b_hull = halfplanes(robot.support_polygon(q))
        if self._fast_measure is not None:
            self._fast_measure.reset(self._feet0, self._A_hull, self._b_hull)
        self._z0 = q[2]
        n = len(self.t)
        self.rec = _record_arrays(n, robot.nq, robot.nv, len(robot.cfg.joints))
        self._ctrl = np.zeros((n, self.model.nu)) if self.model is not None else None
        self._contact_log: list[tuple[float, int, int, float]] = []
        self.q_ref, self.v_ref = q.copy(), np.zeros(robot.nv)
        self.fall_step: int | None = None
        self.stopped_early = False
        self.done = False
        self.k = 0
        return self._measure()

    # --- one control step --------------------------------------------------------------------
    def set_mode(self, mode: Mode) -> None:
        """Change the diff-IK mode from the next step on (e.g. a planner falling back to the
        reactive b1 tracker and back); the record's ``meta["mode"]`` keeps the initial mode."""
        if mode not in MODES:
            raise ValueError(f"unknown mode {mode!r}; modes: {', '.join(MODES)}")
        self.mode = mode

    def body_reference_for_step(self, body: BodyReference | None) -> BodyState | None:
        """The body state the diff-IK is given at the current step: the current step's (soft),
        the next step's (hard, arms-only; the frozen body when ``body`` is None), none (b1)."""
        k = self.k
        if self.mode == "b1":
            return None
        if self.mode == "soft":
            if body is None:
                raise ValueError("soft mode needs a body reference at every step")
            return body.at(float(self.t[k]))
        t_next = float(self.t[k] + self.dt_s) if k + 1 >= len(self.t) else float(self.t[k + 1])
        return (body or self.frozen).at(t_next)

    def step(self, body: BodyReference | None = None) -> Measurement:
        """Advance one control period under the body reference ``body`` and measure.

        ``body`` is ignored in b1 mode; it is required in soft and hard modes; in arms-only mode
        None holds the body where it started (the frozen-body counterfactual).
        """
        if self.done or self.task is None:
            raise RuntimeError("Simulation.step: the run is over (or reset() was never called)")
        k, rec = self.k, self.rec
        state = self.body_reference_for_step(body)
        if self.mode == "hard" and body is None:
            raise ValueError("hard mode needs a body reference at every step")
        t_ik = time.perf_counter()
        if self.mode in ("hard", "arms_only"):
            res = self.ik.step(self.q_ref, self.hands.at(k), self.mode, body_next=state)
        else:
            res = self.ik.step(self.q_ref, self.hands.at(k), self.mode, body=state)
        q_ref_next, v_ref = res.q_next, res.v
        t_ex = time.perf_counter()
        rec["wbik_step_s"][k] = t_ex - t_ik
        rec["wbik_status"][k] = res.status
        if self.executor == "torque":
            self._execute_torque(k, q_ref_next, v_ref, t_ex)
        elif self.executor == "pd":
            self._execute_pd(k, q_ref_next, v_ref)
        self.q_ref, self.v_ref = q_ref_next, v_ref
        self.k = k + 1
        m = self._measure()
        if self.on_step is not None:
            self.on_step(self.k, len(self.t) - 1)  # the run has len(t) - 1 steps
        return m

    def _execute_torque(self, k: int, q_ref: np.ndarray, v_ref: np.ndarray, t_ex: float) -> None:
        assert self.tq is not None and self.data is not None and self.model is not None
        rec, data = self.rec, self.data
        cmd = self.tq.solve(rec["q"][k], rec["v"][k], q_ref, v_ref)
        rec["exec_step_s"][k] = time.perf_counter() - t_ex
        rec["f_corners_n"][k], rec["qp_status"][k] = cmd.f_corners_n, cmd.status
        data.ctrl[self.robot.index.mj_actuator] = cmd.tau_nm
        for _ in range(self.cfg.substeps):
            self._apply_push()
            mujoco.mj_step(self.model, data)
        self._log_torque(k, cmd.tau_nm)

    def _execute_pd(self, k: int, q_ref: np.ndarray, v_ref: np.ndarray) -> None:
        assert self.data is not None and self.model is not None
        idx, data = self.robot.index, self.data
        tau = np.zeros(len(self.tau_max))
        for _ in range(self.cfg.substeps):
            qj, vj = data.qpos[idx.mj_qpos], data.qvel[idx.mj_dof]
            tau = self._kp * (q_ref[7:] - qj) + self._kd * (v_ref[6:] - vj)
            tau = np.clip(tau, -self.tau_max, self.tau_max)
            data.ctrl[idx.mj_actuator] = tau
            self._apply_push()
            mujoco.mj_step(self.model, data)
        self._log_torque(k, tau)

    def _log_torque(self, k: int, tau: np.ndarray) -> None:
        assert self.data is not None and self._ctrl is not None
        self.rec["tau_nm"][k] = tau
        self.rec["tau_saturated"][k] = np.abs(tau) >= self.cfg.tau_saturation_frac * self.tau_max
        self._ctrl[k] = self.data.ctrl

    def _apply_push(self) -> None:
        push, data = self.push, self.data
        if push is None or data is None:
            return
        active = push.t_s <= data.time < push.t_s + push.duration_s
        data.xfrc_applied[self._pelvis_body, :3] = push.force_n if active else (0.0, 0.0, 0.0)

    # --- measurement -------------------------------------------------------------------------
    def _measure(self) -> Measurement:
        """Measure step ``self.k`` into the record and decide whether the run is over."""
        k, rec, cfg = self.k, self.rec, self.cfg
        q, v = rec["q"][k], rec["v"][k]  # written in place (views of the record)
        rec["q_ref"][k], rec["v_ref"][k] = self.q_ref, self.v_ref
        hands_T = self.hands.T_world_hand[k]
        ep, er, disp = rec["err_pos_m"][k], rec["err_rot_rad"][k], rec["foot_disp_m"][k]
        fm, data = self._fast_measure, self.data
        if fm is not None:
            if data is not None:
                m = fm.from_mujoco(data.qpos, data.qvel, hands_T, self.q_ref[3:7], q, v)
            else:
                q[:], v[:] = self.q_ref, self.v_ref
                m = fm.from_q(q, hands_T, self.q_ref[3:7])
            rec["p_world_com_m"][k] = m[0:3]
            ep[:], er[:], disp[:] = m[3:5], m[5:7], m[7:9]
            cos_tilt, margin = float(m[9]), float(m[10])
        else:
            cos_tilt, margin = self._measure_python(q, v, hands_T)
        rec["com_support_margin_m"][k] = margin
        fallen = False
        if self.data is not None:
            assert self.contacts is not None
            scan = self.contacts.scan(self.data)
            rec["f_feet_n"][k], rec["self_collisions"][k] = scan.f_feet_n, len(scan.self_pairs)
            if scan.self_pairs:
                t_now = float(self.t[k])
                self._contact_log.extend((t_now, a, b, d) for a, b, d in scan.self_pairs)
            fallen = (
                scan.non_foot_floor
                or q[2] < cfg.fall_height_frac * self._z0
                or cos_tilt < self._cos_fall_tilt
            )
        if fallen and self.fall_step is None:
            self.fall_step = k
        rec["fell"][k] = self.fall_step is not None
        if k == len(self.t) - 1 or (
            self.fall_step is not None and (k - self.fall_step) * self.dt_s >= cfg.stop_after_fall_s
        ):
            self.done = True
        elif self.stop_on_failure is not None and (
            self.fall_step is not None
            or ep.max() > self.stop_on_failure.pos_m
            or er.max() > self.stop_on_failure.rot_rad
            or rec["foot_disp_m"][k].max() >= SLIP_M
            or margin < 0.0
        ):
            self.done, self.stopped_early = True, True
        fell = self.fall_step is not None
        com = rec["p_world_com_m"][k]
        return Measurement(k, float(self.t[k]), q, v, rec["q_ref"][k], ep, er, com, margin, fell)

    def _measure_python(
        self, q: np.ndarray, v: np.ndarray, hands_T: np.ndarray
    ) -> tuple[float, float]:
        """The reference of the compiled measurement: state conversion, CoM, hand errors,
        foot displacements into the record at step k; returns (cos of the pelvis tilt, CoM
        support margin [m])."""
        robot, k, rec = self.robot, self.k, self.rec
        model, pdata = robot.pin_model, self.pin_data
        if self.data is not None:
            q[:] = robot.q_from_qpos(self.data.qpos)
            v[:] = v_pin_from_qvel(robot.index, self.data.qpos, self.data.qvel)
        else:
            q[:], v[:] = self.q_ref, self.v_ref
        com = pin.centerOfMass(model, pdata, q, False)  # runs forward kinematics
        pin.updateFramePlacements(model, pdata)
        ep, er = rec["err_pos_m"][k], rec["err_rot_rad"][k]
        for h, fid in enumerate(self._hand_ids):
            M = pdata.oMf[fid]
            d = hands_T[h, :3, 3] - M.translation
            ep[h] = math.sqrt(float(d @ d))
            w = pin.log3(hands_T[h, :3, :3] @ M.rotation.T)
            er[h] = math.sqrt(float(w @ w))
        for i, fid in enumerate(self._foot_ids):
            d = pdata.oMf[fid].translation - self._feet0[i]
            rec["foot_disp_m"][k, i] = math.sqrt(float(d @ d))
        R_err = pdata.oMi[1].rotation.T @ pin.Quaternion(self.q_ref[3:7]).toRotationMatrix()
        rec["p_world_com_m"][k] = com
        margin = float((self._b_hull - self._A_hull @ com[:2]).min())
        return 0.5 * (float(np.trace(R_err)) - 1.0), margin

    # --- the record --------------------------------------------------------------------------
    @property
    def ctrl_log(self) -> np.ndarray:
        """Motor controls applied (steps so far, nu) (physics executors)."""
        if self._ctrl is None:
            raise RuntimeError("the kinematic executor applies no controls")
        return self._ctrl[: self.k]

    def self_collision_report(self) -> dict[str, Any] | None:
        """The bodies that touched: the first contact and every pair over the run (None if
        none). Depths are penetration [m] (positive: overlapping)."""
        if not self._contact_log or self.contacts is None:
            return None
        name = self.contacts.body_name
        pairs: dict[tuple[int, int], dict[str, Any]] = {}
        for t_s, a, b, depth in self._contact_log:
            key = (a, b)
            if key not in pairs:
                pairs[key] = {
                    "bodies": [name(a), name(b)],
                    "first_t_s": t_s,
                    "steps": 0,
                    "max_depth_m": 0.0,
                }
            p = pairs[key]
            p["steps"] += 1
            p["max_depth_m"] = max(p["max_depth_m"], depth)
        t0, a0, b0, d0 = self._contact_log[0]
        return {
            "first": {"t_s": t0, "bodies": [name(a0), name(b0)], "depth_m": d0},
            "pairs": sorted(pairs.values(), key=lambda p: p["first_t_s"]),
        }

    def record(self, **meta: Any) -> RolloutRecord:
        """The record of the steps measured so far, with metadata (extra keys from ``meta``)."""
        if self.task is None:
            raise RuntimeError("Simulation.record: reset() was never called")
        m = self.k + 1
        task = self.task
        info = {
            "robot": self.robot.name,
            "task_id": task.task_id,
            "family": task.family,
            "duration_s": task.duration_s,
            "mode": self._mode0,
            "executor": self.executor,
            "backend": self.backend,
            "changes": [asdict(c) | {"type": type(c).__name__} for c in self.changes],
            "push": asdict(self.push) if self.push is not None else None,
            "cfg": asdict(self.cfg),
            "wall_time_s": time.perf_counter() - self._wall0,
            "fall_time_s": float(self.t[self.fall_step]) if self.fall_step is not None else None,
            "stopped_early": self.stopped_early,
            "self_collision": self.self_collision_report(),
            **meta,
        }
        arrays = {name: a[:m] for name, a in self.rec.items()}
        return RolloutRecord(t_s=self.t[:m].copy(), **arrays, meta=info)


def _window(
    t: np.ndarray, hands: HandReferences, t_start_s: float, t_stop_s: float | None
) -> tuple[np.ndarray, HandReferences]:
    """The steps of grid ``t`` in [t_start_s, t_stop_s] and their hand references."""
    i0 = int(np.searchsorted(t, t_start_s - 1e-9))
    i1 = len(t) if t_stop_s is None else int(np.searchsorted(t, t_stop_s + 1e-9))
    if i1 - i0 < 2:
        raise ValueError(
            f"the window [{t_start_s}, {t_stop_s}] s holds fewer than 2 control steps of the task"
        )
    sl = slice(i0, i1)
    return t[sl], HandReferences(
        t_s=hands.t_s[sl], T_world_hand=hands.T_world_hand[sl], twist_world=hands.twist_world[sl]
    )


def bare_physics_s(model: mujoco.MjModel, ctrl: np.ndarray, substeps: int) -> float:
    """Wall time of bare ``mj_step`` over the same number of steps, replaying the torques."""
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    t0 = time.perf_counter()
    for row in ctrl:
        data.ctrl[:] = row
        for _ in range(substeps):
            mujoco.mj_step(model, data)
    return time.perf_counter() - t0
