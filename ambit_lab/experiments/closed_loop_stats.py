"""Figures of a closed-loop table from its episode-run results
(:mod:`ambit_lab.experiments.closed_loop`): means with 95% bootstrap CIs over *episodes* (the
replicates of an episode are averaged first), paired win counts per episode-run, the failure
breakdown, per-family success and terciles of frozen-body error growth.

Definitions:

- **success** at a tolerance: the share of episode-runs that are valid and satisfy the shift.
- **anticipatory share**: among episode-runs whose frozen body saturates (finite t_sat) and
  that recruit at all (finite t_rec), the share with t_rec < t_sat (margin > 0); the paper's
  "recruits the body before arm saturation".
- **boundary error**: mean of the per-run boundary errors [m] (the hand error within 0.25 s
  of t_sat).
- **paired counts** against a reference row: per (episode, replicate), the runs where this
  row succeeds and the reference fails (``wins``) and the reverse (``losses``); a
  deterministic reference (one replicate) pairs with every replicate.
- **terciles**: the episodes are split at the 1/3 and 2/3 quantiles of their frozen-body error
  growth (a property of the task, equal for every row); success and anticipatory share per
  tercile.
"""

from __future__ import annotations

import math
from collections import Counter, defaultdict
from collections.abc import Sequence
from typing import Any

import numpy as np

from ambit_lab.control.tolerance import TOLERANCE_NAMES
from ambit_lab.experiments.metrics import bootstrap_ci

FAILURE_ORDER = (
    "hands_within_tolerance",
    "no_fall",
    "no_slip",
    "com_inside_support",
    "no_self_collision",
    "joint_position_limits",
    "joint_velocity_limits",
    "torque_saturation",
    "constraint",
)


def _f(x: Any) -> float:
    return float(x) if x is not None else math.nan


def per_episode(results: Sequence[dict[str, Any]], field: str) -> dict[int, float]:
    """Episode -> the mean of ``field`` over its replicates (non-finite values left out)."""
    acc: dict[int, list[float]] = defaultdict(list)
    for r in results:
        v = _f(r.get(field))
        if math.isfinite(v):
            acc[int(r["episode"])].append(v)
    return {e: float(np.mean(v)) for e, v in acc.items()}


def estimate(
    results: Sequence[dict[str, Any]], field: str, *, n_resamples: int, seed: int = 0
) -> dict[str, Any]:
    """Mean of a per-run figure with a 95% bootstrap CI over episodes."""
    vals = list(per_episode(results, field).values())
    return bootstrap_ci(vals, n_resamples=n_resamples, seed=seed).to_dict()


def anticipatory(r: dict[str, Any]) -> float:
    """1 / 0 for a run that anticipates / does not; nan when undefined (see the module)."""
    if r.get("t_sat_s") is None or r.get("t_rec_s") is None:
        return math.nan
    m = _f(r.get("anticipation_margin_s"))
    return float(m > 0.0) if math.isfinite(m) else math.nan


def with_anticipatory(results: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    return [r | {"anticipatory": anticipatory(r)} for r in results]


def failure_breakdown(results: Sequence[dict[str, Any]], tolerance: str) -> dict[str, int]:
    """Criterion -> episode-runs that failed it first, at a tolerance (ordered)."""
    c = Counter(
        r[f"first_failure_{tolerance}"]
        for r in results
        if r.get(f"first_failure_{tolerance}") is not None
    )
    keys = [k for k in FAILURE_ORDER if k in c] + sorted(k for k in c if k not in FAILURE_ORDER)
    return {k: int(c[k]) for k in keys}


def paired_counts(
    results: Sequence[dict[str, Any]], reference: Sequence[dict[str, Any]], tolerance: str
) -> dict[str, int]:
    """Wins, losses and pairs against a reference row (module docstring)."""
    field = f"success_{tolerance}"
    ref: dict[tuple[int, int], bool] = {
        (int(r["episode"]), int(r["replicate"])): bool(r[field]) for r in reference
    }
    ref_reps: dict[int, set[int]] = defaultdict(set)
    for e, rep in ref:
        ref_reps[e].add(rep)
    wins = losses = n = 0
    for r in results:
        e, rep = int(r["episode"]), int(r["replicate"])
        if (e, rep) in ref:
            other = ref[(e, rep)]
        elif ref_reps.get(e) == {0}:  # a deterministic reference stands for every replicate
            other = ref[(e, 0)]
        else:
            continue
        mine = bool(r[field])
        wins += int(mine and not other)
        losses += int(other and not mine)
        n += 1
    return {"wins": wins, "losses": losses, "pairs": n}


def tercile_edges(growth: dict[int, float]) -> tuple[float, float]:
    """The 1/3 and 2/3 quantiles of the per-episode frozen-body error growth [m/s]."""
    g = np.asarray(list(growth.values()), dtype=float)
    lo, hi = np.quantile(g, [1 / 3, 2 / 3])
    return float(lo), float(hi)


def tercile_of(growth: float, edges: tuple[float, float]) -> int:
    return 0 if growth <= edges[0] else (1 if growth <= edges[1] else 2)


def by_group(
    results: Sequence[dict[str, Any]], group: dict[int, Any], *, n_resamples: int
) -> dict[str, dict[str, Any]]:
    """Group -> success at mild and strict and the anticipatory share (each with its CI), for a
    map episode -> group (a family, a tercile)."""
    keys = sorted({group[int(r["episode"])] for r in results if int(r["episode"]) in group})
    out = {}
    rs = with_anticipatory(results)
    for g in keys:
        sub = [r for r in rs if group.get(int(r["episode"])) == g]
        out[str(g)] = {
            "episodes": len({int(r["episode"]) for r in sub}),
            "success_mild": estimate(sub, "success_mild", n_resamples=n_resamples),
            "success_strict": estimate(sub, "success_strict", n_resamples=n_resamples),
            "anticipatory": estimate(sub, "anticipatory", n_resamples=n_resamples),
        }
    return out


def row_stats(results: Sequence[dict[str, Any]], *, n_resamples: int) -> dict[str, Any]:
    """The figures of one row (module docstring)."""
    rs = with_anticipatory(results)
    lat = [_f(r.get("plan_latency_ms_median")) for r in rs]
    lat = [x for x in lat if math.isfinite(x)]
    margins = [_f(r.get("anticipation_margin_s")) for r in rs]
    margins = [m for m in margins if math.isfinite(m)]
    out: dict[str, Any] = {
        "episode_runs": len(rs),
        "episodes": len({int(r["episode"]) for r in rs}),
    }
    for tol in TOLERANCE_NAMES:
        out[f"success_{tol}"] = estimate(rs, f"success_{tol}", n_resamples=n_resamples)
    out |= {
        "anticipatory": estimate(rs, "anticipatory", n_resamples=n_resamples),
        "anticipation_margin_s_median": float(np.median(margins)) if margins else None,
        "anticipation_margin_s_p90": float(np.percentile(margins, 90)) if margins else None,
        "boundary_err_m": estimate(rs, "boundary_err_m", n_resamples=n_resamples),
        "peak_err_m_median": float(np.median([_f(r["peak_err_m"]) for r in rs])),
        "switches": estimate(rs, "switches", n_resamples=n_resamples),
        "fallbacks": estimate(rs, "fallbacks", n_resamples=n_resamples),
        "fell_share": float(np.mean([bool(r["fell"]) for r in rs])),
        "constraints_satisfied_share": float(np.mean([r["constraints_satisfied"] for r in rs])),
        "plan_latency_ms_median": float(np.median(lat)) if lat else None,
        "wall_s_median": float(np.median([_f(r["wall_s"]) for r in rs])),
        "failures_mild": failure_breakdown(rs, "mild"),
        "failures_strict": failure_breakdown(rs, "strict"),
    }
    return out


def fmt_est(d: dict[str, Any] | None, digits: int = 2, scale: float = 1.0) -> str:
    """``0.85 [0.81, 0.88]`` of an estimate dict (``--`` when undefined)."""
    if not d or d.get("mean") is None:
        return "--"
    m = d["mean"] * scale
    if d.get("lo") is None or d.get("hi") is None:
        return f"{m:.{digits}f}"
    return f"{m:.{digits}f} [{d['lo'] * scale:.{digits}f}, {d['hi'] * scale:.{digits}f}]"


__all__ = [
    "FAILURE_ORDER",
    "anticipatory",
    "by_group",
    "estimate",
    "failure_breakdown",
    "fmt_est",
    "paired_counts",
    "per_episode",
    "row_stats",
    "tercile_edges",
    "tercile_of",
    "with_anticipatory",
]
