"""The receding-horizon runtime (paper Sec. IV-D): replan, commit, blend, fall back, execute.

The runtime drives one full-dynamics :class:`~ambit_lab.control.Simulation` (soft or hard
execution, torque QP) step by step. Every ``replan_s`` (0.5 s; None: a single plan at t = 0) while
at least ``min_remaining_s`` of the task is left, the :class:`~ambit_lab.planner.selector.
Selector` plans from the state measured at that step, the incumbent's remaining segment among
its candidates. The plan takes effect ``latency`` later (:mod:`ambit_lab.planner.latency`;
zero by default), the robot meanwhile executing the previous reference; a replan that would
start while a plan is still pending waits for it to land. On taking effect:

- a switch (a new plan) blends from the current reference into it over ``blend_s`` (0.3 s,
  :class:`~ambit_lab.control.BlendReference`);
- keeping the incumbent changes nothing;
- a fallback (nothing passed verification) holds the home reference
  (:class:`~ambit_lab.control.HoldReference` of home) until the next replan, through the
  reactive tracker: with ``fallback_tracker="b1"`` (default) the diff-IK switches to b1 mode
  (home posture reference, no strategy term), so an unsolvable task degrades to B1's
  behaviour as the paper describes; with ``"hold"`` the soft / hard executor follows the home
  hold (blended in), which adds the strategy term's pull toward home to B1's QP. Leaving a b1
  fallback, the blend into the new plan starts from the tracker's current body state.
  With ``fallback=False`` the runtime instead keeps the incumbent (if it survived the filter)
  or takes the cheapest survivor unverified; home only if nothing survives the filter.

Selection alone enforces the test-time constraints on the *plans*; the soft executor may still
push the executed body across them when the hand tasks demand it (measured: 1.7 cm into a
keep-out box on a forward reach). ``bounds_in_tracker`` also writes the current constraints'
QP bounds into the tracker (:mod:`ambit_lab.planner.bounds`, as for B1), a variant the paper
does not have. Before the first plan lands the reference is home. The run is deterministic for
a seed (the sampler's seed at replan i is ``1000 * seed + i``), except with measured latency.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import pinocchio as pin

from ambit_lab.codec import HomeFrame
from ambit_lab.control.body_reference import (
    BlendReference,
    BodyReference,
    HoldReference,
    PlanReference,
)
from ambit_lab.control.hands import hand_references
from ambit_lab.control.model_changes import ModelChange
from ambit_lab.control.record import RolloutRecord
from ambit_lab.control.simulation import RolloutCfg, Simulation, StepHook
from ambit_lab.control.strategy import Strategy
from ambit_lab.model import Robot
from ambit_lab.planner.bounds import live_bound_rows
from ambit_lab.planner.constraints import ConstraintSet
from ambit_lab.planner.exceptions import PlannerError
from ambit_lab.planner.latency import LatencyCfg, effect_step
from ambit_lab.planner.selector import Selection, Selector
from ambit_lab.tasks import Task

Execution = Literal["soft", "hard"]
EXECUTIONS: tuple[str, ...] = ("soft", "hard")


@dataclass(frozen=True, kw_only=True)
class RuntimeCfg:
    """The runtime (paper defaults)."""

    execution: Execution = "soft"
    replan_s: float | None = 0.5  # None: a single plan at t = 0
    fallback: bool = True
    fallback_tracker: Literal["b1", "hold"] = "b1"
    bounds_in_tracker: bool = False  # the constraints' QP bounds in the tracker too
    blend_s: float = 0.3
    min_remaining_s: float = 1.0  # no replan with less of the task left [s]
    latency: LatencyCfg = field(default_factory=LatencyCfg)
    seed: int = 0
    rollout: RolloutCfg = field(default_factory=RolloutCfg)

    def __post_init__(self) -> None:
        if self.execution not in EXECUTIONS:
            raise PlannerError(f"execution: {self.execution!r} is not one of soft, hard")
        if self.fallback_tracker not in ("b1", "hold"):
            raise PlannerError(f"fallback_tracker: {self.fallback_tracker!r} is not b1 or hold")
        if self.replan_s is not None and not self.replan_s > 0.0:
            raise PlannerError(f"replan_s: must be > 0 (or None); got {self.replan_s}")


@dataclass(frozen=True, kw_only=True, eq=False)
class ReplanEvent:
    """One replan: the selection, when it was computed and when it took effect.

    Attributes:
        index: replan number; t_s: time of the state it was computed from [s].
        t_effect_s: when it took effect [s] (None: the run ended first).
        latency_ms: measured wall time of the plan [ms]; delay_s: simulated delay [s].
        had_incumbent: a plan was being executed when it was computed.
        selection: the selector's outcome (counts, timings, verdicts).
        forced: with ``fallback=False``, the plan was committed without passing.
    """

    index: int
    t_s: float
    t_effect_s: float | None
    latency_ms: float
    delay_s: float
    had_incumbent: bool
    selection: Selection
    forced: bool = False

    @property
    def switched(self) -> bool:
        """A challenger replaced the incumbent (the first plan from home is not a switch)."""
        return self.selection.switched and self.had_incumbent and not self.selection.fallback

    def to_dict(self) -> dict[str, Any]:
        return {
            "index": self.index,
            "t_s": self.t_s,
            "t_effect_s": self.t_effect_s,
            "latency_ms": self.latency_ms,
            "delay_s": self.delay_s,
            "switched": self.switched,
            "forced": self.forced,
            **{k: v for k, v in self.selection.to_dict().items() if k != "switched"},
        }


@dataclass(frozen=True, kw_only=True, eq=False)
class RuntimeResult:
    """A closed-loop run: the rollout record and the replan events."""

    record: RolloutRecord
    events: tuple[ReplanEvent, ...]
    body_reference_dev: np.ndarray  # (N, 8) the body reference given at each step, from home

    @property
    def switches(self) -> int:
        return sum(e.switched for e in self.events if e.t_effect_s is not None)

    @property
    def fallbacks(self) -> int:
        return sum(e.selection.fallback for e in self.events if e.t_effect_s is not None)

    def latencies_ms(self) -> np.ndarray:
        return np.array([e.latency_ms for e in self.events])

    def summary(self) -> dict[str, Any]:
        """Counts and latency figures (JSON-ready)."""
        lat = self.latencies_ms()
        return {
            "plans": len(self.events),
            "switches": self.switches,
            "fallbacks": self.fallbacks,
            "plan_latency_ms_median": float(np.median(lat)) if len(lat) else None,
            "plan_latency_ms_p95": float(np.percentile(lat, 95)) if len(lat) else None,
            "replans": [e.to_dict() for e in self.events],
        }


def executed_constraints(
    record: RolloutRecord, robot: Robot, constraints: ConstraintSet
) -> dict[str, Any]:
    """Whether the executed trajectory (every control step) satisfied the constraints, and the
    worst summed violation ([m] / [rad])."""
    if not len(constraints):
        return {"satisfied": True, "violation": 0.0}
    viol = trajectory_violation(record.q, robot, constraints)
    return {"satisfied": viol <= 0.0, "violation": viol}


def trajectory_violation(q: np.ndarray, robot: Robot, constraints: ConstraintSet) -> float:
    """The constraints' summed worst violation ([m] / [rad]) over configurations (N, nq)."""
    R = np.stack([pin.Quaternion(x[3:7]).toRotationMatrix() for x in q])[None]
    return float(
        constraints.violation_samples(q[None, :, :3], R, q[None, :, robot.index.waist_q])[0]
    )


def _q_of(state: Any, waist_q: np.ndarray, q_home: np.ndarray) -> np.ndarray:
    """A configuration (nq,) holding a body state's pelvis pose and waist (rest: home)."""
    q = q_home.copy()
    q[:3] = state.T_world_pelvis[:3, 3]
    q[3:7] = pin.Quaternion(state.T_world_pelvis[:3, :3]).coeffs()
    q[waist_q] = state.waist_rad
    return q


class Runtime:
    """The closed loop of one robot: a selector, a simulation, the commitment rules.

    Args:
        robot: the robot.
        selector: the selector (its constraints are the test-time shift).
        cfg: the runtime configuration.
        changes: changes to the executed model (a wrist payload).
    """

    def __init__(
        self,
        robot: Robot,
        selector: Selector,
        cfg: RuntimeCfg | None = None,
        changes: tuple[ModelChange, ...] = (),
    ) -> None:
        self.robot = robot
        self.selector = selector
        self.cfg = cfg or RuntimeCfg()
        self.changes = changes
        self._home_frame = HomeFrame.from_robot(robot)

    def __repr__(self) -> str:
        c = self.cfg
        return (
            f"Runtime({c.execution}, replan_s={c.replan_s}, fallback={c.fallback}, "
            f"latency={c.latency.label()}, k={self.selector.cfg.k})"
        )

    def _plan(
        self, task: Task, hands: Any, t_s: float, q: np.ndarray, incumbent: Strategy | None, i: int
    ) -> tuple[Selection, bool]:
        sel = self.selector.plan(task, hands, t_s, q, incumbent, seed=1000 * self.cfg.seed + i)
        if not sel.fallback or self.cfg.fallback:
            return sel, False
        # no fallback: keep a surviving incumbent, else the cheapest survivor, unverified
        costs = np.where(sel.feasible, sel.terms.total, np.inf)
        if not np.isfinite(costs).any():
            return sel, False
        inc_alive = incumbent is not None and bool(sel.feasible[-1])
        j = len(costs) - 1 if inc_alive else int(np.argmin(costs))
        source = "incumbent" if inc_alive else "sample"
        cands = self.selector.last_candidates
        assert cands is not None
        chosen = incumbent if inc_alive else cands.strategies[j]
        forced = dataclasses.replace(
            sel, chosen=chosen, index=j, source=source, switched=not inc_alive, fallback=False
        )
        return forced, True

    def run(
        self,
        task: Task,
        shifts: Sequence[tuple[float, ConstraintSet]] = (),
        on_step: StepHook | None = None,
    ) -> RuntimeResult:
        """Execute ``task`` under the receding-horizon planner.

        Args:
            task: the task.
            shifts: constraint sets that replace the selector's constraints from a time on
                (``(t_s, constraints)``, e.g. a keep-out box drawn mid-run); the selector's own
                constraints apply before the first.
            on_step: called after each control step (progress; what it raises, e.g. a
                cancel, stops the run and propagates).
        """
        cfg, robot = self.cfg, self.robot
        rows = (
            live_bound_rows(
                lambda: self.selector.constraints,
                robot.q_home[:3],
                robot.index.waist_q,
                cfg.rollout.wbik,
            )
            if cfg.bounds_in_tracker
            else None
        )
        sim = Simulation(
            robot,
            cfg.execution,
            executor="torque",
            cfg=cfg.rollout,
            changes=self.changes,
            extra_rows=rows,
            on_step=on_step,
        )
        dt = sim.dt_s
        hands = hand_references(robot, task, task.control_times_s(dt), robot.q_home)
        m = sim.reset(task, hands=hands)
        home = HoldReference(sim.ik.body_state(robot.q_home))
        ref: BodyReference = home
        target: BodyReference = home  # what ref becomes once a blend is over
        blend_end_s = -math.inf
        incumbent: Strategy | None = None
        events: list[ReplanEvent] = []
        pending: tuple[int, int] | None = None  # (effect step, event index)
        next_replan: int | None = 0
        period = None if cfg.replan_s is None else max(1, round(cfg.replan_s / dt))
        T = task.duration_s
        shifts = sorted(shifts, key=lambda s: s[0])
        constraints0 = self.selector.constraints
        ref_log = np.zeros((len(sim.t), 8))
        try:
            while not sim.done:
                k, t = sim.k, float(sim.t[sim.k])
                while shifts and shifts[0][0] <= t + 1e-9:
                    self.selector.constraints = shifts.pop(0)[1]
                if (
                    pending is None
                    and next_replan is not None
                    and k >= next_replan
                    and T - t >= cfg.min_remaining_s - 1e-9
                ):
                    sel, forced = self._plan(task, hands, t, m.q, incumbent, len(events))
                    latency_ms = sel.timings_ms["total"]
                    delay = cfg.latency.delay_s(1e-3 * latency_ms)
                    k_eff = effect_step(k, delay, dt)
                    events.append(
                        ReplanEvent(
                            index=len(events),
                            t_s=t,
                            t_effect_s=None,
                            latency_ms=latency_ms,
                            delay_s=delay,
                            had_incumbent=incumbent is not None,
                            selection=sel,
                            forced=forced,
                        )
                    )
                    pending = (k_eff, len(events) - 1)
                    next_replan = None if period is None else max(k + period, k_eff)
                if pending is not None and k >= pending[0]:
                    ev = events[pending[1]]
                    events[pending[1]] = dataclasses.replace(ev, t_effect_s=t)
                    sel = ev.selection
                    pending = None
                    new: BodyReference | None = None
                    if sel.fallback:
                        new, incumbent = home, None
                        if cfg.fallback_tracker == "b1":
                            sim.set_mode("b1")
                            ref = target = home
                            new = None
                    elif sel.chosen is not incumbent:
                        incumbent = sel.chosen
                        assert incumbent is not None
                        new = PlanReference(incumbent, dt, t_end_s=T + dt, t_start_s=t)
                        if sim.mode == "b1":  # leaving the reactive fallback
                            sim.set_mode(cfg.execution)
                            ref = HoldReference(sim.ik.body_state(sim.q_ref))
                    if new is not None and new is not target:
                        ref = BlendReference(ref, new, t, cfg.blend_s)
                        target, blend_end_s = new, t + cfg.blend_s
                if t >= blend_end_s and ref is not target:
                    ref = target
                state = ref.at(t)
                ref_log[k] = self._home_frame.body_deviation(
                    _q_of(state, sim.ik.waist_q, robot.q_home)
                )
                m = sim.step(ref)
        finally:
            self.selector.constraints = constraints0
        record = sim.record(planner=repr(self))
        return RuntimeResult(
            record=record, events=tuple(events), body_reference_dev=ref_log[: len(record)]
        )


__all__ = [
    "EXECUTIONS",
    "Execution",
    "ReplanEvent",
    "Runtime",
    "RuntimeCfg",
    "RuntimeResult",
    "executed_constraints",
    "trajectory_violation",
]
