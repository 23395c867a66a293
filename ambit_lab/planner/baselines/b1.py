"""B1, the reactive whole-body QP, with a test-time shift applied as QP bounds where it can be
(paper E3: keep-out box, forbidden lean, waist range; the torso obstacle's height cap too). The
rows are those of :mod:`ambit_lab.planner.bounds`; a keep-out box is kept on the side of the
home pelvis position.
"""

from __future__ import annotations

from ambit_lab.control.model_changes import ModelChange
from ambit_lab.control.record import RolloutRecord
from ambit_lab.control.simulation import Executor, RolloutCfg, Simulation, StepHook
from ambit_lab.model import Robot
from ambit_lab.planner.bounds import bound_rows
from ambit_lab.planner.constraints import ConstraintSet
from ambit_lab.tasks import Task


def b1_simulation(
    robot: Robot,
    constraints: ConstraintSet | None = None,
    *,
    cfg: RolloutCfg | None = None,
    changes: tuple[ModelChange, ...] = (),
    executor: Executor = "torque",
    on_step: StepHook | None = None,
) -> Simulation:
    """A b1 simulation with the constraints' QP bounds (those that have them; the reference
    side of a keep-out box is the home pelvis position); ``on_step`` as for
    :class:`~ambit_lab.control.simulation.Simulation`."""
    cfg = cfg or RolloutCfg()
    bounds = (constraints or ConstraintSet()).qp_bounds(robot.q_home[:3])
    rows = bound_rows(bounds, robot.index.waist_q, cfg.wbik) if bounds else None
    return Simulation(
        robot,
        "b1",
        executor=executor,
        cfg=cfg,
        changes=changes,
        extra_rows=rows,
        on_step=on_step,
    )


def run_b1(
    robot: Robot,
    task: Task,
    constraints: ConstraintSet | None = None,
    *,
    cfg: RolloutCfg | None = None,
    changes: tuple[ModelChange, ...] = (),
    on_step: StepHook | None = None,
) -> RolloutRecord:
    """B1 in full dynamics with the constraints as QP bounds (``on_step``: called after each
    control step; what it raises stops the run)."""
    sim = b1_simulation(robot, constraints, cfg=cfg, changes=changes, on_step=on_step)
    sim.reset(task)
    while not sim.done:
        sim.step()
    n = len((constraints or ConstraintSet()).qp_bounds(robot.q_home[:3]))
    return sim.record(baseline="b1", qp_bounds=n)


__all__ = ["b1_simulation", "run_b1"]
