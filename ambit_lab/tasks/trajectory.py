"""Bimanual tasks: a pair of SE(3) hand trajectories relative to the initial hand poses.

Frames and conventions (one for the whole task layer):

- The world frame is the robot's initial frame on the ground: x forward, y left, z up.
- A hand's *relative pose* at time t is its displacement from its own initial pose:
  ``p_world_hand(t) = p_world_hand(0) + p_rel_m(t)`` (the offset is in world axes) and
  ``R_world_hand(t) = R_rel(t) @ R_world_hand(0)`` (the rotation offset is applied in the world
  frame). Quaternions are unit, scalar first (w, x, y, z), Hamilton product.
- Angular velocities and accelerations are in the world frame; since ``R_world_hand(0)`` is
  constant they are both the rate of ``R_rel`` and the hand's own world-frame angular velocity.

A hand trajectory is a list of waypoints joined by minimum-jerk segments (see
:mod:`ambit_lab.tasks.minjerk`); its first waypoint is the initial pose (t = 0, zero offset).

A hand may carry a *pivot* ``pivot_m`` (relative to the hand's initial position, world axes):
the hand then moves as a point of a rigid body whose reference point starts at the pivot; the
waypoint positions are the displacements of that reference point and the waypoint rotations turn
the body about it, so ``p_rel = d + (I - R_rel) pivot_m``. With the default zero pivot the waypoint
positions are the hand's own offsets. A *rigid* task (the transport arc) moves both hands with
one such body: both hands have identical waypoints, and :meth:`Task.targets_world` re-anchors the
pivots on the actual initial hand positions so that the hands' relative pose is exactly constant.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Literal, NamedTuple, get_args

import numpy as np
from numpy.typing import ArrayLike

from ambit_lab.tasks.exceptions import TaskValidationError, UnknownFamilyError
from ambit_lab.tasks.minjerk import PoseSample, minjerk_waypoints
from ambit_lab.tasks.so3 import FloatArray, quat_to_matrix

#: The five task families of the suite (paper Sec. IV-A).
FamilyName = Literal["forward_reach", "low_reach", "lateral_asym", "traversal", "transport_arc"]
FAMILY_NAMES: tuple[str, ...] = get_args(FamilyName)
#: The range every task duration lies in [s].
DURATION_RANGE_S: tuple[float, float] = (3.0, 6.0)
#: Quaternions whose norm is within this of 1 are normalised; others are refused.
QUAT_NORM_TOL = 1e-3
_START_TOL = 1e-9  # the first waypoint's offset must be zero to this [m], [-]
_TIME_TOL_S = 1e-9
_SIDES = ("left", "right")


@dataclass(frozen=True, kw_only=True)
class Waypoint:
    """One waypoint of a hand trajectory, relative to the hand's initial pose."""

    t_s: float  # arrival time [s]
    p_rel_m: tuple[float, float, float] = (0.0, 0.0, 0.0)  # position offset, world axes [m]
    quat_rel_wxyz: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)  # R_rel, world frame
    hold_s: float = 0.0  # rest at the waypoint after arriving [s]


def _readonly(a: ArrayLike, shape: tuple[int, ...], name: str) -> FloatArray:
    try:
        out = np.array(a, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise TaskValidationError(name, f"not an array of numbers ({exc})") from None
    if out.shape != shape:
        raise TaskValidationError(name, f"shape {out.shape}, expected {shape}")
    out.setflags(write=False)
    return out


class HandTrajectory:
    """Waypoints of one hand's relative pose, joined by minimum-jerk segments. Immutable.

    Attributes:
        t_s: (K,) arrival times [s], ``t_s[0] == 0``, increasing past each hold.
        p_rel_m: (K, 3) position offsets (of the pivot, see the module docstring) [m], world axes;
            ``p_rel_m[0] == 0``.
        quat_rel_wxyz: (K, 4) orientation offsets R_rel (w, x, y, z), applied in the world frame;
            ``quat_rel_wxyz[0]`` is the identity. Normalised on construction.
        hold_s: (K,) rest after each arrival [s]; defaults to zeros.
        pivot_m: (3,) pivot relative to the hand's initial position [m], world axes; default 0.

    All arrays are read-only. Raises :class:`TaskValidationError` naming ``waypoints[k].<field>``.
    """

    __slots__ = ("hold_s", "p_rel_m", "pivot_m", "quat_rel_wxyz", "t_s")
    t_s: FloatArray
    p_rel_m: FloatArray
    quat_rel_wxyz: FloatArray
    hold_s: FloatArray
    pivot_m: FloatArray

    def __init__(
        self,
        *,
        t_s: ArrayLike,
        p_rel_m: ArrayLike,
        quat_rel_wxyz: ArrayLike,
        hold_s: ArrayLike | None = None,
        pivot_m: ArrayLike | None = None,
    ) -> None:
        t = np.atleast_1d(np.array(t_s, dtype=np.float64))
        K = t.shape[0]
        if t.ndim != 1 or K < 1:
            raise TaskValidationError("waypoints", f"need a list of at least one, got {K}")
        hold = np.zeros(K) if hold_s is None else hold_s
        pivot = _readonly(np.zeros(3) if pivot_m is None else pivot_m, (3,), "pivot_m")
        arrays = {
            "t": _readonly(t, (K,), "waypoints.t"),
            "p": _readonly(p_rel_m, (K, 3), "waypoints.p"),
            "quat_wxyz": _readonly(quat_rel_wxyz, (K, 4), "waypoints.quat_wxyz"),
            "hold_s": _readonly(hold, (K,), "waypoints.hold_s"),
        }
        if not np.all(np.isfinite(pivot)):
            raise TaskValidationError("pivot_m", f"not finite: {pivot.tolist()}")
        for k in range(K):
            for key, a in arrays.items():
                if not np.all(np.isfinite(a[k])):
                    raise TaskValidationError(f"waypoints[{k}].{key}", f"not finite: {a[k]}")
        t, p, q, hold = arrays["t"], arrays["p"], arrays["quat_wxyz"], arrays["hold_s"]
        norms = np.linalg.norm(q, axis=1)
        for k in range(K):
            if abs(norms[k] - 1.0) > QUAT_NORM_TOL:
                raise TaskValidationError(
                    f"waypoints[{k}].quat_wxyz", f"not a unit quaternion (norm {norms[k]:.6g})"
                )
            if hold[k] < 0.0:
                raise TaskValidationError(f"waypoints[{k}].hold_s", f"negative: {hold[k]}")
        # Normalise only what is visibly off, so that a stored task reloads bit for bit.
        scale = np.where(np.abs(norms - 1.0) > 1e-12, norms, 1.0)
        q = _readonly(q / scale[:, None], (K, 4), "waypoints.quat_wxyz")
        if abs(t[0]) > _TIME_TOL_S:
            raise TaskValidationError(
                "waypoints[0].t", f"the first waypoint is the initial pose, at t = 0; got {t[0]}"
            )
        if np.max(np.abs(p[0])) > _START_TOL:
            raise TaskValidationError(
                "waypoints[0].p", f"the first waypoint is the initial pose, offset 0; got {p[0]}"
            )
        if abs(abs(q[0, 0]) - 1.0) > _START_TOL:
            raise TaskValidationError(
                "waypoints[0].quat_wxyz",
                f"the first waypoint is the initial pose, identity [1, 0, 0, 0]; got {q[0]}",
            )
        for k in range(1, K):
            ready_s = t[k - 1] + hold[k - 1]
            if t[k] <= ready_s + _TIME_TOL_S:
                raise TaskValidationError(
                    f"waypoints[{k}].t",
                    f"times must increase past the previous hold: {t[k]:.6g} <= "
                    f"{t[k - 1]:.6g} + hold {hold[k - 1]:.6g}",
                )
        for name, value in (
            ("t_s", t),
            ("p_rel_m", p),
            ("quat_rel_wxyz", q),
            ("hold_s", hold),
            ("pivot_m", pivot),
        ):
            object.__setattr__(self, name, value)

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError(f"HandTrajectory is immutable; cannot set {name!r}")

    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:
        """Pickle support: rebuilt through the validating constructor."""
        return (
            _hand_from_state,
            (self.t_s, self.p_rel_m, self.quat_rel_wxyz, self.hold_s, self.pivot_m),
        )

    @classmethod
    def from_waypoints(
        cls, waypoints: Sequence[Waypoint], *, pivot_m: ArrayLike | None = None
    ) -> HandTrajectory:
        """Build from a list of :class:`Waypoint`."""
        return cls(
            t_s=np.array([w.t_s for w in waypoints], dtype=np.float64),
            p_rel_m=np.array([w.p_rel_m for w in waypoints], dtype=np.float64).reshape(-1, 3),
            quat_rel_wxyz=np.array([w.quat_rel_wxyz for w in waypoints]).reshape(-1, 4),
            hold_s=np.array([w.hold_s for w in waypoints], dtype=np.float64),
            pivot_m=None if pivot_m is None else np.asarray(pivot_m, dtype=np.float64),
        )

    @property
    def waypoints(self) -> list[Waypoint]:
        """The waypoints as a list of :class:`Waypoint`."""
        return [
            Waypoint(
                t_s=float(self.t_s[k]),
                p_rel_m=(float(p[0]), float(p[1]), float(p[2])),
                quat_rel_wxyz=(float(q[0]), float(q[1]), float(q[2]), float(q[3])),
                hold_s=float(self.hold_s[k]),
            )
            for k, (p, q) in enumerate(zip(self.p_rel_m, self.quat_rel_wxyz, strict=True))
        ]

    @property
    def end_time_s(self) -> float:
        """Time at which the last hold ends [s] (the hand rests from then on)."""
        return float(self.t_s[-1] + self.hold_s[-1])

    def same_waypoints(self, other: HandTrajectory) -> bool:
        """Whether both trajectories have exactly the same waypoints (pivots aside)."""
        return (
            self.t_s.shape == other.t_s.shape
            and np.array_equal(self.t_s, other.t_s)
            and np.array_equal(self.p_rel_m, other.p_rel_m)
            and np.array_equal(self.quat_rel_wxyz, other.quat_rel_wxyz)
            and np.array_equal(self.hold_s, other.hold_s)
        )

    def sample(self, t_s: ArrayLike, *, pivot_m: ArrayLike | None = None) -> PoseSample:
        """The hand's relative pose and its derivatives at times ``t_s`` (N,) [s].

        Args:
            t_s: query times (N,) [s]; before 0 and after :attr:`end_time_s` the hand rests.
            pivot_m: overrides :attr:`pivot_m` (3,) [m] (used to re-anchor rigid tasks).

        Returns:
            ``p_m`` is the hand's position offset ``p_rel`` (N, 3) [m], ``quat_wxyz`` is
            ``R_rel`` (N, 4); velocities and accelerations (N, 3) in the world frame.
        """
        s = minjerk_waypoints(
            t_s,
            wp_t_s=self.t_s,
            wp_hold_s=self.hold_s,
            wp_p_m=self.p_rel_m,
            wp_quat_wxyz=self.quat_rel_wxyz,
        )
        pivot = self.pivot_m if pivot_m is None else np.asarray(pivot_m, dtype=np.float64)
        if not np.any(pivot):
            return s
        r = quat_to_matrix(s.quat_wxyz) @ pivot  # (N, 3) pivot -> hand, rotated [m]
        w_x_r = np.cross(s.omega_radps, r)
        return s._replace(
            p_m=s.p_m + pivot - r,
            v_mps=s.v_mps - w_x_r,
            a_mps2=s.a_mps2 - np.cross(s.alpha_radps2, r) - np.cross(s.omega_radps, w_x_r),
        )

    def __repr__(self) -> str:
        return (
            f"HandTrajectory(K={len(self.t_s)}, end_time_s={self.end_time_s:.3f}, "
            f"pivot_m={np.round(self.pivot_m, 4).tolist()})"
        )


class TaskSample(NamedTuple):
    """Both hands' relative poses sampled at N times (see :meth:`HandTrajectory.sample`)."""

    left: PoseSample
    right: PoseSample


def _check_pose(T: ArrayLike, name: str) -> FloatArray:
    T = np.asarray(T, dtype=np.float64)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise ValueError(f"{name}: expected a finite 4x4 homogeneous transform, got {T.shape}")
    R = T[:3, :3]
    if not np.allclose(R.T @ R, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0.0:
        raise ValueError(f"{name}: the rotation block is not a rotation matrix")
    return T


@dataclass(frozen=True, kw_only=True, eq=False)
class Task:
    """A bimanual task: two hand trajectories relative to the initial hand poses.

    Attributes:
        family: one of :data:`FAMILY_NAMES`.
        duration_s: episode length T [s], in :data:`DURATION_RANGE_S`; both trajectories end
            (last arrival plus hold) by then.
        left: the left hand's trajectory.
        right: the right hand's trajectory.
        params: the family parameters the task was built from (JSON scalars), read-only.
        rigid: both hands move as one rigid body (identical waypoints; see the module docstring).
        task_id: a name, e.g. ``"main-s0-000042"`` for episode 42 of a shard with seed 0.
        seed: the seed of the shard the task comes from, if any.
    """

    family: str
    duration_s: float
    left: HandTrajectory
    right: HandTrajectory
    params: Mapping[str, Any] = field(default_factory=dict)
    rigid: bool = False
    task_id: str = ""
    seed: int | None = None

    def __post_init__(self) -> None:
        if self.family not in FAMILY_NAMES:
            raise UnknownFamilyError(self.family, FAMILY_NAMES)
        T = self.duration_s
        if (
            isinstance(T, bool)
            or not isinstance(T, int | float | np.floating)
            or not math.isfinite(T)
        ):
            raise TaskValidationError("duration_s", f"not a finite number: {T!r}")
        lo, hi = DURATION_RANGE_S
        if not lo <= T <= hi:
            raise TaskValidationError("duration_s", f"{T} s is outside [{lo}, {hi}] s")
        object.__setattr__(self, "duration_s", float(T))
        for side in _SIDES:
            hand: HandTrajectory = getattr(self, side)
            if hand.end_time_s > T + _TIME_TOL_S:
                k = len(hand.t_s) - 1
                raise TaskValidationError(
                    f"{side}.waypoints[{k}].t",
                    f"beyond the duration: {hand.t_s[k]:.6g} + hold {hand.hold_s[k]:.6g} s "
                    f"> duration_s {T:.6g} s",
                )
        if self.rigid and not self.left.same_waypoints(self.right):
            raise TaskValidationError(
                "right.waypoints", "a rigid task needs the same waypoints for both hands"
            )
        for key, value in self.params.items():
            if not isinstance(value, str | bool | int | float):
                raise TaskValidationError(f"params.{key}", f"not a JSON scalar: {value!r}")
        object.__setattr__(self, "params", MappingProxyType(dict(self.params)))

    def __reduce__(self) -> tuple[Any, tuple[dict[str, Any]]]:
        """Pickle support (process pools, Ray): ``params`` is a read-only mapping proxy."""
        state = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        state["params"] = dict(self.params)
        return (_task_from_state, (state,))

    def sample(self, t_s: ArrayLike) -> TaskSample:
        """Both hands' relative poses at times ``t_s`` (N,) [s], with the stored pivots."""
        return TaskSample(left=self.left.sample(t_s), right=self.right.sample(t_s))

    def control_times_s(self, dt_s: float) -> FloatArray:
        """Times 0, dt, 2 dt, ... up to and including ``duration_s`` (if on the grid) [s]."""
        n = math.floor(self.duration_s / dt_s + 1e-9) + 1
        return np.arange(n, dtype=np.float64) * dt_s

    def targets_world(
        self, T_world_left0: ArrayLike, T_world_right0: ArrayLike, t_s: ArrayLike
    ) -> tuple[FloatArray, FloatArray]:
        """World target poses of both hands at times ``t_s`` (N,) [s].

        Args:
            T_world_left0: (4, 4) initial pose of the left hand in the world frame.
            T_world_right0: (4, 4) initial pose of the right hand in the world frame.
            t_s: query times (N,) [s].

        Returns:
            ``(T_world_left, T_world_right)``, each (N, 4, 4). For a rigid task the common pivot
            is the mean of the two hands' pivots placed on the actual initial positions, so the
            hands' relative pose is constant whatever their initial separation.
        """
        T0 = {
            "left": _check_pose(T_world_left0, "T_world_left0"),
            "right": _check_pose(T_world_right0, "T_world_right0"),
        }
        pivots: dict[str, FloatArray | None] = {"left": None, "right": None}
        if self.rigid:
            c_world = 0.5 * sum(
                T0[s][:3, 3] + getattr(self, s).pivot_m for s in _SIDES
            )  # (3,) common pivot [m]
            pivots = {s: c_world - T0[s][:3, 3] for s in _SIDES}
        out = []
        for side in _SIDES:
            s = getattr(self, side).sample(t_s, pivot_m=pivots[side])
            T = np.zeros((len(s.p_m), 4, 4))
            T[:, :3, :3] = quat_to_matrix(s.quat_wxyz) @ T0[side][:3, :3]
            T[:, :3, 3] = T0[side][:3, 3] + s.p_m
            T[:, 3, 3] = 1.0
            out.append(T)
        return out[0], out[1]

    def __repr__(self) -> str:
        return (
            f"Task(family={self.family!r}, duration_s={self.duration_s:.3f}, "
            f"task_id={self.task_id!r}, rigid={self.rigid}, left={self.left!r}, "
            f"right={self.right!r})"
        )


def _task_from_state(state: dict[str, Any]) -> Task:
    return Task(**state)


def _hand_from_state(
    t_s: Any, p_rel_m: Any, quat_rel_wxyz: Any, hold_s: Any, pivot_m: Any
) -> HandTrajectory:
    return HandTrajectory(
        t_s=t_s, p_rel_m=p_rel_m, quat_rel_wxyz=quat_rel_wxyz, hold_s=hold_s, pivot_m=pivot_m
    )
