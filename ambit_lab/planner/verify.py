"""Verification of a body plan (paper Sec. IV-C): an arms-only kinematic pass over the next
second of the plan from the current measured state.

A plan that would replace the executed reference enters through the same blend as in
execution: the pass follows ``BlendReference(hold of the measured body, plan, t0, blend_s)``,
so a sample that does not start exactly at the measured body state (a decoded plan rarely
does) is judged on the motion the runtime would command, not on a jump at t0. The incumbent's
segment, already being executed, is verified without a blend.

The kinematic :class:`~ambit_lab.control.Simulation` in ``arms_only`` mode prescribes the body
to the plan (a :class:`~ambit_lab.control.PlanReference`) and lets the arms' QP track the hands
over [t0, t0 + horizon]; the plan passes when both hands stay within ``pos_tol_m`` (2 cm) at
every step. The pass stops at the first failing step (a failing plan costs less than a passing
one). With a wrist payload the pass adds a quasi-static CoM check: the CoM of the robot plus
the payload masses at the hand frames must stay inside the support polygon shrunk by
``payload_com_margin_m`` at every step.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from ambit_lab.control.body_reference import (
    BlendReference,
    BodyReference,
    HoldReference,
    PlanReference,
)
from ambit_lab.control.config import WbikCfg
from ambit_lab.control.hands import HandReferences
from ambit_lab.control.simulation import RolloutCfg, Simulation
from ambit_lab.control.strategy import Strategy
from ambit_lab.model import Robot
from ambit_lab.model.support import shrink
from ambit_lab.tasks import Task


@dataclass(frozen=True, kw_only=True)
class VerifyCfg:
    """The verification pass."""

    horizon_s: float = 1.0  # length of the pass [s]
    pos_tol_m: float = 0.02  # both hands within this at every step [m]
    payload_com_margin_m: float = 0.01  # payload check: CoM this far inside the polygon [m]
    blend_s: float = 0.3  # entry blend of a new plan (the runtime's switch blend) [s]
    wbik: WbikCfg = field(default_factory=WbikCfg)


class Verdict(NamedTuple):
    """Outcome of one pass.

    Attributes:
        passed: both hands within tolerance (and the payload CoM check) at every step.
        worst_pos_err_m: largest hand position error over the steps run [m].
        fail_t_s: task time of the first failing step [s] (None when it passed).
        reason: ``""``, ``"hands"`` or ``"payload_com"``.
        steps: control steps run.
        wall_s: wall time of the pass [s].
    """

    passed: bool
    worst_pos_err_m: float
    fail_t_s: float | None
    reason: str
    steps: int
    wall_s: float


class Verifier:
    """Arms-only passes of one robot (owns its kinematic simulation)."""

    def __init__(
        self, robot: Robot, cfg: VerifyCfg | None = None, payload_kg: tuple[float, float] = (0, 0)
    ) -> None:
        self.robot = robot
        self.cfg = cfg or VerifyCfg()
        self.sim = Simulation(
            robot, "arms_only", executor="kinematic", cfg=RolloutCfg(wbik=self.cfg.wbik)
        )
        self.payload_kg = np.asarray(payload_kg, dtype=float)  # (2,) left, right [kg]
        self.payload_check = PayloadComCheck(robot, payload_kg, self.cfg.payload_com_margin_m)

    def __repr__(self) -> str:
        return f"Verifier(robot={self.robot.name!r}, horizon_s={self.cfg.horizon_s})"

    def verify(
        self,
        strategy: Strategy,
        task: Task,
        hands: HandReferences,
        t0_s: float,
        q0: np.ndarray,
        *,
        blend: bool = True,
    ) -> Verdict:
        """Run the pass of ``strategy`` from the measured configuration ``q0`` at ``t0_s``.

        Args:
            strategy: the plan (its remaining segment from t0, or any plan covering t0).
            task: the task; ``hands``: its hand references on the whole task's control grid.
            t0_s: the replan time [s] (a step of the control grid).
            q0: measured configuration (nq,) at t0.
            blend: enter the plan through the switch blend from the measured body (a new
                plan); False for the incumbent.
        """
        wall0 = time.perf_counter()
        cfg, sim = self.cfg, self.sim
        t_stop = min(t0_s + cfg.horizon_s, task.duration_s)
        ref: BodyReference = PlanReference(
            strategy, sim.dt_s, t_end_s=t_stop + sim.dt_s, t_start_s=t0_s
        )
        if blend:
            ref = BlendReference(HoldReference(sim.ik.body_state(q0)), ref, t0_s, cfg.blend_s)
        m = sim.reset(task, hands=hands, q0=q0, t_start_s=t0_s, t_stop_s=t_stop)
        worst, steps = float(m.err_pos_m.max()), 0
        loaded = bool(self.payload_kg.any())
        while True:
            reason = ""
            if m.err_pos_m.max() > cfg.pos_tol_m:
                reason = "hands"
            elif loaded and not self._payload_com_ok(m.p_world_com_m):
                reason = "payload_com"
            if reason:
                return Verdict(False, worst, m.t_s, reason, steps, time.perf_counter() - wall0)
            if sim.done:
                return Verdict(True, worst, None, "", steps, time.perf_counter() - wall0)
            m = sim.step(ref)
            steps += 1
            worst = max(worst, float(m.err_pos_m.max()))

    def _payload_com_ok(self, p_world_com_m: np.ndarray) -> bool:
        data = self.sim.pin_data  # frame placements are fresh after the step's measurement
        return self.payload_check.ok(p_world_com_m, data)


class PayloadComCheck:
    """The quasi-static CoM check with wrist payloads (the planner's verification and B4): the
    CoM of the robot plus point masses at the hand frames, inside the home support polygon
    shrunk by ``margin_m``."""

    def __init__(self, robot: Robot, payload_kg: tuple[float, float], margin_m: float) -> None:
        self.robot = robot
        self.payload_kg = np.asarray(payload_kg, dtype=float)  # (2,) left, right [kg]
        self._hand_ids = [robot.frame_id(h) for h in robot.cfg.hand_frames]
        self._A, self._b = shrink(robot.support_polygon(robot.q_home), margin_m)
        self._mass_kg = robot.mass_kg

    @property
    def loaded(self) -> bool:
        return bool(self.payload_kg.any())

    def ok(self, p_world_com_m: np.ndarray, data: pin.Data) -> bool:
        """For the robot's CoM [m] and a Data whose frame placements are current."""
        p = self._mass_kg * np.asarray(p_world_com_m)[:2]
        for m_kg, fid in zip(self.payload_kg, self._hand_ids, strict=True):
            p = p + m_kg * data.oMf[fid].translation[:2]
        com = p / (self._mass_kg + float(self.payload_kg.sum()))
        return bool(np.all(self._A @ com <= self._b))

    def ok_trajectory(self, q: np.ndarray) -> bool:
        """At every configuration (N, nq) of a trajectory."""
        model, data = self.robot.pin_model, self.robot.pin_data
        for qk in q:
            com = pin.centerOfMass(model, data, qk)
            pin.updateFramePlacements(model, data)
            if not self.ok(com, data):
                return False
        return True


__all__ = ["PayloadComCheck", "Verdict", "Verifier", "VerifyCfg"]
