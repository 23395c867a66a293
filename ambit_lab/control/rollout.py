"""Full-dynamics rollouts: one task executed under one body plan, a loop over
:class:`~ambit_lab.control.simulation.Simulation` (see there for the executors and the fall
detector)."""

from __future__ import annotations

import math

from ambit_lab.control.body_reference import BodyReference, PlanReference
from ambit_lab.control.config import Mode
from ambit_lab.control.hands import HandReferences
from ambit_lab.control.model_changes import ModelChange
from ambit_lab.control.record import RolloutRecord
from ambit_lab.control.simulation import (
    EXECUTORS,
    Executor,
    PdGains,
    Push,
    RolloutCfg,
    Simulation,
    StepHook,
    bare_physics_s,
)
from ambit_lab.control.strategy import Strategy
from ambit_lab.control.tolerance import Tolerance
from ambit_lab.model import Robot
from ambit_lab.tasks import Task


def plan_reference(strategy: Strategy | None, task: Task, dt_s: float) -> PlanReference | None:
    """The body reference of a strategy on the task's control grid (None stays None)."""
    if strategy is None:
        return None
    return PlanReference(strategy, dt_s, t_end_s=task.duration_s + dt_s)


def rollout(
    robot: Robot,
    task: Task,
    mode: Mode = "b1",
    *,
    strategy: Strategy | None = None,
    body: BodyReference | None = None,
    executor: Executor = "torque",
    changes: tuple[ModelChange, ...] = (),
    cfg: RolloutCfg | None = None,
    push: Push | None = None,
    measure_bare_physics: bool = True,
    stop_on_failure: Tolerance | None = None,
    hands: HandReferences | None = None,
    on_step: StepHook | None = None,
) -> RolloutRecord:
    """Execute a task in full dynamics under one body reference.

    Args:
        robot: the robot (its pinocchio model is the controller's model).
        task: the bimanual task.
        mode: diff-IK mode (``b1``, ``soft``, ``hard``, ``arms_only``).
        strategy: the body plan for soft / hard / arms_only (or give ``body``).
        body: any body reference instead of a strategy.
        executor: ``torque`` (torque QP) or ``pd`` (joint PD).
        changes: changes to the executed model only (e.g. a wrist payload).
        cfg: rollout configuration.
        push: an external force on the pelvis (tests of the fall detector).
        measure_bare_physics: also time bare ``mj_step`` for the same steps (replayed torques).
        stop_on_failure: stop at the first step where the rollout can no longer be valid at
            this tolerance (see :meth:`Simulation.reset`).
        hands: precomputed hand references on the task's control grid from the home pose.
        on_step: called after each control step (progress, cancel: what it raises stops the
            run and propagates).

    Returns:
        The rollout record (stops early ``stop_after_fall_s`` after a fall).
    """
    if executor not in EXECUTORS or executor == "kinematic":
        raise ValueError(f"unknown executor {executor!r}; executors: torque, pd")
    if strategy is not None and body is not None:
        raise ValueError("rollout: give a strategy or a body reference, not both")
    sim = Simulation(
        robot, mode, executor=executor, cfg=cfg, changes=changes, push=push, on_step=on_step
    )
    ref = body or plan_reference(strategy, task, sim.dt_s)
    if mode in ("soft", "hard") and ref is None:
        raise ValueError(f"mode {mode!r} needs a strategy")
    sim.reset(task, hands=hands, stop_on_failure=stop_on_failure)
    while not sim.done:
        sim.step(ref)
    rec = sim.record(strategy=strategy.to_dict() if strategy is not None else None)
    assert sim.model is not None
    # after the record: its wall time must not include this replay
    rec.meta["bare_physics_s"] = (
        bare_physics_s(sim.model, sim.ctrl_log, sim.cfg.substeps)
        if measure_bare_physics
        else math.nan
    )
    return rec


__all__ = ["EXECUTORS", "Executor", "PdGains", "Push", "RolloutCfg", "plan_reference", "rollout"]
