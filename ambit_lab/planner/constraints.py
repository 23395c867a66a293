"""Test-time constraints on strategies (paper Sec. IV-C and E3, DESIGN "Planner").

Each constraint has a strategy-space check, a soft penalty and, where the constraint can be
written as linear bounds, QP bounds for the reactive baseline B1. Checks are vectorised over a
fan of K strategies with N samples each (see :mod:`ambit_lab.planner.samples`): pelvis positions
(K, N, 3) [m], pelvis rotations (K, N, 3, 3) or rotation vectors (K, N, 3) [rad] of
``R_world_pelvis``, waist angles (K, N, 2) [rad], all in the world frame. A strategy is checked at
its own 50 ms samples; nothing is checked between them.

The five kinds (paper E3):

- :class:`PelvisKeepOutBox`: no pelvis sample strictly inside a box (optionally yawed).
- :class:`TorsoObstacle`: pelvis height capped, ``z <= z_max_m``.
- :class:`WaistRange`: waist angles within ``[lo_rad, hi_rad]`` per joint.
- :class:`ForbiddenLean`: the pelvis may not lean more than ``max_deg`` toward a horizontal world
  direction ``u``. The lean angle is the tilt of the pelvis z-axis ``z_p`` in the vertical
  plane that holds ``u``: ``atan2(u . z_p, e_z . z_p)``; it is the pitch of the pelvis for
  ``u`` = forward, whatever its roll. For an upright pelvis (``e_z . z_p > 0``) the allowed set
  is the half-space ``n . z_p <= 0`` of pelvis z-axis directions, ``n = cos(a) u - sin(a) e_z``,
  ``a = max_deg``: the paper's "forbidden lean half-space". Leaning away from ``u`` is free.
- :class:`WristPayload`: a mass on one or both wrists. It has no strategy-space check (``check``
  is always True); it changes the executed model (``changes_model``), and verification adds a
  quasi-static CoM check.
"""

from __future__ import annotations

import dataclasses
import json
import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any, ClassVar, Literal, NamedTuple

import numpy as np

from ambit_lab.control.strategy import Strategy
from ambit_lab.planner.exceptions import ConstraintError, UnknownConstraintError
from ambit_lab.planner.samples import as_rotations, body_samples

#: Quantities a :class:`LinearBound` can act on, all absolute and in the world frame: the pelvis
#: position (3,) [m], the pelvis z-axis (3,) [unit vector], the waist angles (2,) [rad].
BoundQuantity = Literal["p_world_pelvis", "z_world_pelvis", "waist_rad"]
WristSide = Literal["left", "right", "both"]
WRIST_SIDES: tuple[str, ...] = ("left", "right", "both")


class LinearBound(NamedTuple):
    """A linear inequality ``a . x <= b`` on one body quantity, to hold at every time.

    Attributes:
        quantity: the quantity ``x`` (see :data:`BoundQuantity`).
        a: coefficients, (3,) or (2,) like ``x``.
        b: bound, in the unit of ``x`` [m], [1] or [rad].
    """

    quantity: BoundQuantity
    a: np.ndarray
    b: float


def _vector(field: str, value: Any, n: int) -> tuple[float, ...]:
    """``value`` as ``n`` finite floats, or a :class:`ConstraintError` naming ``field``."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ConstraintError(field, f"expected {n} numbers; got {value!r}") from None
    if a.shape != (n,):
        raise ConstraintError(field, f"expected {n} numbers; got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ConstraintError(field, f"must be finite; got {a.tolist()}")
    return tuple(float(x) for x in a)


def _scalar(field: str, value: Any) -> float:
    """``value`` as one finite float, or a :class:`ConstraintError` naming ``field``."""
    if isinstance(value, bool):
        raise ConstraintError(field, f"expected a number; got {value!r}")
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ConstraintError(field, f"expected a number; got {value!r}") from None
    if not math.isfinite(x):
        raise ConstraintError(field, f"must be finite; got {x}")
    return x


class Constraint(ABC):
    """A test-time constraint on strategies: check, soft penalty, QP bounds, JSON form.

    Subclasses implement :meth:`violation_samples`; a strategy satisfies the constraint when its
    violation is zero.
    """

    type_name: ClassVar[str]
    #: True when the constraint changes the executed model instead of the strategy space.
    changes_model: ClassVar[bool] = False

    @abstractmethod
    def violation_samples(
        self, p_world_pelvis: np.ndarray, R_world_pelvis: np.ndarray, waist_rad: np.ndarray
    ) -> np.ndarray:
        """Soft penalty (K,) >= 0 of K strategies, zero where satisfied.

        Args:
            p_world_pelvis: pelvis positions (K, N, 3) [m].
            R_world_pelvis: pelvis rotations (K, N, 3, 3), or rotation vectors (K, N, 3) [rad].
            waist_rad: waist angles (K, N, 2) [rad].

        Returns:
            The worst violation over the N samples per strategy, in the constraint's unit
            ([m] or [rad]).
        """

    def check_samples(
        self, p_world_pelvis: np.ndarray, R_world_pelvis: np.ndarray, waist_rad: np.ndarray
    ) -> np.ndarray:
        """Mask (K,) of the strategies that satisfy the constraint (arguments as
        :meth:`violation_samples`)."""
        return self.violation_samples(p_world_pelvis, R_world_pelvis, waist_rad) <= 0.0

    def check(self, strategy: Strategy) -> bool:
        """True if ``strategy`` satisfies the constraint at all its samples."""
        return self.violation(strategy) <= 0.0

    def violation(self, strategy: Strategy) -> float:
        """Soft penalty >= 0 of one strategy ([m] or [rad]); zero when satisfied."""
        return float(self.violation_samples(*body_samples([strategy]))[0])

    def qp_bounds(
        self, p_world_pelvis_ref_m: np.ndarray | None = None
    ) -> tuple[LinearBound, ...] | None:
        """The constraint as linear bounds for a QP, or None where it is not expressible.

        Args:
            p_world_pelvis_ref_m: a reference pelvis position (3,) [m] (e.g. home), used only
                where the bounds depend on which side of an obstacle the body starts.
        """
        return None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form with a ``"type"`` field (see :func:`constraint_from_dict`)."""
        fields = dataclasses.asdict(self)  # type: ignore[call-overload]
        return {"type": self.type_name, **{k: _jsonable(v) for k, v in fields.items()}}


def _jsonable(v: Any) -> Any:
    return list(v) if isinstance(v, tuple) else v


@dataclasses.dataclass(frozen=True, kw_only=True)
class PelvisKeepOutBox(Constraint):
    """No pelvis sample may lie strictly inside a box (paper E3: a keep-out region in front).

    Attributes:
        center_m: box centre (3,) [m], world frame.
        size_m: edge lengths (3,) [m] > 0 along the box axes.
        yaw_deg: rotation of the box about the world z-axis [deg].

    The violation is the largest penetration depth [m]: how far the deepest sample would have
    to move to leave the box.
    """

    type_name: ClassVar[str] = "pelvis_keep_out_box"

    center_m: tuple[float, ...]
    size_m: tuple[float, ...]
    yaw_deg: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "center_m", _vector("center_m", self.center_m, 3))
        size = _vector("size_m", self.size_m, 3)
        if min(size) <= 0.0:
            raise ConstraintError("size_m", f"every edge must be > 0 m; got {list(size)}")
        object.__setattr__(self, "size_m", size)
        object.__setattr__(self, "yaw_deg", _scalar("yaw_deg", self.yaw_deg))

    def _axes(self) -> np.ndarray:
        """Box axes (3, 3) as rows, in the world frame."""
        c, s = math.cos(math.radians(self.yaw_deg)), math.sin(math.radians(self.yaw_deg))
        return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])

    def violation_samples(
        self, p_world_pelvis: np.ndarray, R_world_pelvis: np.ndarray, waist_rad: np.ndarray
    ) -> np.ndarray:
        d = np.asarray(p_world_pelvis) - np.asarray(self.center_m)  # (K, N, 3) [m], world axes
        hx, hy, hz = (0.5 * e for e in self.size_m)
        dx, dy = d[..., 0], d[..., 1]
        if self.yaw_deg != 0.0:  # into the box axes
            c, s = math.cos(math.radians(self.yaw_deg)), math.sin(math.radians(self.yaw_deg))
            dx, dy = c * dx + s * dy, c * dy - s * dx
        depth = np.minimum(np.minimum(hx - np.abs(dx), hy - np.abs(dy)), hz - np.abs(d[..., 2]))
        return np.maximum(depth.max(axis=-1), 0.0)  # largest penetration depth [m]

    def qp_bounds(
        self, p_world_pelvis_ref_m: np.ndarray | None = None
    ) -> tuple[LinearBound, ...] | None:
        """The half-space beyond the box face that the reference position is farthest outside
        of: a convex part of the free space that holds the reference. None without a
        reference, or when the reference is inside the box."""
        if p_world_pelvis_ref_m is None:
            return None
        axes = self._axes()
        d = axes @ (np.asarray(p_world_pelvis_ref_m, dtype=float) - np.asarray(self.center_m))
        half = 0.5 * np.asarray(self.size_m)
        gap = np.concatenate([d - half, -d - half])  # (6,) distance outside each face [m]
        i = int(np.argmax(gap))
        if gap[i] <= 0.0:
            return None
        n = axes[i % 3] * (1.0 if i < 3 else -1.0)  # outward normal of that face
        b = float(n @ np.asarray(self.center_m) + half[i % 3])
        return (LinearBound("p_world_pelvis", -n, -b),)  # n . p >= n . c + h


@dataclasses.dataclass(frozen=True, kw_only=True)
class TorsoObstacle(Constraint):
    """An obstacle above the torso: the pelvis height is capped, ``z <= z_max_m`` at every
    sample. The violation is the largest excess height [m].

    Attributes:
        z_max_m: highest allowed pelvis height [m], world frame.
    """

    type_name: ClassVar[str] = "torso_obstacle"

    z_max_m: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "z_max_m", _scalar("z_max_m", self.z_max_m))

    def violation_samples(
        self, p_world_pelvis: np.ndarray, R_world_pelvis: np.ndarray, waist_rad: np.ndarray
    ) -> np.ndarray:
        z = np.asarray(p_world_pelvis)[..., 2]  # (K, N) [m]
        return np.maximum(z.max(axis=-1) - self.z_max_m, 0.0)

    def qp_bounds(
        self, p_world_pelvis_ref_m: np.ndarray | None = None
    ) -> tuple[LinearBound, ...] | None:
        """One bound: pelvis z <= z_max_m."""
        return (LinearBound("p_world_pelvis", np.array([0.0, 0.0, 1.0]), self.z_max_m),)


@dataclasses.dataclass(frozen=True, kw_only=True)
class WaistRange(Constraint):
    """A reduced waist range: each waist angle within ``[lo_rad, hi_rad]`` at every sample. The
    violation is the largest excursion beyond a limit [rad].

    Attributes:
        lo_rad: lower limits (2,) [rad], in the strategy's waist order.
        hi_rad: upper limits (2,) [rad], ``lo_rad <= hi_rad``.
    """

    type_name: ClassVar[str] = "waist_range"

    lo_rad: tuple[float, ...]
    hi_rad: tuple[float, ...]

    def __post_init__(self) -> None:
        lo = _vector("lo_rad", self.lo_rad, 2)
        hi = _vector("hi_rad", self.hi_rad, 2)
        bad = [i for i in range(2) if lo[i] > hi[i]]
        if bad:
            raise ConstraintError(
                "lo_rad", f"must be <= hi_rad; joint(s) {bad}: lo {list(lo)} > hi {list(hi)}"
            )
        object.__setattr__(self, "lo_rad", lo)
        object.__setattr__(self, "hi_rad", hi)

    def violation_samples(
        self, p_world_pelvis: np.ndarray, R_world_pelvis: np.ndarray, waist_rad: np.ndarray
    ) -> np.ndarray:
        w = np.asarray(waist_rad)  # (K, N, 2) [rad]
        excess = np.maximum(np.asarray(self.lo_rad) - w, w - np.asarray(self.hi_rad))
        return np.maximum(excess.max(axis=(-2, -1)), 0.0)

    def qp_bounds(
        self, p_world_pelvis_ref_m: np.ndarray | None = None
    ) -> tuple[LinearBound, ...] | None:
        """Four bounds: ``w_j <= hi_j`` and ``-w_j <= -lo_j`` per joint."""
        eye = np.eye(2)
        return tuple(LinearBound("waist_rad", eye[j], self.hi_rad[j]) for j in range(2)) + tuple(
            LinearBound("waist_rad", -eye[j], -self.lo_rad[j]) for j in range(2)
        )


@dataclasses.dataclass(frozen=True, kw_only=True)
class ForbiddenLean(Constraint):
    """The pelvis may not lean more than ``max_deg`` toward a horizontal world direction.

    The lean angle toward the unit direction ``u`` is ``atan2(u . z_p, e_z . z_p)`` for the
    pelvis z-axis ``z_p`` (world frame): the pelvis pitch for ``u`` = forward, independent of
    roll. The allowed set is the half-space ``n . z_p <= 0``, ``n = cos(a) u - sin(a) e_z``. The
    violation is the largest excess lean [rad].

    Attributes:
        max_deg: largest allowed lean toward ``u`` [deg], in (-90, 90); 0 forbids any lean
            toward ``u`` past upright.
        direction_xy: the direction ``u`` (2,) in the world xy plane, normalised on
            construction; default +x (forward at home).
    """

    type_name: ClassVar[str] = "forbidden_lean"

    max_deg: float
    direction_xy: tuple[float, ...] = (1.0, 0.0)

    def __post_init__(self) -> None:
        a = _scalar("max_deg", self.max_deg)
        if not -90.0 < a < 90.0:
            raise ConstraintError("max_deg", f"must lie in (-90, 90) deg; got {a}")
        u = np.asarray(_vector("direction_xy", self.direction_xy, 2))
        norm = float(np.linalg.norm(u))
        if norm < 1e-9:
            raise ConstraintError("direction_xy", f"must be non-zero; got {u.tolist()}")
        object.__setattr__(self, "max_deg", a)
        object.__setattr__(self, "direction_xy", tuple(float(x) for x in u / norm))

    def lean_rad(self, R_world_pelvis: np.ndarray) -> np.ndarray:
        """Lean angles (...) [rad] toward ``u`` of rotations (..., 3, 3) or rotvecs (..., 3)."""
        z_p = as_rotations(R_world_pelvis)[..., :, 2]  # (..., 3) pelvis z-axis in world
        ux, uy = self.direction_xy
        return np.arctan2(ux * z_p[..., 0] + uy * z_p[..., 1], z_p[..., 2])

    def violation_samples(
        self, p_world_pelvis: np.ndarray, R_world_pelvis: np.ndarray, waist_rad: np.ndarray
    ) -> np.ndarray:
        lean = self.lean_rad(R_world_pelvis)  # (K, N) [rad]
        return np.maximum(lean.max(axis=-1) - math.radians(self.max_deg), 0.0)

    def qp_bounds(
        self, p_world_pelvis_ref_m: np.ndarray | None = None
    ) -> tuple[LinearBound, ...] | None:
        """One bound on the pelvis z-axis: ``n . z_p <= 0`` (exact for an upright pelvis)."""
        a = math.radians(self.max_deg)
        ux, uy = self.direction_xy
        n = np.array([math.cos(a) * ux, math.cos(a) * uy, -math.sin(a)])
        return (LinearBound("z_world_pelvis", n, 0.0),)


@dataclasses.dataclass(frozen=True, kw_only=True)
class WristPayload(Constraint):
    """A payload on one or both wrists (paper E3: 0.75 kg on each wrist).

    It does not restrict the strategy space: :meth:`check` is always True and the violation
    zero. It changes the executed model (``changes_model``); verification adds a quasi-static
    CoM check for it.

    Attributes:
        mass_kg: mass per loaded wrist [kg] > 0.
        side: ``"left"``, ``"right"`` or ``"both"``.
    """

    type_name: ClassVar[str] = "wrist_payload"
    changes_model: ClassVar[bool] = True

    mass_kg: float = 0.75
    side: WristSide = "both"

    def __post_init__(self) -> None:
        m = _scalar("mass_kg", self.mass_kg)
        if m <= 0.0:
            raise ConstraintError("mass_kg", f"must be > 0 kg; got {m}")
        if self.side not in WRIST_SIDES:
            raise ConstraintError(
                "side", f"must be one of {', '.join(WRIST_SIDES)}; got {self.side!r}"
            )
        object.__setattr__(self, "mass_kg", m)

    def violation_samples(
        self, p_world_pelvis: np.ndarray, R_world_pelvis: np.ndarray, waist_rad: np.ndarray
    ) -> np.ndarray:
        return np.zeros(np.shape(p_world_pelvis)[0])


#: Every constraint kind by its ``"type"`` name.
CONSTRAINT_TYPES: dict[str, type[Constraint]] = {
    c.type_name: c
    for c in (PelvisKeepOutBox, TorsoObstacle, WaistRange, ForbiddenLean, WristPayload)
}


def constraint_from_dict(d: Any) -> Constraint:
    """Inverse of :meth:`Constraint.to_dict`.

    Raises:
        ConstraintError: on a missing or unknown ``"type"`` (the message lists the valid
            types), missing or unexpected fields (named), or invalid values.
    """
    valid = tuple(CONSTRAINT_TYPES)
    if not isinstance(d, dict):
        raise ConstraintError("", f"expected a JSON object; got {type(d).__name__}")
    if "type" not in d:
        raise ConstraintError("type", f"missing; valid types: {', '.join(valid)}")
    cls = CONSTRAINT_TYPES.get(d["type"]) if isinstance(d["type"], str) else None
    if cls is None:
        raise UnknownConstraintError(d["type"], valid)
    fields = dataclasses.fields(cls)  # type: ignore[arg-type]
    names = [f.name for f in fields]
    required = [
        f.name
        for f in fields
        if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
    ]
    missing = [k for k in required if k not in d]
    if missing:
        raise ConstraintError(
            ", ".join(missing), f"missing field(s) of {cls.type_name}; expected {names}"
        )
    extra = sorted(k for k in d if k != "type" and k not in names)
    if extra:
        raise ConstraintError(
            ", ".join(extra), f"unexpected field(s) of {cls.type_name}; expected {names}"
        )
    return cls(**{k: d[k] for k in names if k in d})


@dataclasses.dataclass(frozen=True)
class ConstraintSet:
    """Several constraints that must all hold (the test-time shift of one E3 condition).

    Attributes:
        constraints: the constraints, in order.
    """

    constraints: tuple[Constraint, ...] = ()

    def __post_init__(self) -> None:
        cs = tuple(self.constraints)
        for i, c in enumerate(cs):
            if not isinstance(c, Constraint):
                raise ConstraintError(f"constraints[{i}]", f"not a Constraint: {c!r}")
        object.__setattr__(self, "constraints", cs)

    def __len__(self) -> int:
        return len(self.constraints)

    def __iter__(self) -> Iterator[Constraint]:
        return iter(self.constraints)

    @property
    def changes_model(self) -> bool:
        """True if any constraint changes the executed model (a payload)."""
        return any(c.changes_model for c in self.constraints)

    def check_samples(
        self, p_world_pelvis: np.ndarray, R_world_pelvis: np.ndarray, waist_rad: np.ndarray
    ) -> np.ndarray:
        """Mask (K,) of the strategies that satisfy every constraint (shapes as
        :meth:`Constraint.violation_samples`)."""
        ok = np.ones(np.shape(p_world_pelvis)[0], dtype=bool)
        for c in self.constraints:
            ok &= c.check_samples(p_world_pelvis, R_world_pelvis, waist_rad)
        return ok

    def violation_samples(
        self, p_world_pelvis: np.ndarray, R_world_pelvis: np.ndarray, waist_rad: np.ndarray
    ) -> np.ndarray:
        """Sum (K,) of the constraints' soft penalties (mixed [m] and [rad])."""
        total = np.zeros(np.shape(p_world_pelvis)[0])
        for c in self.constraints:
            total += c.violation_samples(p_world_pelvis, R_world_pelvis, waist_rad)
        return total

    def filter(self, strategies: Sequence[Strategy]) -> np.ndarray:
        """Mask (K,) of the strategies that satisfy every constraint at all their samples.
        Strategies with equal sample counts are checked together."""
        return self._per_group(strategies, self.check_samples, bool)

    def violations(self, strategies: Sequence[Strategy]) -> np.ndarray:
        """Summed soft penalties (K,) of the strategies (see :meth:`violation_samples`)."""
        return self._per_group(strategies, self.violation_samples, float)

    def _per_group(
        self, strategies: Sequence[Strategy], fn: Callable[..., np.ndarray], dtype: type
    ) -> np.ndarray:
        out: np.ndarray = np.zeros(len(strategies), dtype=dtype)
        groups: dict[int, list[int]] = {}
        for i, s in enumerate(strategies):
            groups.setdefault(len(s.t_s), []).append(i)
        for idx in groups.values():
            out[idx] = fn(*body_samples([strategies[i] for i in idx]))
        return out

    def qp_bounds(self, p_world_pelvis_ref_m: np.ndarray | None = None) -> tuple[LinearBound, ...]:
        """The bounds of every constraint that has them (see :meth:`Constraint.qp_bounds`);
        constraints that are not expressible contribute nothing."""
        out: list[LinearBound] = []
        for c in self.constraints:
            out.extend(c.qp_bounds(p_world_pelvis_ref_m) or ())
        return tuple(out)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (see :meth:`from_dict`)."""
        return {"type": "constraint_set", "constraints": [c.to_dict() for c in self.constraints]}

    @classmethod
    def from_dict(cls, d: Any) -> ConstraintSet:
        """Inverse of :meth:`to_dict`; errors name the offending ``constraints[i].field``."""
        if not isinstance(d, dict) or "constraints" not in d:
            raise ConstraintError("constraints", "missing; expected a list of constraints")
        if not isinstance(d["constraints"], list):
            raise ConstraintError("constraints", "expected a list of constraints")
        out = []
        for i, c in enumerate(d["constraints"]):
            try:
                out.append(constraint_from_dict(c))
            except ConstraintError as e:
                raise e.prefixed(f"constraints[{i}]") from None
        return cls(tuple(out))

    def save(self, path: str | Path) -> None:
        """Write the set as JSON."""
        Path(path).write_text(json.dumps(self.to_dict(), indent=2) + "\n")

    @classmethod
    def load(cls, path: str | Path) -> ConstraintSet:
        """Read a set written by :meth:`save`; errors name the file and the field."""
        try:
            d = json.loads(Path(path).read_text())
        except json.JSONDecodeError as e:
            raise ConstraintError("", f"{path}: not valid JSON ({e})") from None
        try:
            return cls.from_dict(d)
        except ConstraintError as e:
            raise e.prefixed(str(path)) from None
