"""ViserRobot on a real viser server: nodes per body, pose-only updates, clean shutdown."""

from __future__ import annotations

import socket

import mujoco
import numpy as np
import viser

from ambit_lab.model import Robot
from ambit_lab.viz import ViserRobot, body_meshes


def _port_is_free(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        try:
            sock.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def test_server_stops_and_frees_its_port() -> None:
    """A real ViserServer on 127.0.0.1 holds its port while running and frees it on stop()."""
    srv = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    port = srv.get_port()
    assert port > 0 and srv.get_host() == "127.0.0.1"
    assert not _port_is_free(port)
    srv.stop()
    assert _port_is_free(port)


def test_nodes_one_per_body_at_the_body_poses(server: viser.ViserServer, r1: Robot) -> None:
    """ViserRobot adds one mesh node per body with visual geoms, named under the prefix, at the
    poses of the given data, and one frame node per requested site."""
    data = r1.mj_data()
    robot = ViserRobot(server, r1.mj_model, data, prefix="/r1", frames=r1.cfg.hand_frames)
    meshes = body_meshes(r1.mj_model)
    assert [n.name for n in robot.body_nodes] == [f"/r1/bodies/{m.name}" for m in meshes.values()]
    assert [n.name for n in robot.frame_nodes] == [f"/r1/frames/{s}" for s in r1.cfg.hand_frames]
    for node, body_id in zip(robot.body_nodes, meshes, strict=True):
        np.testing.assert_allclose(node.position, data.xpos[body_id])
        np.testing.assert_allclose(node.wxyz, data.xquat[body_id])
    np.testing.assert_allclose(robot.frame_nodes[0].position, data.site(r1.cfg.hand_frames[0]).xpos)


def test_update_moves_nodes_to_new_poses(server: viser.ViserServer, r1: Robot) -> None:
    """After an arm joint moves and mj_kinematics runs, update() puts every node (bodies and
    hand frames) at the new poses; the moved hand's frame changes, the pelvis does not."""
    model = r1.mj_model
    data = r1.mj_data()
    robot = ViserRobot(server, model, data, frames=r1.cfg.hand_frames)
    hand_before = robot.frame_nodes[0].position.copy()
    data.qpos[model.joint("left_shoulder_pitch_joint").qposadr[0]] += 0.5
    mujoco.mj_kinematics(model, data)
    robot.update(data)
    for node, body_id in zip(robot.body_nodes, robot.body_ids, strict=True):
        np.testing.assert_allclose(node.position, data.xpos[body_id])
        np.testing.assert_allclose(node.wxyz, data.xquat[body_id])
    hand = data.site(r1.cfg.hand_frames[0])
    np.testing.assert_allclose(robot.frame_nodes[0].position, hand.xpos)
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, hand.xmat)
    np.testing.assert_allclose(robot.frame_nodes[0].wxyz, quat)
    assert np.linalg.norm(robot.frame_nodes[0].position - hand_before) > 0.05
    np.testing.assert_allclose(robot.body_nodes[0].position, r1.mj_data().xpos[1])


def test_remove_clears_the_nodes(server: viser.ViserServer, g1: Robot) -> None:
    """ViserRobot works for the G1 too, and remove() drops every node it added."""
    robot = ViserRobot(server, g1.mj_model, g1.mj_data(), frames=g1.cfg.hand_frames)
    assert len(robot.body_nodes) == len(body_meshes(g1.mj_model))
    robot.set_visible(False)
    assert not any(n.visible for n in robot.body_nodes)
    robot.remove()
    assert robot.body_nodes == [] and robot.frame_nodes == []
