"""Kinematic tracking: run the diff-IK QP over a task, integrating its velocities exactly.

This is the kinematic half of execution (no dynamics): it produces the joint and pelvis
references a torque controller realises, and the frozen-body counterfactual that defines t_sat.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ambit_lab.control.config import Mode, WbikCfg
from ambit_lab.control.hands import HandReferences, hand_references
from ambit_lab.control.recruitment import anticipation_margin_s, recruitment_onset_s
from ambit_lab.control.rollout import plan_reference
from ambit_lab.control.simulation import RolloutCfg, Simulation
from ambit_lab.control.strategy import Strategy
from ambit_lab.control.tolerance import MILD, STRICT, TOLERANCES
from ambit_lab.control.wbik import BodyState
from ambit_lab.model import Robot
from ambit_lab.tasks import Task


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
        com_shrunk_margin_m: CoM projection margin (N,) [m] to the support polygon shrunk by
            the QP's ``com_shrink_m`` (> 0 inside).
        status: QP status per step (N - 1,): 1 solved, negative a fallback.
    """

    mode: str
    t_s: np.ndarray
    q: np.ndarray
    err_pos_m: np.ndarray
    err_rot_rad: np.ndarray
    T_world_pelvis: np.ndarray
    waist_rad: np.ndarray
    com_shrunk_margin_m: np.ndarray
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
            "min_com_shrunk_margin_m": float(self.com_shrunk_margin_m.min()),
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
    """Track a task kinematically with the diff-IK QP (a loop over the kinematic
    :class:`~ambit_lab.control.simulation.Simulation`).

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
    wbik = cfg or WbikCfg()
    sim = Simulation(robot, mode, executor="kinematic", cfg=RolloutCfg(wbik=wbik))
    ref = plan_reference(strategy, task, wbik.dt_s)
    if ref is None and mode in ("soft", "hard"):
        raise ValueError(f"mode {mode!r} needs a strategy")
    sim.reset(task, hands=hands, q0=q0, home=home)
    while not sim.done:
        sim.step(ref)
    rec = sim.record()
    return KinematicRun(
        mode=mode,
        t_s=rec.t_s,
        q=rec.q,
        err_pos_m=rec.err_pos_m,
        err_rot_rad=rec.err_rot_rad,
        T_world_pelvis=rec.T_world_pelvis,
        waist_rad=rec.q[:, robot.index.waist_q],
        com_shrunk_margin_m=rec.com_support_margin_m - wbik.com_shrink_m,
        status=rec.wbik_status[:-1],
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


__all__ = [
    "HandReferences",
    "KinematicRun",
    "frozen_body_t_sat_s",
    "hand_references",
    "track",
    "tracks_within",
]
