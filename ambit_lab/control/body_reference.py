"""Body references: what the pelvis and the waist should do, queried one control step at a time.

A body reference answers :meth:`BodyReference.at` with the pelvis pose, the waist angles and
their rates at a time. The simulation asks for the current step's state (soft mode) or the next
step's (hard and arms-only modes), so the reference may be replaced between any two steps: a
plan, a hold (home, or the frozen body), or a blend from one reference into another.
"""

from __future__ import annotations

import math
from typing import Protocol, runtime_checkable

import numpy as np
import pinocchio as pin

from ambit_lab.control.strategy import BodyRef, Strategy
from ambit_lab.control.wbik import BodyState

_ON_GRID_TOL = 1e-7  # a time this close (in steps) to a grid point reads the cached sample


@runtime_checkable
class BodyReference(Protocol):
    """Anything that gives the body state at a time [s]."""

    def at(self, t_s: float) -> BodyState:
        """Pelvis pose (4, 4), waist (2,) [rad], pelvis twist (6,) and waist rates (2,) at t."""
        ...


class HoldReference:
    """A constant body state with zero velocities (home, or the body frozen where it is)."""

    def __init__(self, state: BodyState) -> None:
        self.state = BodyState(
            state.T_world_pelvis.copy(), state.waist_rad.copy(), np.zeros(6), np.zeros(2)
        )

    def at(self, t_s: float) -> BodyState:
        return self.state

    def __repr__(self) -> str:
        p = self.state.T_world_pelvis[:3, 3]
        return f"HoldReference(p_world_pelvis_m={np.round(p, 4).tolist()})"


class PlanReference:
    """A strategy (a body plan) sampled on the control grid ``k * dt_s`` once, read by step.

    Times on the grid read the cached samples (exactly the values of ``strategy.sample`` at those
    times); other times sample the strategy directly. Past the plan's end it holds its last state.
    ``t_start_s`` (default 0) is where the cached grid begins: a plan that starts at a replan
    time, or a pass over its next second, caches only the steps it will be asked for.
    """

    def __init__(
        self,
        strategy: Strategy,
        dt_s: float,
        t_end_s: float | None = None,
        t_start_s: float = 0.0,
    ) -> None:
        self.strategy = strategy
        self.dt_s = dt_s
        t_end = strategy.t_s[-1] if t_end_s is None else t_end_s
        n = math.floor(t_end / dt_s + 1e-9) + 2
        self._i0 = max(0, min(math.floor(t_start_s / dt_s + 1e-9), n - 1))
        self._grid: BodyRef = strategy.sample(dt_s * np.arange(self._i0, n))

    def at(self, t_s: float) -> BodyState:
        k = t_s / self.dt_s
        i = round(k)
        if abs(k - i) < _ON_GRID_TOL and 0 <= i - self._i0 < len(self._grid.waist_rad):
            g, i = self._grid, i - self._i0
        else:
            g, i = self.strategy.sample(np.array([t_s])), 0
        return BodyState(g.T_world_pelvis[i], g.waist_rad[i], g.twist_world[i], g.waist_radps[i])

    def __repr__(self) -> str:
        return f"PlanReference({self.strategy!r}, dt_s={self.dt_s})"


def smoothstep(u: float) -> tuple[float, float]:
    """``s = 3u^2 - 2u^3`` on [0, 1] (clamped outside) and ``ds/du``: C1 at both ends."""
    if u <= 0.0:
        return 0.0, 0.0
    if u >= 1.0:
        return 1.0, 0.0
    return u * u * (3.0 - 2.0 * u), 6.0 * u * (1.0 - u)


class BlendReference:
    """``first`` until ``t_start_s``, then a smooth blend over ``duration_s`` into ``second``.

    Pose: ``p = p_a + s (p_b - p_a)``, ``R = exp(s log(R_b R_a^T)) R_a``, waist linear in s,
    with ``s`` a smoothstep of the elapsed share; rates blend the same way plus ``ds/dt`` times
    the difference. Both ends are exact (``s = 0``: the first; ``s = 1``: the second) and the
    reference is continuous in pose and velocity at both.
    """

    def __init__(
        self,
        first: BodyReference,
        second: BodyReference,
        t_start_s: float,
        duration_s: float = 0.3,
    ) -> None:
        if duration_s <= 0.0:
            raise ValueError(f"BlendReference: duration_s must be positive, got {duration_s}")
        self.first, self.second = first, second
        self.t_start_s, self.duration_s = t_start_s, duration_s

    def at(self, t_s: float) -> BodyState:
        if t_s <= self.t_start_s:
            return self.first.at(t_s)
        if t_s >= self.t_start_s + self.duration_s:
            return self.second.at(t_s)
        a, b = self.first.at(t_s), self.second.at(t_s)
        s, ds_du = smoothstep((t_s - self.t_start_s) / self.duration_s)
        ds = ds_du / self.duration_s  # [1/s]
        Ra, Rb = a.T_world_pelvis[:3, :3], b.T_world_pelvis[:3, :3]
        dp = b.T_world_pelvis[:3, 3] - a.T_world_pelvis[:3, 3]
        dr = pin.log3(Rb @ Ra.T)
        T = np.eye(4)
        T[:3, :3] = pin.exp3(s * dr) @ Ra
        T[:3, 3] = a.T_world_pelvis[:3, 3] + s * dp
        twist = (1.0 - s) * a.twist_world + s * b.twist_world
        twist[:3] += ds * dp
        twist[3:] += ds * dr
        waist = a.waist_rad + s * (b.waist_rad - a.waist_rad)
        waist_rate = (
            (1.0 - s) * a.waist_radps + s * b.waist_radps + ds * (b.waist_rad - a.waist_rad)
        )
        return BodyState(T, waist, twist, waist_rate)

    def __repr__(self) -> str:
        return (
            f"BlendReference({self.first!r} -> {self.second!r}, t_start_s={self.t_start_s}, "
            f"duration_s={self.duration_s})"
        )
