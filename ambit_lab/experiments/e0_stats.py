"""E0: statistics of the valid strategy set over an oracle dataset (paper Sec. V-A, Fig. 2)."""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np

from ambit_lab.control.tolerance import TOLERANCES
from ambit_lab.oracle.episode import EpisodeResult
from ambit_lab.oracle.exceptions import OracleInputError
from ambit_lab.oracle.structure import silhouette_k2, twonn_dimension

SPEED_BINS_MPS = (0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 10.0)
EARLY_MARGIN_S = 0.3  # "recruits more than 0.3 s before the arms saturate"


def _rate(mask: np.ndarray) -> float | None:
    return float(mask.mean()) if mask.size else None


def _binned(x: np.ndarray, valid: np.ndarray, edges: np.ndarray, unit: str) -> dict[str, list]:
    """P(valid) of the samples whose ``x`` falls in each bin [lo, hi), with the bin counts;
    keys ``bin_lo_<unit>``, ``bin_hi_<unit>``, ``count``, ``p_valid``."""
    rows: dict[str, list] = {f"bin_lo_{unit}": [], f"bin_hi_{unit}": [], "count": [], "p_valid": []}
    for lo, hi in itertools.pairwise(edges):
        m = (x >= lo) & (x < hi)
        rows[f"bin_lo_{unit}"].append(float(lo))
        rows[f"bin_hi_{unit}"].append(float(hi))
        rows["count"].append(int(m.sum()))
        rows["p_valid"].append(_rate(valid[m]))
    return rows


def validity_vs_speed(episodes: list[EpisodeResult], tol_index: int = 0) -> dict[str, list]:
    """P(valid) of oracle strategies against their planned peak pelvis speed (binned)."""
    speed = np.concatenate([e.planned_peak_speed_mps for e in episodes])
    valid = np.concatenate([e.valid[:, tol_index] for e in episodes])
    return _binned(speed, valid, np.array(SPEED_BINS_MPS), "mps")


def validity_vs_margin(episodes: list[EpisodeResult], tol_index: int = 0) -> dict[str, Any]:
    """P(valid) against the planned anticipation margin t_sat - t_rec: early recruiters
    (margin > 0.3 s), late ones (margin < 0), and the binned curve."""
    margin, valid = [], []
    for e in episodes:
        t_sat = e.meta.get("t_sat_s")
        if t_sat is None:
            continue
        m = t_sat - e.planned_t_rec_s
        ok = np.isfinite(m)
        margin.append(m[ok])
        valid.append(e.valid[ok, tol_index])
    if not margin:
        return {"early": None, "late": None, "bins": {}}
    mg, vd = np.concatenate(margin), np.concatenate(valid)
    edges = np.array([-10.0, -1.0, -0.5, -0.25, 0.0, 0.25, 0.5, 1.0, 10.0])
    bins = _binned(mg, vd, edges, "s")
    return {
        "early_margin_s": EARLY_MARGIN_S,
        "early": _rate(vd[mg > EARLY_MARGIN_S]),
        "early_count": int((mg > EARLY_MARGIN_S).sum()),
        "late": _rate(vd[mg < 0.0]),
        "late_count": int((mg < 0.0).sum()),
        "bins": bins,
    }


def e0_stats(episodes: list[EpisodeResult], seed: int = 0) -> dict[str, Any]:
    """The E0 figures, each named with the tolerance it is computed at."""
    if not episodes:
        raise OracleInputError("episodes", "the dataset has no episodes")
    out: dict[str, Any] = {
        "episodes": len(episodes),
        "candidates_per_episode": episodes[0].n_candidates,
    }
    for i, tol in enumerate(TOLERANCES):
        n_valid = np.array([int(e.valid[:, i].sum()) for e in episodes])
        modes = np.array([int(e.representatives[i].sum()) for e in episodes])
        solvable = n_valid > 0
        X = np.concatenate([e.descriptors[e.valid[:, i]] for e in episodes])
        try:
            sil = silhouette_k2(X, seed=seed, sample_size=4000) if len(X) >= 4 else None
        except OracleInputError:
            sil = None
        try:
            dim = twonn_dimension(X) if len(X) >= 10 else None
        except OracleInputError:
            dim = None
        out[tol.name] = {
            "valid_per_episode_mean": float(n_valid.mean()),
            "unsolvable_share": float(1.0 - solvable.mean()),
            "distinct_per_solvable_mean": float(modes[solvable].mean()) if solvable.any() else None,
            "multimodal_share_of_solvable": float((modes[solvable] >= 2).mean())
            if solvable.any()
            else None,
            "silhouette_k2": sil,
            "twonn_dimension": dim,
            "pooled_valid_strategies": len(X),
        }
    out["validity_vs_planned_speed_strict"] = validity_vs_speed(episodes, 0)
    out["validity_vs_anticipation_margin_strict"] = validity_vs_margin(episodes, 0)
    t_sat = [e.meta["t_sat_s"] for e in episodes if e.meta.get("t_sat_s") is not None]
    out["t_sat_median_s"] = float(np.median(t_sat)) if t_sat else None
    out["seconds_per_episode_median"] = float(
        np.median([e.meta["timing_s"]["total"] for e in episodes])
    )
    return {
        k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in out.items()
    }
