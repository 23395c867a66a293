"""The show_robot app: its sliders move the arm joints in the scene and Home resets them."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType

import numpy as np
import viser

from ambit_lab.model import Robot

APP = Path(__file__).resolve().parents[2] / "apps" / "show_robot.py"


def _load_app() -> ModuleType:
    spec = importlib.util.spec_from_file_location("show_robot", APP)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_sliders_move_the_arm_and_home_resets(r1: Robot) -> None:
    """One slider per arm joint, starting at home; setting the left elbow slider moves the left
    hand frame node; the Home button brings it back."""
    app = _load_app()
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        scene_robot, sliders, home = app.setup(server, r1)
        assert list(sliders) == [*r1.cfg.group("left_arm"), *r1.cfg.group("right_arm")]
        elbow = "left_elbow_joint"
        assert sliders[elbow].value == r1.qpos_home[r1.mj_model.joint(elbow).qposadr[0]]
        hand_home = scene_robot.frame_nodes[0].position.copy()
        sliders[elbow].value = sliders[elbow].value + 0.6  # fires on_update, as a drag does
        assert np.linalg.norm(scene_robot.frame_nodes[0].position - hand_home) > 0.05
        home.value = True  # a click
        np.testing.assert_allclose(scene_robot.frame_nodes[0].position, hand_home, atol=1e-9)
    finally:
        server.stop()
