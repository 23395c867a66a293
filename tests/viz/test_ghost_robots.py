"""Ghost robots: hiding keeps the meshes in the scene, so showing them again sends poses only."""

from __future__ import annotations

import mujoco
import numpy as np
import viser

from ambit_lab.model import load_robot
from ambit_lab.viz.task_draw import GhostRobots


def test_a_hidden_ghost_comes_back_without_new_meshes(server: viser.ViserServer) -> None:
    model = load_robot("r1").mj_model
    d = mujoco.MjData(model)
    mujoco.mj_kinematics(model, d)
    ghost = GhostRobots(server, model, prefix="/b1")
    ghost.set_poses([d])
    nodes = list(ghost.nodes)
    assert ghost.shown and nodes
    ghost.hide()
    assert not ghost.shown and not any(n.visible for n in ghost.nodes)
    d.qpos[0] += 0.1  # the pelvis 10 cm forward
    mujoco.mj_kinematics(model, d)
    ghost.set_poses([d])
    assert ghost.shown and all(a is b for a, b in zip(ghost.nodes, nodes, strict=True))
    assert all(n.visible for n in ghost.nodes)
    np.testing.assert_allclose(
        ghost.nodes[0].batched_positions[0], d.xpos[next(iter(ghost.meshes))]
    )
    ghost.clear()
    assert not ghost.shown and not ghost.nodes
