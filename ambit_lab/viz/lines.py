"""Cheap line drawing for a browser without a GPU: polylines simplified to a tolerance, and many
coordinate frames drawn as one line-segment node.

viser's ``add_frame`` draws a frame as three 16-sided cylinders and a 32x16 sphere in a lit
material; in headless Chromium (software WebGL) the workbench's six frames cost about 70 ms per
rendered frame. Three coloured segments per frame in one node cost next to nothing.
"""

from __future__ import annotations

import numpy as np
import viser

AXIS_RGB = np.array([(220, 40, 40), (40, 170, 60), (40, 80, 230)], dtype=np.uint8)  # x, y, z


def simplify_polyline(points: np.ndarray, tol_m: float) -> np.ndarray:
    """Indices of the points of a polyline (N, 3) [m] kept by Ramer-Douglas-Peucker: every
    dropped point lies within ``tol_m`` [m] of the simplified polyline; the ends are kept."""
    p = np.asarray(points, dtype=float)
    n = len(p)
    if n <= 2:
        return np.arange(n)
    keep = np.zeros(n, dtype=bool)
    keep[[0, n - 1]] = True
    stack = [(0, n - 1)]
    while stack:
        i, j = stack.pop()
        if j <= i + 1:
            continue
        a, b = p[i], p[j]
        ab = b - a
        L2 = float(ab @ ab)
        q = p[i + 1 : j] - a
        if L2 < 1e-18:
            d = np.linalg.norm(q, axis=1)
        else:
            t = np.clip(q @ ab / L2, 0.0, 1.0)
            d = np.linalg.norm(q - t[:, None] * ab, axis=1)
        k = int(np.argmax(d))
        if d[k] > tol_m:
            m = i + 1 + k
            keep[m] = True
            stack += [(i, m), (m, j)]
    return np.flatnonzero(keep)


def polyline_segments(points: np.ndarray) -> np.ndarray:
    """Consecutive segments (N-1, 2, 3) of a polyline (N, 3)."""
    p = np.asarray(points, dtype=float)
    return np.stack([p[:-1], p[1:]], axis=1)


def axes_segments(
    p_world: np.ndarray, R_world: np.ndarray, length_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """Segments (3n, 2, 3) [m] and colours (3n, 2, 3) uint8 of n frames drawn as x, y, z axes.

    Args:
        p_world: (n, 3) frame origins [m].
        R_world: (n, 3, 3) frame orientations (columns: the axes in the world).
        length_m: axis length [m].
    """
    p = np.asarray(p_world, dtype=float).reshape(-1, 3)
    R = np.asarray(R_world, dtype=float).reshape(-1, 3, 3)
    tips = p[:, None, :] + length_m * np.swapaxes(R, 1, 2)  # (n, 3 axes, 3)
    segs = np.stack([np.repeat(p[:, None, :], 3, axis=1), tips], axis=2).reshape(-1, 2, 3)
    rgb = np.repeat(np.tile(AXIS_RGB, (len(p), 1))[:, None, :], 2, axis=1)
    return segs, rgb


class AxesLines:
    """Many coordinate frames as one line-segment node; :meth:`set_poses` moves them all.

    Args:
        api: the server or one client.
        name: the node's scene name.
        length_m: axis length [m].
        thickness_m: line thickness [m].
    """

    def __init__(
        self,
        api: viser.ViserServer | viser.ClientHandle,
        name: str,
        length_m: float = 0.06,
        thickness_m: float = 0.004,
    ) -> None:
        self.api = api
        self.name = name
        self.length_m = length_m
        self.thickness_m = thickness_m
        self.node: viser.LineSegmentsHandle | None = None
        self._n = -1

    def __repr__(self) -> str:
        return f"AxesLines({self.name!r}, frames={max(self._n, 0)})"

    def set_poses(self, p_world: np.ndarray, R_world: np.ndarray) -> None:
        """Draw n frames: origins (n, 3) [m], orientations (n, 3, 3); n = 0 removes the node."""
        segs, rgb = axes_segments(p_world, R_world, self.length_m)
        n = len(segs) // 3
        if n == 0:
            self.remove()
            return
        if self.node is None or n != self._n:
            self.remove()
            self.node = self.api.scene.add_line_segments(
                self.name, segs, rgb, thickness=self.thickness_m
            )
            self._n = n
        else:
            self.node.points = segs.astype(np.float32)

    @property
    def points(self) -> np.ndarray:
        """The drawn segments (3n, 2, 3) [m] (empty when none)."""
        if self.node is None:
            return np.zeros((0, 2, 3))
        return np.asarray(self.node.points, dtype=float)

    def remove(self) -> None:
        if self.node is not None:
            self.node.remove()
        self.node, self._n = None, -1


__all__ = [
    "AXIS_RGB",
    "AxesLines",
    "axes_segments",
    "polyline_segments",
    "simplify_polyline",
]
