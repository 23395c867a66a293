"""The five task families, their parameter ranges and the task sampler.

Every family draws a few scalar parameters from the ranges of its config and builds the two hand
trajectories from them alone (:func:`build_task`), so a task regenerates from its parameters.
Offsets are relative to the initial hand poses, world axes: x forward, y left, z up (see
:mod:`ambit_lab.tasks.trajectory`). Angles in the configs are in degrees, times in seconds or in
fractions of the duration T. Each trajectory ends at its last waypoint and holds it until T.

The ranges were tuned on the R1 (the same ranges serve the G1) against the paper's target: with
pelvis and waist frozen the arms alone exceed the strict tolerance (2 cm, 10 deg) on almost every
episode (paper: 99%), while whole-body recruitment still tracks a good share of them. On 100
episodes (seed 1, `ambit tasks stats`): frozen > strict 1.00, median t_sat 0.77 s (paper 0.71),
kinematic B1 within the mild tolerance 0.64 (forward 0.60, low 0.70, lateral 0.75, traversal
0.35, transport 0.80). They are config values, never literals in the builders.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from ambit_lab.tasks.exceptions import TaskValidationError, UnknownFamilyError
from ambit_lab.tasks.so3 import quat_from_rotvec
from ambit_lab.tasks.trajectory import (
    DURATION_RANGE_S,
    FAMILY_NAMES,
    HandTrajectory,
    Task,
    Waypoint,
)

Range = tuple[float, float]  # closed interval (lo, hi), sampled uniformly
Params = dict[str, Any]  # JSON scalars


@dataclass(frozen=True, kw_only=True)
class ForwardReachRanges:
    """Forward reach-and-hold: both hands reach forward, a little up or down, then hold."""

    forward_m: Range = (0.08, 0.25)  # mean forward offset of the hands [m]
    forward_asym_m: Range = (-0.05, 0.05)  # left minus right forward offset [m]
    vertical_m: Range = (-0.08, 0.08)  # common vertical offset [m]
    outward_m: Range = (-0.05, 0.05)  # per hand, away from the body's midline [m]
    rot_deg: Range = (0.0, 15.0)  # hand rotation, random axis, mirrored for the right hand [deg]
    reach_frac: Range = (0.4, 0.7)  # arrival time / T


@dataclass(frozen=True, kw_only=True)
class LowReachRanges:
    """Low targets below pelvis height: both hands go down (and a little forward), then hold."""

    drop_m: Range = (0.08, 0.22)  # mean drop below the initial hand height [m]
    drop_asym_m: Range = (-0.05, 0.05)  # left minus right drop [m]
    forward_m: Range = (0.0, 0.15)  # common forward offset [m]
    outward_m: Range = (-0.05, 0.10)  # per hand, away from the midline [m]
    pitch_down_deg: Range = (0.0, 25.0)  # hands pitch down about the world y axis [deg]
    reach_frac: Range = (0.4, 0.7)  # arrival time / T


@dataclass(frozen=True, kw_only=True)
class LateralAsymRanges:
    """Lateral and asymmetric targets: one hand left/up while the other goes right/down.

    In "spread" episodes the hands move apart sideways; in "shift" episodes both move to the
    same side by different amounts. The vertical offsets always have opposite signs.
    """

    lateral_m: Range = (0.06, 0.26)  # per-hand sideways offset [m]
    vertical_m: Range = (0.0, 0.14)  # per-hand vertical offset magnitude [m]
    forward_m: Range = (0.0, 0.10)  # per-hand forward offset [m]
    rot_deg: Range = (0.0, 30.0)  # per-hand rotation about a random axis [deg]
    shift_prob: float = 0.5  # probability of a "shift" episode [-]
    reach_frac: Range = (0.4, 0.7)  # arrival time / T


@dataclass(frozen=True, kw_only=True)
class TraversalRanges:
    """Traversal from an easy region near the start, held briefly, into a hard far region."""

    easy_forward_m: Range = (0.03, 0.10)  # easy waypoint, forward offset of both hands [m]
    easy_frac: Range = (0.2, 0.35)  # arrival at the easy waypoint / T
    easy_hold_s: Range = (0.2, 0.6)  # hold there [s]
    sweep_m: Range = (0.08, 0.18)  # horizontal distance easy -> hard [m]
    sweep_azimuth_deg: Range = (-60.0, 60.0)  # sweep direction from forward, + to the left [deg]
    vertical_m: Range = (-0.12, 0.08)  # vertical offset of the hard waypoint [m]
    asym_m: Range = (-0.05, 0.05)  # left minus right sweep distance [m]
    rot_deg: Range = (0.0, 20.0)  # hand rotation at the hard waypoint, mirrored [deg]
    hard_frac: Range = (0.7, 0.9)  # arrival at the hard waypoint / T


@dataclass(frozen=True, kw_only=True)
class TransportArcRanges:
    """Constant-relative-pose transport: the hands carry a box along an arc, plus a lift.

    Both hands follow one rigid-body motion: a rotation about a vertical axis through a pivot in
    front of the robot and a lift. ``hand_sep_y_m`` is the nominal distance between the hands,
    used to place the pivot relative to each hand; :meth:`Task.targets_world` re-anchors it on the
    actual initial hand positions, so it only matters for :meth:`Task.sample`.
    """

    arc_deg: Range = (15.0, 45.0)  # rotation about the vertical axis, random sign [deg]
    pivot_forward_m: Range = (-0.20, 0.20)  # pivot ahead of the hands' midpoint [m]
    lift_m: Range = (0.0, 0.12)  # vertical displacement of the box [m]
    end_frac: Range = (0.6, 0.9)  # end of the arc / T
    hand_sep_y_m: float = 0.30  # nominal left-right hand distance [m]


@dataclass(frozen=True, kw_only=True)
class FamilyMix:
    """Relative weights of the families in a shard (normalised; counts by largest remainder)."""

    forward_reach: float = 1.0
    low_reach: float = 1.0
    lateral_asym: float = 1.0
    traversal: float = 1.0
    transport_arc: float = 1.0

    def weights(self) -> dict[str, float]:
        """Normalised weights by family name, in :data:`FAMILY_NAMES` order."""
        w = {name: float(getattr(self, name)) for name in FAMILY_NAMES}
        if any(not math.isfinite(v) or v < 0.0 for v in w.values()) or sum(w.values()) <= 0.0:
            raise ValueError(f"family mix weights must be finite, >= 0 and not all 0: {w}")
        total = sum(w.values())
        return {k: v / total for k, v in w.items()}


_RANGES_CLS: dict[str, type] = {
    "forward_reach": ForwardReachRanges,
    "low_reach": LowReachRanges,
    "lateral_asym": LateralAsymRanges,
    "traversal": TraversalRanges,
    "transport_arc": TransportArcRanges,
}


def _narrow_ranges(ranges: Any, fraction: float) -> Any:
    changes = {}
    for f in dataclasses.fields(ranges):
        value = getattr(ranges, f.name)
        if isinstance(value, tuple) and len(value) == 2:
            mid, half = 0.5 * (value[0] + value[1]), 0.5 * fraction * (value[1] - value[0])
            changes[f.name] = (mid - half, mid + half)
    return dataclasses.replace(ranges, **changes)


@dataclass(frozen=True, kw_only=True)
class TaskSuiteCfg:
    """The task suite: the duration range, the family mix and each family's ranges."""

    duration_range_s: Range = DURATION_RANGE_S  # T, sampled uniformly [s]
    mix: FamilyMix = FamilyMix()
    forward_reach: ForwardReachRanges = ForwardReachRanges()
    low_reach: LowReachRanges = LowReachRanges()
    lateral_asym: LateralAsymRanges = LateralAsymRanges()
    traversal: TraversalRanges = TraversalRanges()
    transport_arc: TransportArcRanges = TransportArcRanges()

    def __post_init__(self) -> None:
        lo, hi = self.duration_range_s
        if not DURATION_RANGE_S[0] <= lo <= hi <= DURATION_RANGE_S[1]:
            raise ValueError(
                f"duration_range_s {self.duration_range_s} must lie in {DURATION_RANGE_S} s"
            )
        self.mix.weights()  # validates
        for family in FAMILY_NAMES:
            ranges = self.ranges(family)
            for f in dataclasses.fields(ranges):
                value = getattr(ranges, f.name)
                if isinstance(value, tuple) and not value[0] <= value[1]:
                    raise ValueError(f"{family}.{f.name}: empty range {value}")
                if f.name.endswith("_frac") and not 0.0 < value[0] <= value[1] <= 1.0:
                    raise ValueError(f"{family}.{f.name}: {value} must lie in (0, 1]")
        tr = self.traversal
        for T in self.duration_range_s:  # the easy hold must end before the hard arrival
            if tr.easy_frac[1] * T + tr.easy_hold_s[1] >= tr.hard_frac[0] * T:
                raise ValueError(
                    f"traversal: easy_frac {tr.easy_frac}, easy_hold_s {tr.easy_hold_s} and "
                    f"hard_frac {tr.hard_frac} overlap for T = {T} s"
                )

    def ranges(self, family: str) -> Any:
        """The ranges config of one family."""
        if family not in FAMILY_NAMES:
            raise UnknownFamilyError(family, FAMILY_NAMES)
        return getattr(self, family)

    def narrow(self, fraction: float = 0.5) -> TaskSuiteCfg:
        """The same suite with every family range shrunk to its central ``fraction``.

        The duration range and the mix are kept; scalar settings (probabilities, the nominal
        hand separation) too.
        """
        if not 0.0 < fraction <= 1.0:
            raise ValueError(f"fraction must be in (0, 1], got {fraction}")
        return dataclasses.replace(
            self, **{name: _narrow_ranges(self.ranges(name), fraction) for name in FAMILY_NAMES}
        )

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (ranges as lists)."""
        return json_ready(dataclasses.asdict(self))

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> TaskSuiteCfg:
        """Inverse of :meth:`to_dict`."""

        def build(kind: type, sub: Mapping[str, Any]) -> Any:
            return kind(**{k: tuple(v) if isinstance(v, list) else v for k, v in sub.items()})

        return cls(
            duration_range_s=(float(d["duration_range_s"][0]), float(d["duration_range_s"][1])),
            mix=FamilyMix(**d["mix"]),
            **{name: build(_RANGES_CLS[name], d[name]) for name in FAMILY_NAMES},
        )


def json_ready(x: Any) -> Any:
    """Tuples to lists, numpy scalars to Python ones, recursively (for canonical JSON)."""
    if isinstance(x, dict):
        return {str(k): json_ready(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [json_ready(v) for v in x]
    if isinstance(x, np.generic):
        return x.item()
    return x


# --------------------------------------------------------------------------------------------
# Sampling and building, one pair of functions per family.


def _u(rng: np.random.Generator, r: Range) -> float:
    return float(rng.uniform(r[0], r[1]))


def _axis_params(rng: np.random.Generator, prefix: str) -> Params:
    """A uniformly random unit axis as azimuth and elevation [deg]."""
    return {
        f"{prefix}_axis_az_deg": float(rng.uniform(-180.0, 180.0)),
        f"{prefix}_axis_el_deg": math.degrees(math.asin(rng.uniform(-1.0, 1.0))),
    }


def _rotvec(p: Params, prefix: str) -> np.ndarray:
    az, el = math.radians(p[f"{prefix}_axis_az_deg"]), math.radians(p[f"{prefix}_axis_el_deg"])
    axis = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
    return math.radians(p[f"{prefix}_deg"]) * axis


def _mirror(rotvec: np.ndarray) -> np.ndarray:
    """The rotation vector mirrored across the x-z plane (left hand -> right hand)."""
    return rotvec * np.array([-1.0, 1.0, -1.0])


def _quat(rotvec: np.ndarray) -> tuple[float, float, float, float]:
    q = quat_from_rotvec(rotvec)
    return (float(q[0]), float(q[1]), float(q[2]), float(q[3]))


def _vec(x: float, y: float, z: float) -> tuple[float, float, float]:
    return (float(x), float(y), float(z))


def _reach(p_m: tuple[float, float, float], rotvec: np.ndarray, t_s: float) -> HandTrajectory:
    return HandTrajectory.from_waypoints(
        [Waypoint(t_s=0.0), Waypoint(t_s=t_s, p_rel_m=p_m, quat_rel_wxyz=_quat(rotvec))]
    )


def _sample_forward_reach(r: ForwardReachRanges, rng: np.random.Generator, T: float) -> Params:
    return {
        "forward_m": _u(rng, r.forward_m),
        "forward_asym_m": _u(rng, r.forward_asym_m),
        "vertical_m": _u(rng, r.vertical_m),
        "outward_left_m": _u(rng, r.outward_m),
        "outward_right_m": _u(rng, r.outward_m),
        "rot_deg": _u(rng, r.rot_deg),
        **_axis_params(rng, "rot"),
        "t_reach_s": _u(rng, r.reach_frac) * T,
    }


def _build_forward_reach(p: Params) -> tuple[HandTrajectory, HandTrajectory, bool]:
    x, dx, z = p["forward_m"], 0.5 * p["forward_asym_m"], p["vertical_m"]
    rv = _rotvec(p, "rot")
    left = _reach(_vec(x + dx, p["outward_left_m"], z), rv, p["t_reach_s"])
    right = _reach(_vec(x - dx, -p["outward_right_m"], z), _mirror(rv), p["t_reach_s"])
    return left, right, False


def _sample_low_reach(r: LowReachRanges, rng: np.random.Generator, T: float) -> Params:
    return {
        "drop_m": _u(rng, r.drop_m),
        "drop_asym_m": _u(rng, r.drop_asym_m),
        "forward_m": _u(rng, r.forward_m),
        "outward_left_m": _u(rng, r.outward_m),
        "outward_right_m": _u(rng, r.outward_m),
        "pitch_down_deg": _u(rng, r.pitch_down_deg),
        "t_reach_s": _u(rng, r.reach_frac) * T,
    }


def _build_low_reach(p: Params) -> tuple[HandTrajectory, HandTrajectory, bool]:
    z, dz, x = -p["drop_m"], 0.5 * p["drop_asym_m"], p["forward_m"]
    rv = np.array([0.0, math.radians(p["pitch_down_deg"]), 0.0])  # +y pitches x toward -z
    left = _reach(_vec(x, p["outward_left_m"], z - dz), rv, p["t_reach_s"])
    right = _reach(_vec(x, -p["outward_right_m"], z + dz), rv, p["t_reach_s"])
    return left, right, False


def _sample_lateral_asym(r: LateralAsymRanges, rng: np.random.Generator, T: float) -> Params:
    p: Params = {
        "mode": "shift" if rng.uniform() < r.shift_prob else "spread",
        "side": float(rng.choice([-1.0, 1.0])),  # shift: +1 left, -1 right; spread: who goes up
    }
    for hand in ("left", "right"):
        p[f"lateral_{hand}_m"] = _u(rng, r.lateral_m)
        p[f"vertical_{hand}_m"] = _u(rng, r.vertical_m)
        p[f"forward_{hand}_m"] = _u(rng, r.forward_m)
        p[f"rot_{hand}_deg"] = _u(rng, r.rot_deg)
        p.update(_axis_params(rng, f"rot_{hand}"))
    p["t_reach_s"] = _u(rng, r.reach_frac) * T
    return p


def _build_lateral_asym(p: Params) -> tuple[HandTrajectory, HandTrajectory, bool]:
    side = p["side"]
    if p["mode"] == "shift":  # both hands to one side; the leading hand goes up
        y_sign = {"left": side, "right": side}
        z_sign = {"left": side, "right": -side}
    elif p["mode"] == "spread":  # hands apart; one goes up, the other down
        y_sign = {"left": 1.0, "right": -1.0}
        z_sign = {"left": side, "right": -side}
    else:
        raise TaskValidationError("params.mode", f"{p['mode']!r}; valid modes: shift, spread")
    hands = [
        _reach(
            _vec(
                p[f"forward_{h}_m"],
                y_sign[h] * p[f"lateral_{h}_m"],
                z_sign[h] * p[f"vertical_{h}_m"],
            ),
            _rotvec(p, f"rot_{h}"),
            p["t_reach_s"],
        )
        for h in ("left", "right")
    ]
    return hands[0], hands[1], False


def _sample_traversal(r: TraversalRanges, rng: np.random.Generator, T: float) -> Params:
    return {
        "easy_forward_m": _u(rng, r.easy_forward_m),
        "t_easy_s": _u(rng, r.easy_frac) * T,
        "easy_hold_s": _u(rng, r.easy_hold_s),
        "sweep_m": _u(rng, r.sweep_m),
        "sweep_azimuth_deg": _u(rng, r.sweep_azimuth_deg),
        "vertical_m": _u(rng, r.vertical_m),
        "asym_m": _u(rng, r.asym_m),
        "rot_deg": _u(rng, r.rot_deg),
        **_axis_params(rng, "rot"),
        "t_hard_s": _u(rng, r.hard_frac) * T,
    }


def _build_traversal(p: Params) -> tuple[HandTrajectory, HandTrajectory, bool]:
    az = math.radians(p["sweep_azimuth_deg"])
    direction = np.array([math.cos(az), math.sin(az), 0.0])
    easy = np.array([p["easy_forward_m"], 0.0, 0.0])
    rv = _rotvec(p, "rot")
    hands = []
    for sign, rotvec in ((1.0, rv), (-1.0, _mirror(rv))):
        hard = easy + (p["sweep_m"] + 0.5 * sign * p["asym_m"]) * direction
        hard[2] += p["vertical_m"]
        hands.append(
            HandTrajectory.from_waypoints(
                [
                    Waypoint(t_s=0.0),
                    Waypoint(t_s=p["t_easy_s"], p_rel_m=_vec(*easy), hold_s=p["easy_hold_s"]),
                    Waypoint(t_s=p["t_hard_s"], p_rel_m=_vec(*hard), quat_rel_wxyz=_quat(rotvec)),
                ]
            )
        )
    return hands[0], hands[1], False


def _sample_transport_arc(r: TransportArcRanges, rng: np.random.Generator, T: float) -> Params:
    return {
        "arc_deg": _u(rng, r.arc_deg) * float(rng.choice([-1.0, 1.0])),
        "pivot_forward_m": _u(rng, r.pivot_forward_m),
        "lift_m": _u(rng, r.lift_m),
        "t_end_s": _u(rng, r.end_frac) * T,
        "hand_sep_y_m": float(r.hand_sep_y_m),
    }


def _build_transport_arc(p: Params) -> tuple[HandTrajectory, HandTrajectory, bool]:
    waypoints = [
        Waypoint(t_s=0.0),
        Waypoint(
            t_s=p["t_end_s"],
            p_rel_m=(0.0, 0.0, float(p["lift_m"])),
            quat_rel_wxyz=_quat(np.array([0.0, 0.0, math.radians(p["arc_deg"])])),
        ),
    ]
    x, half = p["pivot_forward_m"], 0.5 * p["hand_sep_y_m"]
    left = HandTrajectory.from_waypoints(waypoints, pivot_m=[x, -half, 0.0])
    right = HandTrajectory.from_waypoints(waypoints, pivot_m=[x, half, 0.0])
    return left, right, True


class _Family(NamedTuple):
    sample: Callable[[Any, np.random.Generator, float], Params]
    build: Callable[[Params], tuple[HandTrajectory, HandTrajectory, bool]]


_FAMILIES: dict[str, _Family] = {
    "forward_reach": _Family(_sample_forward_reach, _build_forward_reach),
    "low_reach": _Family(_sample_low_reach, _build_low_reach),
    "lateral_asym": _Family(_sample_lateral_asym, _build_lateral_asym),
    "traversal": _Family(_sample_traversal, _build_traversal),
    "transport_arc": _Family(_sample_transport_arc, _build_transport_arc),
}
assert tuple(_FAMILIES) == FAMILY_NAMES


def build_task(
    family: str,
    params: Mapping[str, Any],
    *,
    duration_s: float,
    task_id: str = "",
    seed: int | None = None,
) -> Task:
    """Build a task of ``family`` from its parameters (as :func:`sample_task` drew them).

    Raises:
        UnknownFamilyError: ``family`` is not one of :data:`FAMILY_NAMES`.
        TaskValidationError: a parameter is missing (``params.<name>``) or the result is invalid.
    """
    if family not in _FAMILIES:
        raise UnknownFamilyError(family, FAMILY_NAMES)
    try:
        left, right, rigid = _FAMILIES[family].build(dict(params))
    except KeyError as exc:
        raise TaskValidationError(f"params.{exc.args[0]}", f"missing for {family}") from None
    return Task(
        family=family,
        duration_s=duration_s,
        left=left,
        right=right,
        params=params,
        rigid=rigid,
        task_id=task_id,
        seed=seed,
    )


def sample_task(
    cfg: TaskSuiteCfg,
    family: str,
    rng: np.random.Generator,
    *,
    task_id: str = "",
    seed: int | None = None,
) -> Task:
    """Draw one task of ``family``: T uniform in ``cfg.duration_range_s``, then its parameters.

    Deterministic in the state of ``rng`` (the same state gives the same task).
    """
    ranges = cfg.ranges(family)
    duration_s = _u(rng, cfg.duration_range_s)
    params = _FAMILIES[family].sample(ranges, rng, duration_s)
    return build_task(family, params, duration_s=duration_s, task_id=task_id, seed=seed)
