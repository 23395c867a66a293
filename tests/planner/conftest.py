"""Fixtures of the planner tests: a short hand-written reach, its hand references, and two body
plans made by the diff-IK itself (so that both pass verification): the reactive B1 motion,
which moves the pelvis forward, and B1 kept behind a keep-out box by QP bounds."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from ambit_lab.control import HandReferences, Strategy, hand_references
from ambit_lab.control.simulation import Simulation
from ambit_lab.model import Robot
from ambit_lab.planner import ConstraintSet, PelvisKeepOutBox
from ambit_lab.planner.baselines.b1 import b1_simulation
from ambit_lab.tasks import Task
from ambit_lab.tasks.trajectory import HandTrajectory, Waypoint

CKPT = Path(__file__).resolve().parents[2] / "data" / "models" / "r1_cvae_demo.pt"


def reach_task(dx_m: float = 0.06, dz_m: float = -0.02, task_id: str = "reach") -> Task:
    """Both hands reach forward by dx (and dz) in 1.5 s and hold for 1.5 s (T = 3 s)."""

    def hand() -> HandTrajectory:
        return HandTrajectory.from_waypoints(
            [Waypoint(t_s=0.0), Waypoint(t_s=1.5, p_rel_m=(dx_m, 0.0, dz_m), hold_s=1.5)]
        )

    return Task(family="forward_reach", duration_s=3.0, left=hand(), right=hand(), task_id=task_id)


def box_ahead(robot: Robot, gap_m: float = 0.015) -> PelvisKeepOutBox:
    """A keep-out box whose back face is ``gap_m`` in front of the home pelvis."""
    p = robot.q_home[:3]
    return PelvisKeepOutBox(
        center_m=(p[0] + gap_m + 0.15, p[1], p[2]), size_m=(0.3, 0.6, 0.6), yaw_deg=0.0
    )


def body_plan(robot: Robot, sim: Simulation, task: Task) -> Strategy:
    """The body motion of a kinematic run as a strategy."""
    sim.reset(task)
    while not sim.done:
        sim.step()
    rec = sim.record()
    q = robot.q_home
    return Strategy.from_body_trajectory(
        rec.t_s,
        rec.T_world_pelvis,
        rec.q[:, robot.index.waist_q],
        p_world_pelvis_home_m=q[:3],
        R_world_pelvis_home=pin.Quaternion(q[3:7]).toRotationMatrix(),
        waist_home_rad=q[robot.index.waist_q],
    )


@pytest.fixture(scope="session")
def task() -> Task:
    return reach_task()


@pytest.fixture(scope="session")
def hands(r1: Robot, task: Task) -> HandReferences:
    return hand_references(r1, task, task.control_times_s(0.01), r1.q_home)


@pytest.fixture(scope="session")
def plan_forward(r1: Robot, task: Task) -> Strategy:
    """The reactive B1 body motion: the pelvis moves forward by a few cm."""
    return body_plan(r1, b1_simulation(r1, executor="kinematic"), task)


@pytest.fixture(scope="session")
def plan_behind(r1: Robot, task: Task) -> Strategy:
    """B1 kept behind :func:`box_ahead` by QP bounds."""
    cs = ConstraintSet((box_ahead(r1),))
    return body_plan(r1, b1_simulation(r1, cs, executor="kinematic"), task)


@pytest.fixture(scope="session")
def plan_lower(plan_forward: Strategy) -> Strategy:
    """The forward plan, lowered by up to 1.5 cm more from t = 0 (smoothly, over 1 s)."""
    t = plan_forward.t_s
    z = plan_forward.z_dev.copy()
    u = np.clip(t / 1.0, 0.0, 1.0)
    z[:, 2] -= 0.015 * u * u * (3.0 - 2.0 * u)
    s = plan_forward
    return Strategy(t, z, s.p_world_pelvis_home_m, s.R_world_pelvis_home, s.waist_home_rad)


def _train(r1: Robot, kind: str, out: Path, preview: bool = True) -> Path:
    """A checkpoint of ``kind`` trained for 3 epochs on the shipped demo data (seconds)."""
    from ambit_lab.codec import ConditionCfg, HomeFrame
    from ambit_lab.learn import (
        DatasetCfg,
        TrainCfg,
        build_dataset,
        save_checkpoint,
        train_on_dataset,
    )

    data = Path(__file__).resolve().parents[2] / "data" / "r1_demo"
    cfg = DatasetCfg(condition=ConditionCfg(preview=preview))
    ds = build_dataset(data, HomeFrame.from_robot(r1), cfg)
    ckpt, _ = train_on_dataset(ds, kind, cfg=TrainCfg(max_epochs=3))
    return save_checkpoint(ckpt, out)


@pytest.fixture(scope="session")
def regressor_ckpt(r1: Robot, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A B2 regressor (3 epochs on the demo data)."""
    return _train(r1, "regressor", tmp_path_factory.mktemp("b2") / "reg.pt")


@pytest.fixture(scope="session")
def flow_no_preview_ckpt(r1: Robot, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A coupling flow without preview (3 epochs on the demo data)."""
    return _train(r1, "flow", tmp_path_factory.mktemp("flow") / "flow.pt", preview=False)
