"""A strategy fan in a viser scene (:class:`FanView`): one clickable tube per candidate, coloured
by validity and by the test-time constraints that strike it out. The fan's data (counts, masks,
survivors) is :mod:`ambit_lab.planner.fan`; it is re-exported here for the drawing's callers.
Restyling only changes node colours and opacities, never geometry.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Literal

import numpy as np
import viser

from ambit_lab.planner.fan import (
    TOLERANCE_NAMES,
    Fan,
    FanCounts,
    default_keep_out_box,
    tolerance_index,
    violation_segments,
)
from ambit_lab.viz.lines import simplify_polylines
from ambit_lab.viz.scene_props import set_props

VALID_RGB = (40, 170, 80)  # valid at the chosen tolerance
INVALID_RGB = (230, 130, 40)  # executed, but not valid at the chosen tolerance
STRUCK_RGB = (150, 150, 150)  # violates a test-time constraint (struck out)
VIOLATION_RGB = (220, 20, 30)  # the samples where a struck-out curve violates
SELECTED_RGB = (30, 110, 255)  # the selected candidate
CURVE_TOL_M = 5e-4  # a drawn tube's axis stays within this of the curve's samples [m]


def tube_mesh(points: np.ndarray, radius_m: float, sides: int = 6) -> tuple[np.ndarray, np.ndarray]:
    """A thin tube along a polyline, for a clickable curve.

    Args:
        points: polyline (N, 3) [m]; consecutive points closer than 0.5 mm are merged.
        radius_m: tube radius [m].
        sides: vertices per ring.

    Returns:
        Vertices (M * sides, 3) float32 and faces (F, 3) int32.
    """
    p = np.asarray(points, dtype=float)
    pts = p.tolist()  # plain floats: math.dist is ~20x faster than np.linalg.norm per point
    keep = [0]
    for i in range(1, len(pts)):
        if math.dist(pts[i], pts[keep[-1]]) > 5e-4:
            keep.append(i)
    p = p[keep]
    if len(p) == 1:  # a curve that does not move: a short stub
        p = np.stack([p[0], p[0] + np.array([0.0, 0.0, 1e-3])])
    verts = _rings(p, np.gradient(p, axis=0), radius_m, sides)
    ring0 = np.arange(len(p) - 1) * sides  # (M-1,) first vertex of each ring but the last
    faces = _ring_faces(ring0, ring0 + sides, sides)
    return verts.astype(np.float32), faces.astype(np.int32)


def _rings(centres: np.ndarray, tangent: np.ndarray, radius_m: float, sides: int) -> np.ndarray:
    """Rings of ``sides`` vertices (M * sides, 3) [m] about points (M, 3), each normal to its
    tangent (M, 3) (a zero tangent: normal to x)."""
    norm = np.linalg.norm(tangent, axis=1, keepdims=True)
    t = np.where(norm > 1e-12, tangent / np.maximum(norm, 1e-12), [[1.0, 0.0, 0.0]])
    ref = np.where(np.abs(t[:, 2:3]) < 0.9, [[0.0, 0.0, 1.0]], [[1.0, 0.0, 0.0]])
    n1 = np.cross(t, ref)
    n1 /= np.linalg.norm(n1, axis=1, keepdims=True)
    n2 = np.cross(t, n1)
    a = 2.0 * math.pi * np.arange(sides) / sides
    ring = np.cos(a)[None, :, None] * n1[:, None] + np.sin(a)[None, :, None] * n2[:, None]
    return (centres[:, None, :] + radius_m * ring).reshape(-1, 3)


def _ring_faces(r0: np.ndarray, r1: np.ndarray, sides: int) -> np.ndarray:
    """Triangles (2 * sides * M, 3) joining ring pairs whose first vertices are r0, r1 (M,)."""
    j = np.arange(sides)[None, :]
    a0, a1 = r0[:, None] + j, r0[:, None] + (j + 1) % sides
    b0, b1 = r1[:, None] + j, r1[:, None] + (j + 1) % sides
    return np.concatenate(
        [np.stack([a0, a1, b1], -1).reshape(-1, 3), np.stack([a0, b1, b0], -1).reshape(-1, 3)]
    )


def violation_mesh(
    p_world: np.ndarray, violating: np.ndarray, radius_m: float, sides: int = 5
) -> tuple[np.ndarray, np.ndarray] | None:
    """One mesh of tubes along the stretches of K curves (K, N, 3) [m] where a sample violates
    (``violating``: (K, N)), each stretch from the sample before the first violating one to the
    sample after the last; None when nothing violates. (A mesh, not line segments: in software
    WebGL a few hundred fat-line segments cost tens of ms per frame, a mesh next to nothing.)

    Built for all curves at once: a ring of ``sides`` vertices at every sample a violating
    segment touches (oriented by the curve's tangent there), two triangles per side between the
    two rings of each violating segment. Vertices (V, 3) float32, faces (F, 3) int32, exact at
    the samples (no simplification: about 2 ms for 41 curves of 83 samples, against 40-80 ms
    for a simplified tube per stretch)."""
    p = np.asarray(p_world, dtype=float)
    seg = violating[:, 1:] | violating[:, :-1]  # (K, N-1) segment n joins samples n, n+1
    if not seg.any():
        return None
    used = np.zeros(violating.shape, dtype=bool)  # (K, N) samples that carry a ring
    used[:, :-1] |= seg
    used[:, 1:] |= seg
    k, n = np.nonzero(used)
    verts = _rings(p[k, n], np.gradient(p, axis=1)[k, n], radius_m, sides)  # (U * sides, 3)
    index = np.cumsum(used.ravel()).reshape(used.shape) - 1  # (K, N) ring number of a sample
    ks, ns = np.nonzero(seg)
    faces = _ring_faces(index[ks, ns] * sides, index[ks, ns + 1] * sides, sides)
    return verts.astype(np.float32), faces.astype(np.int32)


def fan_styles(
    valid: np.ndarray, mask: np.ndarray, selected: int | None
) -> tuple[np.ndarray, np.ndarray]:
    """Colours (K, 3) uint8 and opacities (K,) of the curves: valid green, invalid orange,
    struck out grey and faint, the selected one blue."""
    K = len(valid)
    rgb = np.where(valid[:, None], VALID_RGB, INVALID_RGB).astype(np.uint8)
    opacity = np.where(valid, 0.95, 0.55)
    rgb[~mask] = STRUCK_RGB
    opacity = np.where(mask, opacity, 0.25)
    if selected is not None and 0 <= selected < K:
        rgb[selected] = SELECTED_RGB
        opacity[selected] = 1.0
    return rgb, opacity


SAMPLE_RGB = (150, 60, 200)  # a sample that passes the filters
SAMPLE_FAILED_RGB = (120, 20, 20)  # a sample that failed verification
CHOSEN_RGB = (245, 170, 0)  # the sample the selector chose


SAMPLE_STRUCK_RGB = (215, 215, 215)  # a sample struck out by a constraint (pale)


def sample_styles(
    feasible: np.ndarray, failed: np.ndarray | None = None, chosen: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Colours (K, 3) uint8 and opacities (K,) of sampled curves: passing the filters purple,
    struck out pale grey and faint, failed verification dark red, the chosen one amber
    (``failed`` None: none verified yet)."""
    rgb = np.where(feasible[:, None], SAMPLE_RGB, SAMPLE_STRUCK_RGB).astype(np.uint8)
    opacity = np.where(feasible, 0.9, 0.3)
    if failed is not None:
        rgb[failed] = SAMPLE_FAILED_RGB
    if chosen is not None and 0 <= chosen < len(feasible):
        rgb[chosen] = CHOSEN_RGB
        opacity[chosen] = 1.0
    return rgb, opacity


class FanView:
    """A fan in a viser scene: one clickable tube per candidate under ``prefix`` and one
    line-segment node for the violating samples.

    Each curve is simplified to :data:`CURVE_TOL_M` before it becomes a tube (a 117-sample
    curve keeps about a fifth of its points), so the fan costs little to render without a GPU.

    Args:
        api: the server or one client (a per-client scene).
        prefix: scene-tree prefix.
        radius_m: tube radius [m].
        sides: vertices per tube ring.
        material: viser's mesh material.
    """

    def __init__(
        self,
        api: viser.ViserServer | viser.ClientHandle,
        prefix: str = "/fan",
        radius_m: float = 0.0025,
        sides: int = 5,
        material: Literal["standard", "toon3", "toon5"] = "toon3",
    ) -> None:
        self.api = api
        self.prefix = prefix.rstrip("/")
        self.radius_m = radius_m
        self.sides = sides
        self.material: Literal["standard", "toon3", "toon5"] = material
        self.tubes: list[viser.MeshHandle] = []
        self.violations: viser.MeshHandle | None = None
        self._p = np.zeros((0, 0, 3))  # (K, N, 3) the curves drawn
        self._violating = np.zeros((0, 0), dtype=bool)
        self._pick: list[Callable[[int], None]] = []
        self._rgb = np.zeros((0, 3), dtype=np.uint8)
        self._opacity = np.zeros(0)

    def on_pick(self, callback: Callable[[int], None]) -> None:
        """Call ``callback(k)`` when the curve of candidate k is clicked."""
        self._pick.append(callback)

    def _clicked(self, k: int) -> Callable[[viser.SceneNodePointerEvent[viser.MeshHandle]], None]:
        def callback(_: viser.SceneNodePointerEvent[viser.MeshHandle]) -> None:
            for cb in self._pick:
                cb(k)

        return callback

    def show(self, fan: Fan) -> None:
        """Replace the drawn fan by ``fan`` (sends its geometry once)."""
        self.show_curves(fan.p_world_pelvis)

    def show_curves(self, p_world_pelvis: np.ndarray) -> None:
        """Replace the drawn curves by K pelvis curves (K, N, 3) [m] (geometry sent once).

        Curves already drawn keep their scene nodes and receive the new geometry: removing and
        adding 16 sampled tubes per draw made headless Chromium's next frame take 300 ms.
        """
        p_world_pelvis = np.asarray(p_world_pelvis, dtype=float)
        k_new = len(p_world_pelvis)
        self._clear_violations()
        for tube in self.tubes[k_new:]:
            tube.remove()
        del self.tubes[k_new:]
        self._p = p_world_pelvis
        scene = self.api.scene
        keep = simplify_polylines(p_world_pelvis, CURVE_TOL_M)  # (K, N) all curves at once
        with self.api.atomic():
            for k in range(k_new):
                v, f = tube_mesh(p_world_pelvis[k, keep[k]], self.radius_m, self.sides)
                if k < len(self.tubes):
                    self.tubes[k].vertices = v  # (float32, as tube_mesh returns them)
                    self.tubes[k].faces = f.astype(np.uint32)
                    continue
                tube = scene.add_mesh_simple(
                    f"{self.prefix}/curves/{k:02d}",
                    v,
                    f,
                    color=VALID_RGB,
                    opacity=1.0,
                    material=self.material,
                    cast_shadow=False,
                    receive_shadow=False,
                )
                tube.on_click(self._clicked(k))
                self.tubes.append(tube)
        self._rgb = np.zeros((k_new, 3), dtype=np.uint8)
        self._opacity = np.full(k_new, -1.0)

    def restyle(
        self, rgb: np.ndarray, opacity: np.ndarray, violating: np.ndarray | None = None
    ) -> None:
        """Set the curves' colours (K, 3) and opacities (K,), sending only those that changed,
        and draw in red where samples violate a constraint (``violating``: (K, N); None: none)."""
        if len(rgb) != len(self.tubes):
            raise ValueError(f"restyle: {len(rgb)} colours for {len(self.tubes)} curves")
        with self.api.atomic():
            for k in np.flatnonzero(np.any(rgb != self._rgb, axis=1) | (opacity != self._opacity)):
                c = rgb[k].tolist()
                set_props(self.tubes[k], color=(c[0], c[1], c[2]), opacity=float(opacity[k]))
            self._draw_violations(violating)
        self._rgb = rgb.copy()
        self._opacity = opacity.copy()

    def _draw_violations(self, violating: np.ndarray | None) -> None:
        mask = np.zeros(self._p.shape[:2], dtype=bool) if violating is None else violating
        if np.array_equal(mask, self._violating):
            return  # unchanged: nothing to send
        self._violating = mask.copy()
        if self.violations is not None:
            self.violations.remove()
            self.violations = None
        mesh = violation_mesh(self._p, mask, 1.6 * self.radius_m, self.sides)
        if mesh is not None:
            self.violations = self.api.scene.add_mesh_simple(
                f"{self.prefix}/violations",
                *mesh,
                color=VIOLATION_RGB,
                material=self.material,
                cast_shadow=False,
                receive_shadow=False,
            )

    def clear(self) -> None:
        """Remove every node of the fan."""
        for tube in self.tubes:
            tube.remove()
        self.tubes = []
        self._clear_violations()

    def _clear_violations(self) -> None:
        """Remove the red violation stretches (the next restyle draws them anew)."""
        if self.violations is not None:
            self.violations.remove()
            self.violations = None
        self._violating = np.zeros((0, 0), dtype=bool)


__all__ = [
    "CHOSEN_RGB",
    "INVALID_RGB",
    "SAMPLE_FAILED_RGB",
    "SAMPLE_RGB",
    "SAMPLE_STRUCK_RGB",
    "SELECTED_RGB",
    "STRUCK_RGB",
    "TOLERANCE_NAMES",
    "VALID_RGB",
    "VIOLATION_RGB",
    "Fan",
    "FanCounts",
    "FanView",
    "default_keep_out_box",
    "fan_styles",
    "sample_styles",
    "tolerance_index",
    "tube_mesh",
    "violation_mesh",
    "violation_segments",
]
