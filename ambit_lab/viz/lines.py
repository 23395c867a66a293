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
    if len(p) <= 2:
        return np.arange(len(p))
    return np.flatnonzero(simplify_polylines(p[None], tol_m)[0])


def simplify_polylines(points: np.ndarray, tol_m: float) -> np.ndarray:
    """Ramer-Douglas-Peucker on K polylines (K, N, 3) [m] at once: the kept points (K, N) bool.

    The same points as the recursive algorithm (each interval splits at its first farthest
    point while that is farther than ``tol_m`` from the chord), computed one recursion level at
    a time for every open interval of every curve together: 7 ms for 16 smooth curves of 83
    samples against 33 ms for the recursion one curve at a time, measured on two busy cores
    (no kept library does batched 3-D RDP; ``simplification`` and shapely work in 2-D).
    """
    p = np.asarray(points, dtype=float)
    k_n, n = p.shape[:2]
    keep = np.zeros((k_n, n), dtype=bool)
    if n == 0:
        return keep
    keep[:, [0, n - 1]] = True
    idx = np.arange(n)
    ks, i0, i1 = np.arange(k_n), np.zeros(k_n, dtype=np.int64), np.full(k_n, n - 1)
    while len(ks):
        a, ab = p[ks, i0], p[ks, i1] - p[ks, i0]  # (I, 3) chord start and direction
        L2 = np.einsum("ij,ij->i", ab, ab)  # (I,)
        q = p[ks] - a[:, None]  # (I, N, 3)
        t = np.einsum("inj,ij->in", q, ab) / np.where(L2 < 1e-18, np.inf, L2)[:, None]
        d = np.linalg.norm(q - np.clip(t, 0.0, 1.0)[..., None] * ab[:, None], axis=2)  # (I, N)
        d[(idx <= i0[:, None]) | (idx >= i1[:, None])] = -1.0  # interior points only
        m = np.argmax(d, axis=1)  # (I,) first farthest interior point
        split = d[np.arange(len(ks)), m] > tol_m
        ks, i0, i1, m = ks[split], i0[split], i1[split], m[split]
        keep[ks, m] = True
        ks, lo, hi = np.concatenate([ks, ks]), np.concatenate([i0, m]), np.concatenate([m, i1])
        wide = hi > lo + 1  # an interval with interior points
        ks, i0, i1 = ks[wide], lo[wide], hi[wide]
    return keep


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
