"""A MuJoCo model in a viser scene: one mesh node per body, moved by body poses only.

The geoms are converted and merged per body once (:func:`body_meshes`) and sent once; each
:meth:`ViserRobot.update` then sends only the body poses (``data.xpos``, ``data.xquat``) and,
if shown, the site frames (``data.site_xpos``, ``data.site_xmat``), batched in one atomic
message group.
"""

from __future__ import annotations

from typing import Literal

import mujoco
import numpy as np
import viser

from ambit_lab.viz.lines import AxesLines
from ambit_lab.viz.mesh_lod import lod_meshes
from ambit_lab.viz.meshes import BodyMesh
from ambit_lab.viz.scene_props import set_pose

_POSE_TOL = 1e-9  # [m] and [quaternion units]: a body that moved less is not re-sent


class ViserRobot:
    """The body meshes of a MuJoCo model as viser scene nodes under ``prefix``.

    Node names: ``{prefix}/bodies/{body name}`` and ``{prefix}/frames/{site name}``. The nodes
    are flat children of ``prefix`` (world poses, not a kinematic tree), so ``update`` is one
    position and one orientation per body.

    Args:
        server: the viser server (or a client handle, for a per-client scene).
        model: the compiled MuJoCo model.
        data: initial poses (kinematics must be fresh); default: the model's qpos0.
        prefix: scene-tree prefix of every node, e.g. ``/robot``.
        group: geom group(s) to draw (1: visual meshes, 0: collision geoms).
        frames: MuJoCo site names to draw as coordinate frames (e.g. the hand frames).
        frame_length_m: axis length of those frames [m].
        opacity: mesh opacity in [0, 1] (None: the geoms' alpha; 1 is opaque).
        face_ratio: fraction of each body's triangles sent (:func:`lod_meshes`; 1: the full
            meshes). ``LOD_SCENE`` (7%) keeps a browser without a GPU responsive.
        cast_shadow: the meshes cast shadows (costly in software WebGL).
        material: viser's mesh material (``toon3`` shades in about half the time of
            ``standard`` in software WebGL).
        frame_style: ``axes`` (one viser frame node per site, :attr:`frame_nodes`) or
            ``lines`` (all sites' axes as one line-segment node, :attr:`frame_lines`; cheap).
    """

    def __init__(
        self,
        server: viser.ViserServer | viser.ClientHandle,
        model: mujoco.MjModel,
        data: mujoco.MjData | None = None,
        *,
        prefix: str = "/robot",
        group: int | tuple[int, ...] = 1,
        frames: tuple[str, ...] | list[str] = (),
        frame_length_m: float = 0.08,
        opacity: float | None = None,
        face_ratio: float = 1.0,
        cast_shadow: bool = True,
        material: Literal["standard", "toon3", "toon5"] = "standard",
        frame_style: Literal["axes", "lines"] = "axes",
    ) -> None:
        self.server = server
        self.model = model
        self.prefix = prefix.rstrip("/")
        self.meshes: dict[int, BodyMesh] = lod_meshes(model, face_ratio, group=group)
        self.body_ids = np.fromiter(self.meshes, dtype=np.int64)  # (B,) bodies with a node
        self.site_ids = np.array([model.site(s).id for s in frames], dtype=np.int64)  # (S,)
        self._quat = np.empty(4)  # scratch for site_xmat -> wxyz
        if data is None:
            data = mujoco.MjData(model)
            mujoco.mj_kinematics(model, data)
        data0: mujoco.MjData = data  # a non-Optional name for the comprehensions
        with server.atomic():
            self.body_nodes = [
                server.scene.add_mesh_simple(
                    f"{self.prefix}/bodies/{m.name}",
                    m.vertices,
                    m.faces,
                    color=m.rgb_uint8,
                    opacity=opacity if opacity is not None else _alpha(m),
                    position=data0.xpos[i],
                    wxyz=data0.xquat[i],
                    cast_shadow=cast_shadow,
                    material=material,
                )
                for i, m in self.meshes.items()
            ]
            self._xpos_sent = data0.xpos[self.body_ids].copy()  # (B, 3) last poses sent
            self._xquat_sent = data0.xquat[self.body_ids].copy()  # (B, 4)
            self.frame_nodes: list[viser.FrameHandle] = []
            self.frame_lines: AxesLines | None = None
            if frame_style == "lines":
                self.frame_lines = AxesLines(
                    server, f"{self.prefix}/frames", frame_length_m, 0.06 * frame_length_m
                )
                self._draw_frame_lines(data0)
            else:
                self.frame_nodes = [
                    server.scene.add_frame(
                        f"{self.prefix}/frames/{model.site(int(s)).name}",
                        axes_length=frame_length_m,
                        axes_radius=0.06 * frame_length_m,
                        position=data0.site_xpos[s],
                        wxyz=self._site_wxyz(data0, int(s)),
                    )
                    for s in self.site_ids
                ]

    def __repr__(self) -> str:
        return (
            f"ViserRobot(prefix={self.prefix!r}, bodies={len(self.body_nodes)}, "
            f"frames={len(self.frame_nodes)})"
        )

    def _site_wxyz(self, data: mujoco.MjData, site_id: int) -> np.ndarray:
        mujoco.mju_mat2Quat(self._quat, data.site_xmat[site_id])
        return self._quat.copy()

    def _draw_frame_lines(self, data: mujoco.MjData) -> None:
        if self.frame_lines is not None and len(self.site_ids):
            R = data.site_xmat[self.site_ids].reshape(-1, 3, 3)
            self.frame_lines.set_poses(data.site_xpos[self.site_ids], R)

    def update(self, data: mujoco.MjData) -> None:
        """Move every node to the poses in ``data``; kinematics must be fresh (``mj_kinematics``
        or ``mj_forward``). Sends poses only, never geometry, and only for bodies that moved
        since the last update (set ``node.position`` yourself and this skip goes stale)."""
        xpos = data.xpos[self.body_ids]  # (B, 3)
        xquat = data.xquat[self.body_ids]  # (B, 4) wxyz
        moved = np.flatnonzero(
            np.any(np.abs(xpos - self._xpos_sent) > _POSE_TOL, axis=1)
            | np.any(np.abs(xquat - self._xquat_sent) > _POSE_TOL, axis=1)
        )
        with self.server.atomic():
            for b in moved:  # (one message each for position and orientation, no re-checks)
                set_pose(self.body_nodes[b], xpos[b], xquat[b])
            for node, s in zip(self.frame_nodes, self.site_ids, strict=False):
                node.position = data.site_xpos[s]  # (the setters skip a frame that stayed)
                node.wxyz = self._site_wxyz(data, int(s))
            self._draw_frame_lines(data)
        self._xpos_sent[moved] = xpos[moved]
        self._xquat_sent[moved] = xquat[moved]

    def set_visible(self, visible: bool) -> None:
        """Show or hide every node."""
        for node in (*self.body_nodes, *self.frame_nodes):
            node.visible = visible
        if self.frame_lines is not None and self.frame_lines.node is not None:
            self.frame_lines.node.visible = visible

    def remove(self) -> None:
        """Remove every node from the scene."""
        for node in (*self.body_nodes, *self.frame_nodes):
            node.remove()
        if self.frame_lines is not None:
            self.frame_lines.remove()
        self.body_nodes, self.frame_nodes = [], []


def _alpha(mesh: BodyMesh) -> float | None:
    a = float(mesh.rgba[3])
    return None if a >= 1.0 else a


def serve_until_interrupted(server: viser.ViserServer, poll_s: float = 1.0) -> None:
    """Keep a viser server running until Ctrl-C, then stop it (which frees its port)."""
    import time

    try:
        while True:
            time.sleep(poll_s)
    except KeyboardInterrupt:
        pass
    finally:
        server.stop()
