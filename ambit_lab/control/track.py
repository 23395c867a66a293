"""Kinematic tracking: run the diff-IK QP over a task, integrating its velocities exactly.

This is the kinematic half of execution (no dynamics): it produces the joint and pelvis
references a torque controller realises, and the frozen-body counterfactual that defines t_sat.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from ambit_lab.control.config import Mode, WbikCfg
from ambit_lab.control.recruitment import anticipation_margin_s, recruitment_onset_s
from ambit_lab.control.strategy import BodyRef, Strategy
from ambit_lab.control.tolerance import MILD, STRICT, TOLERANCES
from ambit_lab.control.wbik import BodyState, HandsRef, WholeBodyIK
from ambit_lab.model import Robot
from ambit_lab.model.support import signed_margin
from ambit_lab.tasks import Task

FD_DT_S = 1e-4  # central-difference step for the target twists [s]


@dataclass(frozen=True, kw_only=True)
class HandReferences:
    """World hand references over a time grid: poses (N, 2, 4, 4), twists (N, 2, 6)."""

    t_s: np.ndarray
    T_world_hand: np.ndarray
    twist_world: np.ndarray

    def at(self, k: int) -> HandsRef:
        return HandsRef(self.T_world_hand[k], self.twist_world[k])


def hand_references(robot: Robot, task: Task, t_s: np.ndarray, q0: np.ndarray) -> HandReferences:
    """The task's world targets for the hands of ``q0``, with twists by central differences of
    the (smooth, minimum-jerk) target poses."""
    T0 = [robot.T_world_frame(q0, f) for f in robot.cfg.hand_frames]
    T = np.stack(task.targets_world(T0[0], T0[1], t_s), axis=1)  # (N, 2, 4, 4)
    Tp = np.stack(task.targets_world(T0[0], T0[1], t_s + FD_DT_S), axis=1)
    Tm = np.stack(task.targets_world(T0[0], T0[1], t_s - FD_DT_S), axis=1)
    tw = np.zeros((*T.shape[:2], 6))
    tw[..., :3] = (Tp[..., :3, 3] - Tm[..., :3, 3]) / (2 * FD_DT_S)
    for k in range(T.shape[0]):
        for h in range(2):
            tw[k, h, 3:] = pin.log3(Tp[k, h, :3, :3] @ Tm[k, h, :3, :3].T) / (2 * FD_DT_S)
    return HandReferences(t_s=t_s, T_world_hand=T, twist_world=tw)


@dataclass(frozen=True, kw_only=True)
class KinematicRun:
    """A kinematic tracking run at the control rate.

    Attributes:
        t_s: times (N,) [s].
        q: configurations (N, nq), pinocchio layout.
        err_pos_m: hand position errors (N, 2) [m], left then right.
        err_rot_rad: hand orientation errors (N, 2) [rad].
        T_world_pelvis: pelvis poses (N, 4, 4).
        waist_rad: waist angles (N, 2) [rad].
        com_margin_m: CoM projection margin to the shrunk support polygon (N,) [m].
        status: QP status per step (N - 1,): 1 solved, negative a fallback.
    """

    mode: str
    t_s: np.ndarray
    q: np.ndarray
    err_pos_m: np.ndarray
    err_rot_rad: np.ndarray
    T_world_pelvis: np.ndarray
    waist_rad: np.ndarray
    com_margin_m: np.ndarray
    status: np.ndarray

    def pelvis_speed_mps(self) -> np.ndarray:
        """Pelvis linear speed (N - 1,) [m/s] from the integrated trajectory."""
        dp = np.diff(self.T_world_pelvis[:, :3, 3], axis=0)
        return np.linalg.norm(dp, axis=1) / np.diff(self.t_s)

    def pelvis_accel_mps2(self) -> np.ndarray:
        """Pelvis linear acceleration (N - 2,) [m/s^2] from the integrated trajectory."""
        v = np.diff(self.T_world_pelvis[:, :3, 3], axis=0) / np.diff(self.t_s)[:, None]
        return np.linalg.norm(np.diff(v, axis=0), axis=1) / np.diff(self.t_s)[1:]

    def t_rec_s(self) -> float:
        return recruitment_onset_s(self.t_s, self.T_world_pelvis, self.waist_rad)

    def summary(self, t_sat_s: float | None = None) -> dict[str, Any]:
        """JSON-ready figures of the run."""
        kp = int(np.argmax(self.err_pos_m.max(axis=1)))
        kr = int(np.argmax(self.err_rot_rad.max(axis=1)))
        t_rec = self.t_rec_s()
        out: dict[str, Any] = {
            "mode": self.mode,
            "steps": len(self.t_s),
            "worst_pos_err_m": float(self.err_pos_m[kp].max()),
            "worst_pos_err_t_s": float(self.t_s[kp]),
            "worst_rot_err_deg": math.degrees(float(self.err_rot_rad[kr].max())),
            "worst_rot_err_t_s": float(self.t_s[kr]),
            "t_rec_s": t_rec,
            "peak_pelvis_speed_mps": float(self.pelvis_speed_mps().max(initial=0.0)),
            "peak_pelvis_accel_mps2": float(self.pelvis_accel_mps2().max(initial=0.0)),
            "min_com_margin_m": float(self.com_margin_m.min()),
            "qp_fallback_steps": int(np.sum(self.status < 1)),
        }
        for tol in TOLERANCES:
            out[f"within_{tol.name}"] = bool(tol.within(self.err_pos_m, self.err_rot_rad).all())
        if t_sat_s is not None:
            out["t_sat_s"] = t_sat_s
            out["anticipation_margin_s"] = anticipation_margin_s(t_sat_s, t_rec)
        return {
            k: (None if isinstance(v, float) and not math.isfinite(v) else v)
            for k, v in out.items()
        }


def _hand_errors(robot: Robot, q: np.ndarray, ref: HandsRef) -> tuple[np.ndarray, np.ndarray]:
    robot.forward(q)
    ep, er = np.zeros(2), np.zeros(2)
    for h, (frame, T_ref) in enumerate(zip(robot.cfg.hand_frames, ref.T_world_hand, strict=True)):
        M = robot.pin_data.oMf[robot.frame_id(frame)]
        ep[h] = np.linalg.norm(T_ref[:3, 3] - M.translation)
        er[h] = np.linalg.norm(pin.log3(T_ref[:3, :3] @ M.rotation.T))
    return ep, er


def _body_state(ref: BodyRef, k: int) -> BodyState:
    return BodyState(
        ref.T_world_pelvis[k], ref.waist_rad[k], ref.twist_world[k], ref.waist_radps[k]
    )


def track(
    robot: Robot,
    task: Task,
    mode: Mode = "b1",
    *,
    strategy: Strategy | None = None,
    cfg: WbikCfg | None = None,
    q0: np.ndarray | None = None,
    home: BodyState | None = None,
    hands: HandReferences | None = None,
) -> KinematicRun:
    """Track a task kinematically with the diff-IK QP.

    Args:
        robot: the robot.
        task: the bimanual task.
        mode: ``b1`` (home reference), ``soft`` / ``hard`` (follow ``strategy``), ``arms_only``
            (the body follows ``strategy``, or stays frozen at ``q0`` when it is None).
        strategy: the body plan (soft, hard; optional for arms_only).
        cfg: QP configuration.
        q0: initial configuration (default: home).
        home: the posture reference of the body (default: the home posture).
        hands: precomputed hand references on the task's control grid (reused across runs of
            the same task and initial configuration).
    """
    ik = WholeBodyIK(robot, cfg)
    dt = ik.cfg.dt_s
    q = (robot.q_home if q0 is None else q0).copy()
    ik.reset(q, home=home or ik.body_state(robot.q_home))
    t = task.control_times_s(dt)
    if hands is None:
        hands = hand_references(robot, task, t, q)
    body: BodyRef | None = None
    if strategy is not None:
        body = strategy.sample(np.append(t, t[-1] + dt))
    elif mode in ("soft", "hard"):
        raise ValueError(f"mode {mode!r} needs a strategy")
    frozen = ik.body_state(q)
    n = len(t)
    qs = np.zeros((n, robot.nq))
    ep, er = np.zeros((n, 2)), np.zeros((n, 2))
    com_margin = np.zeros(n)
    status = np.ones(n - 1, dtype=int)
    hull = robot.support_polygon(q)
    for k in range(n):
        qs[k] = q
        ep[k], er[k] = _hand_errors(robot, q, hands.at(k))
        com_margin[k] = signed_margin(robot.p_world_com(q)[:2], hull) - ik.cfg.com_margin_m
        if k == n - 1:
            break
        if mode in ("hard", "arms_only"):
            nxt = _body_state(body, k + 1) if body is not None else frozen
            res = ik.step(q, hands.at(k), mode, body_next=nxt)
        else:
            res = ik.step(q, hands.at(k), mode, body=_body_state(body, k) if body else None)
        q, status[k] = res.q_next, res.status
    T_pelvis = np.tile(np.eye(4), (n, 1, 1))
    T_pelvis[:, :3, 3] = qs[:, :3]
    T_pelvis[:, :3, :3] = [pin.Quaternion(qq[3:7]).toRotationMatrix() for qq in qs]
    return KinematicRun(
        mode=mode,
        t_s=t,
        q=qs,
        err_pos_m=ep,
        err_rot_rad=er,
        T_world_pelvis=T_pelvis,
        waist_rad=qs[:, ik.waist_q],
        com_margin_m=com_margin,
        status=status,
    )


def frozen_body_t_sat_s(
    robot: Robot, task: Task, cfg: WbikCfg | None = None
) -> tuple[float, KinematicRun]:
    """t_sat: the first time the frozen-body counterfactual (pelvis and waist frozen at home,
    the arms tracking by the arms-only QP) exceeds the strict tolerance; ``inf`` if never."""
    run = track(robot, task, "arms_only", cfg=cfg)
    return STRICT.first_exceed_s(run.t_s, run.err_pos_m, run.err_rot_rad), run


def tracks_within(run: KinematicRun, tol: Any = MILD) -> bool:
    """Whether both hands stayed within the tolerance at every step."""
    return bool(tol.within(run.err_pos_m, run.err_rot_rad).all())
