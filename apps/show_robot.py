"""Show a robot in viser

Loads the R1 or the G1 at its home posture and shows its body meshes in a viser scene, with
the two hand frames and a ground grid. One GUI slider per arm joint (within the joint's
limits) moves that joint: the callback writes the angle into qpos, runs ``mj_kinematics`` and
sends the new body poses, never the geometry. A button returns to home.

Features:
- ``ViserRobot``: one mesh node per body, pose-only updates in one atomic message group.
- ``server.gui.add_slider`` with ``.on_update`` callbacks, a reset button.
- an explicit host (viser itself listens on 0.0.0.0 by default).

Run: ``.venv/bin/python apps/show_robot.py --robot g1 --port 8080``, then open the printed URL.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Literal, NamedTuple

import mujoco
import tyro
import viser

from ambit_lab.model import Robot, load_robot
from ambit_lab.viz import ViserRobot
from ambit_lab.viz.viser_robot import serve_until_interrupted

ARM_GROUPS = ("left_arm", "right_arm")


class App(NamedTuple):
    """What :func:`setup` built: the scene robot, the arm sliders by joint name, the Home button."""

    robot: ViserRobot
    sliders: dict[str, viser.GuiSliderHandle[float]]
    home: viser.GuiButtonHandle


def _on_slider(
    set_joint: Callable[[str, float], None], name: str
) -> Callable[[viser.GuiEvent[viser.GuiSliderHandle[float]]], None]:
    """The slider callback of one joint (a closure per joint, bound to its name)."""

    def callback(event: viser.GuiEvent[viser.GuiSliderHandle[float]]) -> None:
        set_joint(name, float(event.target.value))

    return callback


def setup(server: viser.ViserServer, rob: Robot) -> App:
    """Populate ``server``: ground grid, robot at home, one slider per arm joint, a Home button.

    Assigning ``slider.value`` moves the joint as dragging it does; ``home.value = True``
    clicks the button.
    """
    model = rob.mj_model
    data = rob.mj_data()
    lock = threading.Lock()  # GUI callbacks run on viser's thread pool

    server.scene.add_grid("/ground", width=2.0, height=2.0, cell_size=0.1)
    scene_robot = ViserRobot(server, model, data, frames=rob.cfg.hand_frames)

    def set_joint(name: str, angle_rad: float) -> None:
        with lock:
            data.qpos[model.joint(name).qposadr[0]] = angle_rad
            mujoco.mj_kinematics(model, data)
            scene_robot.update(data)

    sliders: dict[str, viser.GuiSliderHandle[float]] = {}
    for group in ARM_GROUPS:
        with server.gui.add_folder(group):
            for name in rob.cfg.group(group):
                joint = model.joint(name)
                lo, hi = (float(x) for x in joint.range)
                slider = server.gui.add_slider(
                    name.removesuffix("_joint"),
                    min=lo,
                    max=hi,
                    step=0.01,
                    initial_value=float(rob.qpos_home[joint.qposadr[0]]),
                )
                slider.on_update(_on_slider(set_joint, name))
                sliders[name] = slider

    reset = server.gui.add_button("Home")

    @reset.on_click
    def _(_: viser.GuiEvent) -> None:
        for name, slider in sliders.items():
            home_rad = float(rob.qpos_home[model.joint(name).qposadr[0]])
            # Assigning fires the slider's on_update, which moves the joint.
            slider.value = home_rad  # type: ignore[misc]  # viser: mypy sees a read-only property

    return App(scene_robot, sliders, reset)


def main(robot: Literal["r1", "g1"] = "r1", host: str = "127.0.0.1", port: int = 8080) -> None:
    """Serve the robot at http://HOST:PORT until interrupted (Ctrl-C)."""
    server = viser.ViserServer(host=host, port=port)
    setup(server, load_robot(robot))
    serve_until_interrupted(server)


if __name__ == "__main__":
    tyro.cli(main)
