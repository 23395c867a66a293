"""A strategy fan as data: the candidates of an episode, their body samples stacked once, their
validity per tolerance, and the test-time constraints that strike some out (counts, masks,
survivors). The drawing lives in :mod:`ambit_lab.viz.fan`.

The body samples of the fan are stacked once per episode (:func:`ambit_lab.planner.body_samples`),
so a constraint edit refilters with one vectorised check (:meth:`Fan.constraint_mask`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ambit_lab.control.strategy import Strategy
from ambit_lab.control.tolerance import TOLERANCE_NAMES, tolerance_column
from ambit_lab.oracle.candidates import FAMILIES
from ambit_lab.oracle.episode import EpisodeResult
from ambit_lab.planner.constraints import ConstraintSet, PelvisKeepOutBox
from ambit_lab.planner.samples import BodySamples, body_samples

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


def violation_segments(p_world_pelvis: np.ndarray, violating: np.ndarray) -> np.ndarray:
    """Line segments (S, 2, 3) [m] between consecutive samples of which at least one violates
    a constraint (``violating``: (K, N) mask)."""
    seg = violating[:, 1:] | violating[:, :-1]  # (K, N-1)
    k, n = np.nonzero(seg)
    return np.stack([p_world_pelvis[k, n], p_world_pelvis[k, n + 1]], axis=1)


__all__ = [
    "TOLERANCE_NAMES",
    "Fan",
    "FanCounts",
    "default_keep_out_box",
    "tolerance_index",
    "violation_segments",
]
