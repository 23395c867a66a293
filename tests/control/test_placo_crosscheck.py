"""placo as an independent cross-check of the kinematic layer: its own model (from the URDF) and
its own IK agree with our frozen-body t_sat, and with the body free it tracks past t_sat."""

from __future__ import annotations

import numpy as np
import pytest

from ambit_lab.control.placo_crosscheck import _placo_robot, placo_run
from ambit_lab.control.track import frozen_body_t_sat_s
from ambit_lab.model import Robot
from ambit_lab.tasks import Task, TaskSuiteCfg, make_shard


@pytest.fixture(scope="module")
def tasks() -> list[Task]:
    return list(make_shard("r1", TaskSuiteCfg(), seed=0, count=6).tasks())


def test_placo_model_has_our_hand_links(robot: Robot) -> None:
    """placo's URDF model at our home posture puts the wrist links where our MJCF-derived model
    does (to a micrometre or so: the two upstream files agree)."""
    wrapper = _placo_robot(robot)
    for h in robot.cfg.hands:
        ours = robot.T_world_frame(robot.q_home, h.parent)
        np.testing.assert_allclose(wrapper.get_T_world_frame(h.parent), ours, atol=1e-5)


@pytest.mark.slow
def test_placo_frozen_body_t_sat_agrees(r1: Robot, tasks: list[Task]) -> None:
    """With pelvis, waist and legs masked, placo's IK leaves the strict tolerance at our t_sat:
    within 0.02 s on all but at most one task, within 0.1 s on every task."""
    gaps = []
    for task in tasks:
        ours, _ = frozen_body_t_sat_s(r1, task)
        theirs = placo_run(r1, task, "frozen").first_exceed_s()
        assert np.isfinite(ours) and np.isfinite(theirs), task.task_id
        gaps.append(abs(ours - theirs))
    assert max(gaps) <= 0.1, gaps
    assert sum(g > 0.02 for g in gaps) <= 1, gaps


@pytest.mark.slow
def test_placo_free_body_tracks_past_t_sat(r1: Robot, tasks: list[Task]) -> None:
    """With the base and waist free (feet hard, CoM in the shrunk polygon), placo keeps the hands
    within the strict tolerance well past t_sat on most tasks: the frozen body, not the arm, is
    what fails at t_sat."""
    later = 0
    for task in tasks[:4]:
        t_sat, _ = frozen_body_t_sat_s(r1, task)
        free = placo_run(r1, task, "free").first_exceed_s()
        later += free > t_sat + 0.5
    assert later >= 3
