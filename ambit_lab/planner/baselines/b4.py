"""B4, test-time re-optimisation (paper Sec. V): 16 whole-body QP trajectories from
random-restart references with full preview, filtered by the same checkers, the best by cost
executed. With a wrist payload the checkers include the planner's quasi-static CoM check
(:class:`~ambit_lab.planner.verify.PayloadComCheck`) over each restart's track.

Each restart is a kinematic soft-mode track of the whole task (:func:`~ambit_lab.control.track`)
whose body reference is a random smooth pelvis and waist offset from home (minimum-jerk through
``n_waypoints`` random offsets at random times, as the oracle's null-space candidates, but
around home rather than around the reactive run: a restart, not a perturbation). The hand
tasks dominate the QP, so each track follows the whole preview of the task and recruits the
body where its reference lets it. The tracks' body motions (resampled at 50 ms) are filtered by
the constraint set, ranked by the selector's cost with ``C_EE`` replaced by the track's exact
time-mean hand position error, and the cheapest is executed in full dynamics (soft mode, a
single plan at t = 0, the rollout clock paused while it is computed). Nothing survives the
filter: the home reference (the fallback).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from ambit_lab.control.body_reference import HoldReference, PlanReference
from ambit_lab.control.hands import hand_references
from ambit_lab.control.model_changes import ModelChange
from ambit_lab.control.record import RolloutRecord
from ambit_lab.control.simulation import RolloutCfg, Simulation
from ambit_lab.control.strategy import STRATEGY_DT_S, Strategy
from ambit_lab.control.track import track
from ambit_lab.model import Robot
from ambit_lab.oracle.candidates import strategy_of_run
from ambit_lab.planner.constraints import ConstraintSet
from ambit_lab.planner.cost import CostCfg, CostModel
from ambit_lab.planner.verify import PayloadComCheck, VerifyCfg
from ambit_lab.tasks import Task
from ambit_lab.tasks.minjerk import minjerk_scaling


@dataclass(frozen=True, kw_only=True)
class B4Cfg:
    """Restarts and the ranges of their random references (half-ranges, from home)."""

    n_restarts: int = 16
    pelvis_m: tuple[float, float, float] = (0.05, 0.05, 0.05)
    pelvis_rot_rad: tuple[float, float, float] = (0.08, 0.12, 0.15)
    waist_rad: float = 0.35
    n_waypoints: int = 3
    payload_check_every: int = 5  # the payload CoM check on every 5th control step (50 ms)
    cost: CostCfg = field(default_factory=CostCfg)
    rollout: RolloutCfg = field(default_factory=RolloutCfg)


def random_smooth_offsets(
    rng: np.random.Generator, t_s: np.ndarray, half: np.ndarray, n_waypoints: int
) -> np.ndarray:
    """A smooth random trajectory (N, D) from zero through ``n_waypoints`` random offsets within
    ``+-half`` at sorted random times in [0.15 T, 0.9 T] (minimum-jerk between them)."""
    T = t_s[-1]
    times = np.concatenate([[0.0], np.sort(rng.uniform(0.15 * T, 0.9 * T, n_waypoints))])
    values = np.vstack([np.zeros(len(half)), rng.uniform(-half, half, (n_waypoints, len(half)))])
    out = np.zeros((len(t_s), len(half)))
    for k in range(n_waypoints):
        t0, t1 = times[k], times[k + 1]
        s = minjerk_scaling(np.clip((t_s - t0) / (t1 - t0), 0.0, 1.0))[0]
        seg = (t_s >= t0) if k == 0 else (t_s > t0)
        out[seg] = values[k] + s[seg, None] * (values[k + 1] - values[k])
    out[t_s > times[-1]] = values[-1]
    return out


@dataclass(frozen=True, kw_only=True, eq=False)
class B4Plan:
    """The re-optimisation's outcome.

    Attributes:
        chosen: the executed strategy (None: nothing survived, home held).
        strategies: the restarts' body motions; costs (R,) (inf where struck out);
        feasible: (R,) survivors of the filter; ee_err_m: (R,) time-mean hand error [m];
        wall_s: wall time of the whole re-optimisation [s].
    """

    chosen: Strategy | None
    index: int | None
    strategies: tuple[Strategy, ...]
    costs: np.ndarray
    feasible: np.ndarray
    ee_err_m: np.ndarray
    wall_s: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "index": self.index,
            "restarts": len(self.strategies),
            "survivors": int(self.feasible.sum()),
            "costs": [float(c) if np.isfinite(c) else None for c in self.costs],
            "ee_err_m": self.ee_err_m.tolist(),
            "wall_s": self.wall_s,
        }


class B4:
    """The re-optimisation baseline of one robot under one constraint set."""

    def __init__(
        self,
        robot: Robot,
        cfg: B4Cfg | None = None,
        constraints: ConstraintSet | None = None,
        cost_model: CostModel | None = None,
        payload_kg: tuple[float, float] = (0.0, 0.0),
    ) -> None:
        self.robot = robot
        self.payload_check = PayloadComCheck(robot, payload_kg, VerifyCfg().payload_com_margin_m)
        self.cfg = cfg or B4Cfg()
        self.constraints = constraints or ConstraintSet()
        self.cost_model = cost_model or CostModel(robot, self.cfg.cost)
        q = robot.q_home
        self._T_hand0 = np.stack([robot.T_world_frame(q, f) for f in robot.cfg.hand_frames])

    def __repr__(self) -> str:
        return f"B4(robot={self.robot.name!r}, restarts={self.cfg.n_restarts})"

    def plan(self, task: Task, seed: int = 0) -> B4Plan:
        """Track the restarts, filter, rank; deterministic for (task, seed)."""
        wall0 = time.perf_counter()
        cfg, robot = self.cfg, self.robot
        rng = np.random.default_rng(seed)
        dt = cfg.rollout.wbik.dt_s
        hands = hand_references(robot, task, task.control_times_s(dt), robot.q_home)
        t = task.control_times_s(STRATEGY_DT_S)
        q = robot.q_home
        R_home = pin.Quaternion(q[3:7]).toRotationMatrix()
        w_home = q[robot.index.waist_q]
        half = np.array([*cfg.pelvis_m, *cfg.pelvis_rot_rad, cfg.waist_rad, cfg.waist_rad])
        plans, err, com_ok = [], [], []
        for _ in range(cfg.n_restarts):
            offset = random_smooth_offsets(rng, t, half, cfg.n_waypoints)
            ref = Strategy(t, offset, q[:3], R_home, w_home)
            run = track(robot, task, "soft", strategy=ref, cfg=cfg.rollout.wbik, hands=hands)
            plans.append(strategy_of_run(robot, run))
            err.append(float(run.err_pos_m.mean()))
            com_ok.append(
                self.payload_check.ok_trajectory(run.q[:: self.cfg.payload_check_every])
                if self.payload_check.loaded
                else True
            )
        feasible = (
            self.constraints.filter(plans) if len(self.constraints) else np.ones(len(plans), bool)
        ) & np.asarray(com_ok)
        z = np.stack([p.z_dev for p in plans])
        T0 = self._T_hand0
        targets = task.targets_world(T0[0], T0[1], t)
        p_target = np.stack([targets[0][:, :3, 3], targets[1][:, :3, 3]], axis=1)
        terms = self.cost_model.terms(z, STRATEGY_DT_S, p_target)
        c = self.cost_model.cfg
        ee = np.asarray(err)
        costs = terms.total - c.w_ee * terms.ee + c.w_ee * ee
        costs = np.where(feasible, costs, np.inf)
        i = int(np.argmin(costs)) if feasible.any() else None
        return B4Plan(
            chosen=None if i is None else plans[i],
            index=i,
            strategies=tuple(plans),
            costs=costs,
            feasible=feasible,
            ee_err_m=ee,
            wall_s=time.perf_counter() - wall0,
        )

    def run(
        self, task: Task, seed: int = 0, changes: tuple[ModelChange, ...] = ()
    ) -> tuple[RolloutRecord, B4Plan]:
        """Plan at t = 0, then execute the chosen plan in full dynamics (soft mode)."""
        plan = self.plan(task, seed)
        sim = Simulation(
            self.robot, "soft", executor="torque", cfg=self.cfg.rollout, changes=changes
        )
        sim.reset(task)
        ref = (
            HoldReference(sim.ik.body_state(self.robot.q_home))
            if plan.chosen is None
            else PlanReference(plan.chosen, sim.dt_s, t_end_s=task.duration_s + sim.dt_s)
        )
        while not sim.done:
            sim.step(ref)
        return sim.record(baseline="b4", b4=plan.to_dict()), plan


__all__ = ["B4", "B4Cfg", "B4Plan", "random_smooth_offsets"]
