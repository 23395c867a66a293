"""The 3-D scene of one workbench tab (:class:`TabScene`): floor, support polygon, the robot at
the playback time, the task's hand paths, the oracle fan, the sampled strategies, ghosts and
the constraint shapes.

Every update after construction goes through the tab's :class:`ScenePainter` (sent shortly
after the GUI's answer, latest per kind) and receives plain data computed by the caller, so
the painter thread never reads the tab's state while the GUI thread writes it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import mujoco
import numpy as np
import viser

from ambit_lab.model import Robot
from ambit_lab.planner import Constraint, PelvisKeepOutBox, TorsoObstacle
from ambit_lab.planner.fan import Fan
from ambit_lab.viz.fan import FanView, tube_mesh
from ambit_lab.viz.sample_buffers import SampleBuffers
from ambit_lab.viz.task_draw import GhostRobots, TaskView, support_polygon_segments
from ambit_lab.viz.viser_robot import ViserRobot
from ambit_lab.viz.waist_curves import WaistCurves
from ambit_lab.viz.workbench.config import WorkbenchCfg
from ambit_lab.viz.workbench.worker import ScenePainter

Api = viser.ViserServer | viser.ClientHandle
BOX_RGB = (220, 40, 40)
TORSO_RGB = (200, 60, 200)
#: Sampled curves are thin 4-sided tubes: in software WebGL 16 such tubes cost nothing
#: measurable per frame, while the same curves as one line-segment node (1856 fat-line
#: segments) added about 75 ms to every frame.
SAMPLE_RADIUS_M = 0.0018  # [m]
#: Constraint shapes are drawn in a toon material: the keep-out box, translucent and in front of
#: the pelvis, covers much of the default view, and in viser's default ``standard`` material it
#: added about 130 ms to every software-WebGL frame (toon3: about 15 ms).
SHAPE_MATERIAL: Literal["standard", "toon3", "toon5"] = "toon3"


#: The default view: from the front right, a little above, on the pelvis region (where the fan
#: is), left of the GUI panel [m, from the home pelvis]. Not closer: the translucent robot then
#: fills the view, and in software WebGL a frame took 150 ms instead of 117 ms.
CAMERA_OFFSET_M = (0.85, -0.75, 0.3)
LOOK_OFFSET_M = (0.15, 0.13, -0.04)  # right of the pelvis: the GUI panel covers the right


def frame_pelvis(client: viser.ClientHandle, p_pelvis: np.ndarray) -> None:
    """Point a tab's camera at the pelvis region."""
    p = np.asarray(p_pelvis, dtype=float)
    client.camera.position = tuple(p + CAMERA_OFFSET_M)
    client.camera.look_at = tuple(p + LOOK_OFFSET_M)


def wxyz_yaw(yaw_deg: float) -> tuple[float, float, float, float]:
    """Quaternion (w, x, y, z) of a rotation by ``yaw_deg`` about z."""
    h = 0.5 * math.radians(yaw_deg)
    return (math.cos(h), 0.0, 0.0, math.sin(h))


@dataclass
class _Shape:
    """The scene nodes of one constraint."""

    nodes: list[viser.SceneNodeHandle]
    gizmo: viser.TransformControlsHandle | None = None
    box: viser.BoxHandle | None = None


class TabScene:
    """The scene of one tab.

    Args:
        api: the tab's client handle (or a server, in tests).
        robot: the robot.
        support_polygon_xy: (P, 2) support polygon at home [m].
        cfg: how to draw.
        on_box_moved: called with (label, centre (3,)) when a keep-out box's gizmo is dragged.
        gate: the painter passes it before each batch (other tabs' answers first).
    """

    def __init__(
        self,
        api: Api,
        robot: Robot,
        support_polygon_xy: np.ndarray,
        cfg: WorkbenchCfg,
        on_box_moved: Callable[[str, tuple[float, float, float]], None],
        gate: Callable[[], object] | None = None,
    ) -> None:
        self.api = api
        self.robot_model = robot
        self.cfg = cfg
        self.on_box_moved = on_box_moved
        self.painter = ScenePainter(api, cfg.scene_delay_s, gate)  # gate: answers first
        scene = api.scene
        scene.configure_default_lights(cast_shadow=cfg.shadows)
        # 1.6 m around the feet, no shadow plane: a 3 m grid cost ~17 ms a frame in software WebGL
        scene.add_grid("/floor", width=1.6, height=1.6, cell_size=0.1, shadow_opacity=0.0)
        scene.add_line_segments(
            "/support_polygon",
            support_polygon_segments(support_polygon_xy),
            (20, 20, 20),
            thickness=0.004,
        )
        self._mj = robot.mj_data()  # the painter's own kinematics scratch
        # translucent, so the pelvis curves inside the body stay visible
        self.robot = ViserRobot(
            api,
            robot.mj_model,
            self._mj,
            frames=robot.cfg.hand_frames,
            opacity=0.45,
            face_ratio=cfg.face_ratio,
            cast_shadow=cfg.shadows,
            material=cfg.material,
            frame_style="lines",
        )
        self.task_view = TaskView(api)
        self.fan_view = FanView(api)
        self.samples = SampleBuffers(api, self.magnify, "/samples", SAMPLE_RADIUS_M, sides=4)
        self.waist = WaistCurves(api, robot)  # the chest paths, magnified about the home chest
        self.ghosts = GhostRobots(api, robot.mj_model)
        self._ghost_mj: list[mujoco.MjData] = []
        self._shapes: dict[str, _Shape] = {}
        # the view's magnification of pelvis-space drawings about the home pelvis (painter's)
        self.p_center = np.array(robot.q_home[:3], dtype=float)  # (3,) [m]
        self.magnification = 1.0
        self._fan_p: np.ndarray | None = None  # (K, N, 3) true-scale curves drawn
        self._fan_style: tuple[np.ndarray, np.ndarray, np.ndarray | None] | None = None
        self._items: list[tuple[str, Constraint]] = []
        self._scale_bar: list[viser.SceneNodeHandle] = []
        if isinstance(api, viser.ClientHandle):
            frame_pelvis(api, self.p_center)

    def __repr__(self) -> str:
        return f"TabScene(robot={self.robot_model.name!r}, shapes={sorted(self._shapes)})"

    # -- robot, task, ghosts -------------------------------------------------------------------
    def pose_robot(self, qpos: np.ndarray) -> None:
        """Show the robot at MuJoCo ``qpos``."""
        qpos = np.array(qpos, dtype=float)

        def paint() -> None:
            self._mj.qpos[:] = qpos
            mujoco.mj_kinematics(self.robot_model.mj_model, self._mj)
            self.robot.update(self._mj)

        self.painter.submit("robot", paint)

    def show_task(self, T_world_hand: np.ndarray) -> None:
        """Draw the hand targets (n, 2, 4, 4)."""
        T = np.array(T_world_hand)
        self.painter.submit("task", lambda: self.task_view.show(T))

    def set_ghosts(self, qpos: list[np.ndarray]) -> None:
        """One ghost per MuJoCo configuration; an empty list removes them."""
        qs = [np.array(q, dtype=float) for q in qpos]
        model = self.robot_model.mj_model

        def paint() -> None:
            while len(self._ghost_mj) < len(qs):
                self._ghost_mj.append(mujoco.MjData(model))
            for d, q in zip(self._ghost_mj, qs, strict=False):
                d.qpos[:] = q
                mujoco.mj_kinematics(model, d)
            self.ghosts.set_poses(self._ghost_mj[: len(qs)])

        self.painter.submit("ghosts", paint)

    # -- fans ----------------------------------------------------------------------------------
    def magnify(self, p_world: np.ndarray) -> np.ndarray:
        """Points (..., 3) [m] as drawn: scaled by the magnification about the home pelvis."""
        return self.p_center + self.magnification * (np.asarray(p_world) - self.p_center)

    def unmagnify(self, p_drawn: np.ndarray) -> np.ndarray:
        """The world point (..., 3) [m] of a drawn point (inverse of :meth:`magnify`)."""
        return self.p_center + (np.asarray(p_drawn) - self.p_center) / self.magnification

    def show_fan(self, fan: Fan) -> None:
        """Replace the oracle fan's curves (geometry sent once per episode)."""
        p = np.array(fan.p_world_pelvis)

        def paint() -> None:
            self._fan_p, self._fan_style = p, None
            self.fan_view.show_curves(self.magnify(p))
            self.waist.show(fan.samples)

        self.painter.submit("fan", paint)

    def clear_fan(self) -> None:
        """Remove the oracle fan's curves (a task without a fan: an authored one)."""

        def paint() -> None:
            self._fan_p, self._fan_style = None, None
            self.fan_view.clear()

        self.painter.submit("fan", paint)

    def style_fan(self, rgb: np.ndarray, opacity: np.ndarray, violating: np.ndarray | None) -> None:
        """Colours (K, 3), opacities (K,) and violating samples (K, N) of the oracle fan."""
        style = (rgb.copy(), opacity.copy(), None if violating is None else violating.copy())

        def paint() -> None:
            self._fan_style = style
            self.fan_view.restyle(*style)
            self.waist.restyle(*style)

        self.painter.submit("fan_style", paint)

    def set_magnification(self, m: float) -> None:
        """Draw the pelvis curves (oracle and samples), the violating stretches and the
        constraint shapes magnified ``m`` times about the home pelvis, with a scale bar."""

        def paint() -> None:
            self.magnification = float(m)
            if self._fan_p is not None:
                style = self._fan_style
                self.fan_view.show_curves(self.magnify(self._fan_p))
                if style is not None:
                    self.fan_view.restyle(*style)
            self.samples.redraw()
            self.waist.set_magnification(m)
            xy = (float(self.p_center[0]), float(self.p_center[1]))
            self._paint_constraints(self._items, xy)
            self._paint_scale_bar()

        self.painter.submit("magnification", paint)

    def set_waist_visible(self, visible: bool) -> None:
        """Show or hide the waist curves."""
        self.painter.submit("waist_visible", lambda: self.waist.set_visible(visible))

    def _paint_scale_bar(self) -> None:
        for node in self._scale_bar:
            node.remove()
        self._scale_bar = []
        m = self.magnification
        if m == 1.0:
            return
        a = self.p_center + np.array([0.0, -0.22, -0.12])  # beside the pelvis, below it
        b = a + np.array([0.0, 0.01 * m, 0.0])  # 1 cm in the world, drawn magnified
        v, f = tube_mesh(np.stack([a, b]), 0.002, 6)
        self._scale_bar = [
            self.api.scene.add_mesh_simple(
                "/scale_bar/bar", v, f, color=(20, 20, 20), cast_shadow=False, receive_shadow=False
            ),
            self.api.scene.add_label(
                "/scale_bar/label", f"1 cm (x{m:g})", position=b + np.array([0.0, 0.01, 0.0])
            ),
        ]

    @property
    def scale_bar_length_m(self) -> float:
        """Drawn length of the scale bar [m] (0: none shown; 1 cm times the magnification)."""
        return 0.01 * self.magnification if self._scale_bar else 0.0

    @property
    def sample_view(self) -> FanView:
        """The sampled curves shown (the front buffer)."""
        return self.samples.view

    def prepare_samples(
        self, p_world_pelvis: np.ndarray, style: tuple[np.ndarray, np.ndarray] | None = None
    ) -> None:
        """Send the next draw's curves (K, N, 3) [m] ahead, hidden: a later
        :meth:`show_samples` of this very array only swaps buffers (one frame sooner without
        a GPU; :mod:`~ambit_lab.viz.sample_buffers`)."""
        self.painter.submit("samples_ahead", lambda: self.samples.prepare(p_world_pelvis, style))

    def style_prepared(
        self, p_world_pelvis: np.ndarray, style: tuple[np.ndarray, np.ndarray]
    ) -> None:
        """Colours (K, 3) and opacities (K,) of the hidden next draw, if it is still the one
        prepared (the constraints changed since it was sent)."""

        def paint() -> None:
            if self.samples.holds(p_world_pelvis):
                self.samples.restyle_buffer(self.samples.back, style)

        self.painter.submit("sample_ahead_style", paint)

    def show_samples(
        self,
        p_world_pelvis: np.ndarray | None,
        style: tuple[np.ndarray, np.ndarray] | None = None,
        after: Callable[[], None] | None = None,
    ) -> None:
        """Show the sampled curves (K, N, 3) [m] (None: remove them), styled (colours
        (K, 3), opacities (K,)); ``after`` runs on the painter thread in the same batch (the
        "drawn" note). Sent at once: the GUI's answer to "Sample" left long before."""

        def paint() -> None:
            if p_world_pelvis is None:
                self.samples.clear()
            else:
                self.samples.show(p_world_pelvis, style)
            if after is not None:
                after()  # in the same batch: applied with the curves, in one frame

        self.painter.submit("samples", paint, urgent=p_world_pelvis is not None)

    def style_samples(self, rgb: np.ndarray, opacity: np.ndarray) -> None:
        """Colours (K, 3) and opacities (K,) of the sampled curves shown."""
        style = (rgb.copy(), opacity.copy())
        self.painter.submit("sample_style", lambda: self.samples.restyle(*style))

    # -- constraints ---------------------------------------------------------------------------
    def show_constraints(self, items: list[tuple[str, Constraint]], p_home: np.ndarray) -> None:
        """Draw the constraints (label, constraint): keep-out boxes with a translation gizmo,
        torso caps as plates; others have no shape. Shapes of labels not listed are removed."""
        items = list(items)
        xy = (float(p_home[0]), float(p_home[1]))
        self.painter.submit("constraints", lambda: self._paint_constraints(items, xy))

    def _paint_constraints(
        self, items: list[tuple[str, Constraint]], xy: tuple[float, float]
    ) -> None:
        self._items = items
        m = self.magnification
        labels = {label for label, _ in items}
        for label in list(self._shapes):
            if label not in labels:
                for node in self._shapes.pop(label).nodes:
                    node.remove()
        scene = self.api.scene
        for label, c in items:
            root = f"/constraints/{label.replace(' ', '_')}"
            shape = self._shapes.get(label)
            if isinstance(c, PelvisKeepOutBox):
                center = self.magnify(np.asarray(c.center_m))
                size = m * np.asarray(c.size_m)
                if shape is None:
                    gizmo = scene.add_transform_controls(
                        f"{root}/gizmo",
                        scale=0.25,
                        disable_rotations=True,
                        position=center,
                    )
                    box = scene.add_box(
                        f"{root}/gizmo/box",
                        color=BOX_RGB,
                        dimensions=size,
                        opacity=0.25,
                        wxyz=wxyz_yaw(c.yaw_deg),
                        material=SHAPE_MATERIAL,
                        cast_shadow=False,
                        receive_shadow=False,
                    )
                    gizmo.on_update(self._dragged(label))
                    self._shapes[label] = _Shape([box, gizmo], gizmo, box)
                else:
                    assert shape.gizmo is not None and shape.box is not None
                    if not np.allclose(shape.gizmo.position, center, atol=1e-9):
                        shape.gizmo.position = center
                    shape.box.dimensions = (float(size[0]), float(size[1]), float(size[2]))
                    shape.box.wxyz = wxyz_yaw(c.yaw_deg)
            elif isinstance(c, TorsoObstacle):
                z = float(self.magnify(np.array([xy[0], xy[1], c.z_max_m]))[2])
                position = (xy[0], xy[1], z + 0.002)
                if shape is None:
                    plate = scene.add_box(
                        f"{root}/plate",
                        color=TORSO_RGB,
                        dimensions=(0.8, 0.8, 0.004),
                        opacity=0.3,
                        position=position,
                        material=SHAPE_MATERIAL,
                        cast_shadow=False,
                        receive_shadow=False,
                    )
                    self._shapes[label] = _Shape([plate])
                else:
                    shape.nodes[0].position = position
            elif shape is None:
                self._shapes[label] = _Shape([])

    def _dragged(self, label: str) -> Callable[[viser.TransformControlsEvent], None]:
        def callback(event: viser.TransformControlsEvent) -> None:
            p = self.unmagnify(np.asarray(event.target.position))
            self.on_box_moved(label, (float(p[0]), float(p[1]), float(p[2])))

        return callback

    def box_gizmo(self, label: str) -> viser.TransformControlsHandle | None:
        """The gizmo of a keep-out box (None: not drawn yet)."""
        shape = self._shapes.get(label)
        return None if shape is None else shape.gizmo

    def close(self) -> None:
        """Stop the painter (the client's nodes go with the client)."""
        self.painter.close()


__all__ = ["CAMERA_OFFSET_M", "TabScene", "frame_pelvis", "wxyz_yaw"]
