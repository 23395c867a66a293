"""A strategy fan: the pelvis curves of an episode's candidates, their validity and the
test-time constraints that strike some out, as data (:class:`Fan`) and as viser nodes
(:class:`FanView`).

The body samples of the fan are stacked once per episode (:func:`ambit_lab.planner.body_samples`),
so a constraint edit refilters with one vectorised check (:meth:`Fan.constraint_mask`) and a
redraw only changes node colours and opacities, never geometry.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import viser

from ambit_lab.control.strategy import Strategy
from ambit_lab.control.tolerance import TOLERANCE_NAMES, tolerance_column
from ambit_lab.oracle.candidates import FAMILIES
from ambit_lab.oracle.episode import EpisodeResult
from ambit_lab.planner import BodySamples, ConstraintSet, PelvisKeepOutBox, body_samples

#: Tolerance names, in the order of ``EpisodeResult.valid``'s columns.


VALID_RGB = (40, 170, 80)  # valid at the chosen tolerance
INVALID_RGB = (230, 130, 40)  # executed, but not valid at the chosen tolerance
STRUCK_RGB = (150, 150, 150)  # violates a test-time constraint (struck out)
VIOLATION_RGB = (220, 20, 30)  # the samples where a struck-out curve violates
SELECTED_RGB = (30, 110, 255)  # the selected candidate


tolerance_index = tolerance_column  # the workbench's name for it


class FanCounts(NamedTuple):
    """Counts of a fan at one tolerance under a constraint set.

    Attributes:
        total: candidates K.
        valid: candidates valid at the tolerance.
        modes: dedup representatives among the valid candidates (the episode's mode count).
        surviving: valid candidates that satisfy every constraint.
        surviving_modes: representatives among the surviving candidates.
        struck_out: candidates (valid or not) that violate a constraint.
    """

    total: int
    valid: int
    modes: int
    surviving: int
    surviving_modes: int
    struck_out: int

    def markdown(self, tolerance: str, n_constraints: int) -> str:
        """One line for the GUI; ``survive: N`` is the number a constraint edit changes."""
        line = f"**{self.valid} valid / {self.total}** at {tolerance}, **{self.modes} modes**"
        if n_constraints:
            line += (
                f"  \nconstraints ({n_constraints}): **survive: {self.surviving}** valid, "
                f"{self.surviving_modes} modes; {self.struck_out} struck out"
            )
        else:
            line += f"  \nno constraints: **survive: {self.surviving}**"
        return line


@dataclass(frozen=True, eq=False)
class Fan:
    """The candidates of one episode as a fan (K candidates, N strategy samples).

    Attributes:
        strategies: the K candidate strategies.
        samples: their stacked body samples (pelvis (K, N, 3) [m], rotations, waist [rad]).
        valid: (K, 3) validity per tolerance (strict, mild, loose).
        representatives: (3, K) dedup representatives per tolerance.
        family: (K,) candidate family names.
        family_index: (K,) index within the family.
    """

    strategies: tuple[Strategy, ...]
    samples: BodySamples
    valid: np.ndarray
    representatives: np.ndarray
    family: tuple[str, ...]
    family_index: np.ndarray

    @classmethod
    def from_episode(cls, ep: EpisodeResult) -> Fan:
        """The fan of an oracle episode (its body samples stacked once)."""
        strategies = tuple(ep.strategy(k) for k in range(ep.n_candidates))
        return cls(
            strategies=strategies,
            samples=body_samples(strategies),
            valid=np.asarray(ep.valid, dtype=bool),
            representatives=np.asarray(ep.representatives, dtype=bool),
            family=tuple(FAMILIES[int(f)] for f in ep.family),
            family_index=np.asarray(ep.family_index, dtype=int),
        )

    def __len__(self) -> int:
        return len(self.strategies)

    @property
    def p_world_pelvis(self) -> np.ndarray:
        """Pelvis positions (K, N, 3) [m]."""
        return self.samples.p_world_pelvis

    def label(self, k: int) -> str:
        """Short name of candidate k, e.g. ``"07 warp 3"``."""
        return f"{k:02d} {self.family[k]} {int(self.family_index[k])}"

    def constraint_mask(self, constraints: ConstraintSet) -> np.ndarray:
        """Mask (K,) of the candidates that satisfy every constraint (vectorised check on the
        precomputed samples; equals ``constraints.filter(self.strategies)``)."""
        if not len(constraints):
            return np.ones(len(self), dtype=bool)
        return constraints.check_samples(*self.samples)

    def violating_samples(self, constraints: ConstraintSet) -> np.ndarray:
        """Mask (K, N) of the samples at which some constraint is violated (each sample
        checked on its own)."""
        K, N = self.p_world_pelvis.shape[:2]
        if not len(constraints):
            return np.zeros((K, N), dtype=bool)
        p, R, w = self.samples
        ok = constraints.check_samples(
            p.reshape(K * N, 1, 3), R.reshape(K * N, 1, 3, 3), w.reshape(K * N, 1, 2)
        )
        return ~ok.reshape(K, N)

    def counts(self, tolerance: str, mask: np.ndarray) -> FanCounts:
        """Counts at ``tolerance`` with ``mask`` (K,) the constraint mask."""
        i = tolerance_index(tolerance)
        valid = self.valid[:, i]
        reps = self.representatives[i]
        return FanCounts(
            total=len(self),
            valid=int(valid.sum()),
            modes=int(reps.sum()),
            surviving=int((valid & mask).sum()),
            surviving_modes=int((reps & mask).sum()),
            struck_out=int((~mask).sum()),
        )


def default_keep_out_box(fan: Fan, tolerance: str = "mild") -> PelvisKeepOutBox:
    """A keep-out box in front of the pelvis that cuts across the fan: its back face sits at the
    median forward excursion of the valid curves (of all curves if none is valid), so roughly
    the forward-leaning half is struck out. Rounded to 1 mm (GUI fields show it exactly)."""
    p = fan.p_world_pelvis  # (K, N, 3)
    valid = fan.valid[:, tolerance_index(tolerance)]
    sel = p[valid] if valid.any() else p
    x_max = sel[..., 0].max(axis=1)  # (K',) forward excursion of each curve [m]
    x_back = float(np.median(x_max)) - 1e-3
    size = (0.3, 0.6, 0.6)
    z_mid = float(np.median(sel[:, 0, 2]))
    center = (round(x_back + 0.5 * size[0], 3), round(float(np.median(sel[:, 0, 1])), 3))
    return PelvisKeepOutBox(center_m=(*center, round(z_mid, 3)), size_m=size, yaw_deg=0.0)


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
    keep = [0]
    for i in range(1, len(p)):
        if np.linalg.norm(p[i] - p[keep[-1]]) > 5e-4:
            keep.append(i)
    p = p[keep]
    if len(p) == 1:  # a curve that does not move: a short stub
        p = np.stack([p[0], p[0] + np.array([0.0, 0.0, 1e-3])])
    tangent = np.gradient(p, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True) + 1e-12
    ref = np.where(np.abs(tangent[:, 2:3]) < 0.9, [[0.0, 0.0, 1.0]], [[1.0, 0.0, 0.0]])
    n1 = np.cross(tangent, ref)
    n1 /= np.linalg.norm(n1, axis=1, keepdims=True)
    n2 = np.cross(tangent, n1)
    a = 2.0 * math.pi * np.arange(sides) / sides
    ring = np.cos(a)[None, :, None] * n1[:, None] + np.sin(a)[None, :, None] * n2[:, None]
    verts = (p[:, None, :] + radius_m * ring).reshape(-1, 3)
    ring0 = np.arange(len(p) - 1)[:, None] * sides  # (M-1, 1) first vertex of each ring
    j = np.arange(sides)[None, :]
    a0, a1 = ring0 + j, ring0 + (j + 1) % sides
    b0, b1 = a0 + sides, a1 + sides
    faces = np.concatenate(
        [np.stack([a0, a1, b1], -1).reshape(-1, 3), np.stack([a0, b1, b0], -1).reshape(-1, 3)]
    )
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


def violation_segments(p_world_pelvis: np.ndarray, violating: np.ndarray) -> np.ndarray:
    """Line segments (S, 2, 3) [m] between consecutive samples of which at least one violates
    a constraint (``violating``: (K, N) mask)."""
    seg = violating[:, 1:] | violating[:, :-1]  # (K, N-1)
    k, n = np.nonzero(seg)
    return np.stack([p_world_pelvis[k, n], p_world_pelvis[k, n + 1]], axis=1)


class FanView:
    """A fan in a viser scene: one clickable tube per candidate under ``prefix`` and one
    line-segment node for the violating samples.

    Args:
        api: the server or one client (a per-client scene).
        prefix: scene-tree prefix.
        radius_m: tube radius [m].
    """

    def __init__(
        self,
        api: viser.ViserServer | viser.ClientHandle,
        prefix: str = "/fan",
        radius_m: float = 0.0025,
    ) -> None:
        self.api = api
        self.prefix = prefix.rstrip("/")
        self.radius_m = radius_m
        self.tubes: list[viser.MeshHandle] = []
        self.violations: viser.LineSegmentsHandle | None = None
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
        self.clear()
        scene = self.api.scene
        with self.api.atomic():
            for k in range(len(fan)):
                v, f = tube_mesh(fan.p_world_pelvis[k], self.radius_m)
                tube = scene.add_mesh_simple(
                    f"{self.prefix}/curves/{k:02d}", v, f, color=VALID_RGB, opacity=1.0
                )
                tube.on_click(self._clicked(k))
                self.tubes.append(tube)
        self._rgb = np.zeros((len(fan), 3), dtype=np.uint8)
        self._opacity = np.full(len(fan), -1.0)

    def restyle(
        self, rgb: np.ndarray, opacity: np.ndarray, violation_segs: np.ndarray | None = None
    ) -> None:
        """Set the curves' colours (K, 3) and opacities (K,), sending only those that changed,
        and draw the violating segments (S, 2, 3) [m] in red."""
        scene = self.api.scene
        with self.api.atomic():
            for k, tube in enumerate(self.tubes):
                if not np.array_equal(rgb[k], self._rgb[k]):
                    tube.color = (int(rgb[k, 0]), int(rgb[k, 1]), int(rgb[k, 2]))
                if opacity[k] != self._opacity[k]:
                    tube.opacity = float(opacity[k])
            if violation_segs is not None and len(violation_segs):
                self.violations = scene.add_line_segments(
                    f"{self.prefix}/violations",
                    violation_segs,
                    VIOLATION_RGB,
                    thickness=2.5 * self.radius_m,
                )
            elif self.violations is not None:
                self.violations.remove()
                self.violations = None
        self._rgb = rgb.copy()
        self._opacity = opacity.copy()

    def clear(self) -> None:
        """Remove every node of the fan."""
        for tube in self.tubes:
            tube.remove()
        self.tubes = []
        if self.violations is not None:
            self.violations.remove()
            self.violations = None


__all__ = [
    "INVALID_RGB",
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
    "tolerance_index",
    "tube_mesh",
    "violation_segments",
]
