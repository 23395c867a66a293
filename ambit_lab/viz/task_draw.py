"""The task and the ground in a viser scene: hand target paths with their initial and final
target frames, the support polygon, and translucent ghost robots (batched meshes)."""

from __future__ import annotations

import mujoco
import numpy as np
import viser

from ambit_lab.model import Robot
from ambit_lab.tasks import Task
from ambit_lab.viz.lines import AxesLines, polyline_segments, simplify_polyline
from ambit_lab.viz.mesh_lod import LOD_GHOST, lod_meshes
from ambit_lab.viz.meshes import BodyMesh
from ambit_lab.viz.scene_props import set_props

HAND_RGB = ((30, 100, 230), (220, 40, 40))  # left, right
GHOST_RGB = (120, 160, 230)
PATH_TOL_M = 5e-4  # a drawn hand path stays within this of the sampled targets [m]


def hand_target_poses(robot: Robot, task: Task, n: int = 121) -> tuple[np.ndarray, np.ndarray]:
    """World hand targets of ``task`` from the home hands: times (n,) [s], poses (n, 2, 4, 4)
    (uses ``robot.pin_data``: not thread-safe)."""
    q = robot.q_home
    T0 = [robot.T_world_frame(q, f) for f in robot.cfg.hand_frames]
    t = np.linspace(0.0, task.duration_s, n)
    return t, np.stack(task.targets_world(T0[0], T0[1], t), axis=1)


def _wxyz(R: np.ndarray) -> np.ndarray:
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(R, dtype=float).ravel())
    return quat


class TaskView:
    """The two hand target trajectories (polylines) and the initial and final target frames,
    in two line-segment nodes (cheap to render without a GPU)."""

    def __init__(self, api: viser.ViserServer | viser.ClientHandle, prefix: str = "/task") -> None:
        self.api = api
        self.prefix = prefix.rstrip("/")
        self.nodes: list[viser.SceneNodeHandle] = []
        self.frames = AxesLines(api, f"{self.prefix}/frames", length_m=0.06, thickness_m=0.004)

    def show(self, T_world_hand: np.ndarray) -> None:
        """Draw targets (n, 2, 4, 4): one polyline per hand, frames at the first and last pose."""
        self.clear()
        segs, rgb = [], []
        for h, colour in enumerate(HAND_RGB):
            p = T_world_hand[:, h, :3, 3]
            s = polyline_segments(p[simplify_polyline(p, PATH_TOL_M)])
            segs.append(s)
            rgb.append(np.broadcast_to(np.asarray(colour, dtype=np.uint8), s.shape))
        with self.api.atomic():
            self.nodes.append(
                self.api.scene.add_line_segments(
                    f"{self.prefix}/paths",
                    np.concatenate(segs),
                    np.concatenate(rgb),
                    thickness=0.004,
                )
            )
            ends = T_world_hand[[0, -1]].reshape(-1, 4, 4)  # (4, 4, 4): initial and final, 2 hands
            self.frames.set_poses(ends[:, :3, 3], ends[:, :3, :3])

    def clear(self) -> None:
        for node in self.nodes:
            node.remove()
        self.nodes = []
        self.frames.remove()


def support_polygon_segments(hull_xy: np.ndarray, z_m: float = 0.002) -> np.ndarray:
    """The closed outline (K, 2, 3) [m] of a support polygon (K, 2), slightly above the floor."""
    a = np.column_stack([hull_xy, np.full(len(hull_xy), z_m)])
    return np.stack([a, np.roll(a, -1, axis=0)], axis=1)


class GhostRobots:
    """Translucent copies of a robot at several configurations: one batched mesh per body at a
    low level of detail (``face_ratio`` of the triangles, :func:`lod_meshes`), so the geometry
    is sent once per body whatever the number of ghosts."""

    def __init__(
        self,
        api: viser.ViserServer | viser.ClientHandle,
        model: mujoco.MjModel,
        prefix: str = "/ghosts",
        face_ratio: float = LOD_GHOST,
        opacity: float = 0.35,
    ) -> None:
        self.api = api
        self.model = model
        self.prefix = prefix.rstrip("/")
        self.opacity = opacity
        self.meshes: dict[int, BodyMesh] = lod_meshes(model, face_ratio)
        self.nodes: list[viser.BatchedMeshHandle] = []
        self._n = 0
        self._hidden = False

    def set_poses(self, datas: list[mujoco.MjData], colors: np.ndarray | None = None) -> None:
        """One ghost per ``MjData`` (kinematics fresh); an empty list hides them all."""
        n = len(datas)
        if n == 0:
            self.clear()
            return
        ids = np.fromiter(self.meshes, dtype=np.int64)
        pos = np.stack([d.xpos[ids] for d in datas], axis=1)  # (B, n, 3)
        quat = np.stack([d.xquat[ids] for d in datas], axis=1)  # (B, n, 4)
        rgb = np.tile(GHOST_RGB, (n, 1)).astype(np.uint8) if colors is None else colors
        with self.api.atomic():
            if n != self._n:
                self.clear()
                for b, (body, m) in enumerate(self.meshes.items()):
                    self.nodes.append(
                        self.api.scene.add_batched_meshes_simple(
                            f"{self.prefix}/{m.name or body}",
                            m.vertices,
                            m.faces,
                            batched_wxyzs=quat[b],
                            batched_positions=pos[b],
                            batched_colors=rgb,
                            opacity=self.opacity,
                            cast_shadow=False,
                        )
                    )
                self._n = n
            else:  # one update per body (viser's setters: three, each type-checked)
                rgb8 = np.ascontiguousarray(rgb, dtype=np.uint8)
                for b, node in enumerate(self.nodes):
                    set_props(
                        node,
                        batched_positions=np.ascontiguousarray(pos[b], dtype=np.float32),
                        batched_wxyzs=np.ascontiguousarray(quat[b], dtype=np.float32),
                        batched_colors=rgb8,
                    )
                    if self._hidden:
                        node.visible = True
            self._hidden = False

    @property
    def shown(self) -> bool:
        """Some ghost is in the scene and visible."""
        return bool(self.nodes) and not self._hidden

    def hide(self) -> None:
        """Hide the ghosts, keeping their meshes in the scene: showing the same number again
        sends poses only (re-adding them sent every body's geometry, 20 ms of the server's
        event loop for the closed loop's B1 ghost)."""
        if self.nodes and not self._hidden:
            with self.api.atomic():
                for node in self.nodes:
                    node.visible = False
            self._hidden = True

    def clear(self) -> None:
        """Remove the ghosts from the scene."""
        for node in self.nodes:
            node.remove()
        self.nodes = []
        self._n = 0
        self._hidden = False


__all__ = [
    "GhostRobots",
    "TaskView",
    "hand_target_poses",
    "support_polygon_segments",
]
