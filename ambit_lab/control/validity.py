"""Validity of a rollout (paper Sec. III): each criterion, pass or fail, and when it first failed.

A rollout is valid at a tolerance when every criterion passes: both hands within the tolerance
at every control step; the CoM projection inside the support polygon; no fall; no slip (each
foot within 2 cm of where it started); no self-collision; joint position and velocity limits
respected; torque saturated in at most 5% of the steps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ambit_lab.control.record import SLIP_M, RolloutRecord
from ambit_lab.control.recruitment import anticipation_margin_s, recruitment_onset_s
from ambit_lab.control.tolerance import TOLERANCES, Tolerance
from ambit_lab.model import Robot

TORQUE_SATURATION_MAX_FRAC = 0.05  # share of steps allowed with a saturated torque [-]
LIMIT_TOL = 1e-3  # slack on joint position [rad] and velocity [rad/s] limits


@dataclass(frozen=True)
class Criterion:
    """One criterion: its name, whether it passed, the first time it failed [s] (or None), and
    the figure it was judged on."""

    name: str
    passed: bool
    first_fail_s: float | None
    value: float


@dataclass(frozen=True)
class Validity:
    """The verdict of a rollout at one tolerance."""

    tolerance: str
    valid: bool
    criteria: tuple[Criterion, ...]

    @property
    def failed(self) -> list[str]:
        return [c.name for c in self.criteria if not c.passed]

    def to_dict(self) -> dict[str, Any]:
        return {
            "tolerance": self.tolerance,
            "valid": self.valid,
            "failed": self.failed,
            "criteria": {
                c.name: {"passed": c.passed, "first_fail_s": c.first_fail_s, "value": c.value}
                for c in self.criteria
            },
        }


def _per_step(name: str, t_s: np.ndarray, ok: np.ndarray, value: float) -> Criterion:
    bad = ~ok
    first = float(t_s[int(np.argmax(bad))]) if bad.any() else None
    return Criterion(name, not bad.any(), first, value)


def criteria_common(record: RolloutRecord, robot: Robot) -> list[Criterion]:
    """The tolerance-independent criteria."""
    t = record.t_s
    lo = robot.pin_model.lowerPositionLimit[7:] - LIMIT_TOL
    hi = robot.pin_model.upperPositionLimit[7:] + LIMIT_TOL
    vmax = robot.pin_model.velocityLimit[6:] + LIMIT_TOL
    qj, vj = record.q[:, 7:], record.v[:, 6:]
    sat_steps = np.asarray(np.asarray(record.tau_saturated, dtype=bool).any(axis=1))
    n = max(sat_steps.shape[0], 1)
    sat_share = float(sat_steps.sum()) / n
    cum_share = np.cumsum(sat_steps) / n  # share of the episode's steps saturated so far
    out = [
        _per_step(
            "com_inside_support",
            t,
            record.com_support_margin_m >= 0.0,
            float(record.com_support_margin_m.min()),
        ),
        _per_step("no_fall", t, ~record.fell, float(record.fell.any())),
        _per_step(
            "no_slip", t, record.foot_disp_m.max(axis=1) < SLIP_M, float(record.foot_disp_m.max())
        ),
        _per_step(
            "no_self_collision", t, record.self_collisions == 0, float(record.self_collisions.max())
        ),
        _per_step(
            "joint_position_limits",
            t,
            np.all((qj >= lo) & (qj <= hi), axis=1),
            float(np.max(np.maximum(lo - qj, qj - hi))),
        ),
        _per_step(
            "joint_velocity_limits",
            t,
            np.all(np.abs(vj) <= vmax, axis=1),
            float(np.max(np.abs(vj) - vmax)),
        ),
        _per_step("torque_saturation", t, cum_share <= TORQUE_SATURATION_MAX_FRAC, sat_share),
    ]
    return out


def validity(record: RolloutRecord, robot: Robot, tol: Tolerance) -> Validity:
    """Every criterion at one tolerance."""
    hands = _per_step(
        "hands_within_tolerance",
        record.t_s,
        tol.within(record.err_pos_m, record.err_rot_rad),
        float(record.err_pos_m.max()),
    )
    criteria = (hands, *criteria_common(record, robot))
    return Validity(tol.name, all(c.passed for c in criteria), criteria)


def validity_all(record: RolloutRecord, robot: Robot) -> dict[str, Validity]:
    """Validity at the strict, mild and loose tolerances."""
    return {tol.name: validity(record, robot, tol) for tol in TOLERANCES}


def rollout_summary(record: RolloutRecord, robot: Robot, t_sat_s: float) -> dict[str, Any]:
    """JSON-ready figures of a rollout: validity per tolerance with the failing criteria, worst
    hand errors, t_sat, t_rec, anticipation margin, torque saturation share, wall times."""
    waist_q = robot.index.waist_q
    t_rec = recruitment_onset_s(record.t_s, record.T_world_pelvis, record.q[:, waist_q])
    kp = int(np.argmax(record.err_pos_m.max(axis=1)))
    kr = int(np.argmax(record.err_rot_rad.max(axis=1)))
    wall, bare = (
        record.meta.get("wall_time_s", math.nan),
        record.meta.get("bare_physics_s", math.nan),
    )
    out: dict[str, Any] = {
        "robot": record.meta.get("robot"),
        "task_id": record.meta.get("task_id"),
        "mode": record.meta.get("mode"),
        "executor": record.meta.get("executor"),
        "steps": len(record),
        "validity": {name: v.to_dict() for name, v in validity_all(record, robot).items()},
        "worst_pos_err_m": float(record.err_pos_m[kp].max()),
        "worst_pos_err_t_s": float(record.t_s[kp]),
        "worst_rot_err_deg": math.degrees(float(record.err_rot_rad[kr].max())),
        "worst_rot_err_t_s": float(record.t_s[kr]),
        "t_sat_s": t_sat_s,
        "t_rec_s": t_rec,
        "anticipation_margin_s": anticipation_margin_s(t_sat_s, t_rec),
        "torque_saturation_share": float(record.tau_saturated.any(axis=1).mean()),
        "peak_torque_saturation_share": float(record.tau_saturated.mean(axis=0).max()),
        "fell": bool(record.fell.any()),
        "fall_time_s": record.meta.get("fall_time_s"),
        "self_collision": record.meta.get("self_collision"),
        "wall_time_s": wall,
        "bare_physics_s": bare,
        "ratio_to_bare_physics": wall / bare if bare and math.isfinite(bare) else None,
    }
    return out
