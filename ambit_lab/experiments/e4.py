"""E4 (paper Sec. V-D, Table IV, Fig. 5): closed-loop success and anticipation on held-out
solvable episodes, every row of the paper's table, the K sweep, and two rows beyond the paper
(the planning latency simulated at the paper's 1.5 s, and at this machine's measured latency).

``ambit exp run e4 --robot r1 --scale tiny|small|paper --out DIR``. The rows are
:func:`e4_rows`; the runner is :mod:`ambit_lab.experiments.closed_loop`; the figures of a row
are :mod:`ambit_lab.experiments.closed_loop_stats`.
"""

from __future__ import annotations

import json
import os
from dataclasses import replace
from pathlib import Path
from typing import Any

from ambit_lab.experiments.closed_loop import PLANNER_SPEC, RUNS_JSONL, Row, read_runs_jsonl
from ambit_lab.experiments.closed_loop_run import ClosedLoopCfg, run_closed_loop, select_rows
from ambit_lab.experiments.closed_loop_table import table_markdown

TABLE_JSON = "table_e4.json"
TABLE_MD = "table_e4.md"
FIGURE = "fig_e4.html"
PAPER_LATENCY_S = 1.5  # the paper's plan time (Sec. V-D): the "latency simulated" row


def _ours(**kw: Any) -> dict[str, Any]:
    return PLANNER_SPEC | kw


#: The paper's G1 figures (Sec. V-E), where it gives them; the rest of Table IV is the R1's.
PAPER_G1: dict[str, dict[str, float]] = {
    "ours": {"mild": 0.85, "strict": 0.77, "anticipatory": 0.69},
    "b1": {"mild": 0.53, "strict": 0.45, "anticipatory": 0.61},
    "nopreview_soft": {"mild": 0.47},
    "b1_cap0.25": {"mild": 0.46},
    "b1_cap0.4": {"mild": 0.46},
}
PAPER_G1_PAIRED = "82 / 4 (mild)"  # ours wins / B1 wins per episode-run (Sec. V-E)


def e4_rows(k_sweep: tuple[int, ...] = (8, 32, 64), robot: str = "r1") -> list[Row]:
    """Every row of the paper's Table IV (with its figures: mild / strict / anticipatory /
    boundary error [cm] / switches), the two latency rows, B1 with its pelvis speed cap raised
    to 0.25 and 0.40 m/s (the paper: success falls, 0.74 to 0.62 on the R1, to 0.46 on the G1)
    and the K sweep. ``robot="g1"``: each row with the paper's G1 figures (:data:`PAPER_G1`;
    none where Sec. V-E gives none)."""
    rows = _r1_rows(k_sweep)
    if robot == "g1":
        rows = [replace(r, paper=PAPER_G1.get(r.name, {})) for r in rows]
    return rows


def _r1_rows(k_sweep: tuple[int, ...]) -> list[Row]:

    def paper(m: float, s: float, a: float | None, b: float | None, sw: float | None) -> dict:
        return {"mild": m, "strict": s, "anticipatory": a, "boundary_err_cm": b, "switches": sw}

    rows = [
        Row(
            name="ours",
            label="ours (soft) + fallback",
            spec=_ours(),
            paper=paper(0.85, 0.74, 0.48, 0.18, 1.7),
        ),
        Row(
            name="ours_replan1.0",
            label="  replan every 1.0 s",
            spec=_ours(replan_s=1.0),
            paper=paper(0.85, 0.73, 0.48, 0.18, 1.1),
        ),
        Row(
            name="ours_replan1.5",
            label="  replan every 1.5 s",
            spec=_ours(replan_s=1.5),
            paper=paper(0.81, 0.66, 0.49, 0.18, 0.8),
        ),
        Row(
            name="ours_single",
            label="  single plan at t = 0",
            spec=_ours(replan_s=None),
            paper=paper(0.72, 0.56, 0.49, 0.18, 0.0),
        ),
        Row(
            name="ours_nofallback",
            label="ours (soft)",
            spec=_ours(fallback=False),
            paper=paper(0.82, 0.66, 0.48, 0.19, 2.6),
        ),
        Row(
            name="ours_hard",
            label="ours (hard) + fallback",
            spec=_ours(execution="hard"),
            paper=paper(0.81, 0.29, 0.50, 0.36, 2.3),
        ),
        Row(
            name="nopreview_soft",
            label="no-preview (soft)",
            spec=_ours(model="cvae_nopreview"),
            paper=paper(0.56, 0.45, 0.30, 0.44, 2.5),
        ),
        Row(
            name="nopreview_hard",
            label="no-preview (hard)",
            spec=_ours(model="cvae_nopreview", execution="hard"),
            paper=paper(0.13, 0.02, 0.23, 1.62, 6.9),
        ),
        Row(
            name="b3",
            label="B3 per-pose",
            spec={"method": "b3", "model": "b3"},
            paper=paper(0.25, 0.01, 0.08, 1.50, 46.3),
        ),
        Row(
            name="b1",
            label="B1 reactive QP",
            spec={"method": "b1"},
            paper=paper(0.74, 0.51, 0.35, 0.25, None),
        ),
        Row(
            name="ours_latency1.5",
            label=f"ours, latency simulated ({PAPER_LATENCY_S:g} s)",
            spec=_ours(latency=PAPER_LATENCY_S),
            group="beyond the paper",
        ),
        Row(
            name="ours_latency_measured",
            label="ours, latency measured (this machine)",
            spec=_ours(latency="measured"),
            group="beyond the paper",
        ),
    ]
    rows += [
        Row(
            name=f"b1_cap{cap:g}",
            label=f"B1, pelvis speed cap {cap:g} m/s",
            spec={"method": "b1", "pelvis_speed_cap_mps": cap},
            group="B1 speed cap (G1 ablation)",
        )
        for cap in (0.25, 0.40)
    ]
    paper_k = {8: 0.80, 32: 0.80, 64: 0.78}
    rows += [
        Row(
            name=f"ours_k{k}",
            label=f"ours, K = {k}",
            spec=_ours(k=k),
            group="K sweep",
            paper={"mild": paper_k.get(k)},
        )
        for k in k_sweep
    ]
    return rows


def run(
    out: str | os.PathLike[str], cfg: ClosedLoopCfg, *, progress: bool = True, on_done: Any = None
) -> dict[str, Any]:
    """Run (or resume) E4 into ``out``: ``table_e4.json``, ``table_e4.md``, ``fig_e4.html``."""
    from ambit_lab.experiments.figures import closed_loop_figure

    root = Path(out)
    rows = select_rows(e4_rows(robot=cfg.robot), cfg.rows)
    result = run_closed_loop("e4", root, rows, cfg, progress=progress, on_done=on_done)
    (root / TABLE_JSON).write_text(json.dumps(result, indent=2) + "\n")
    (root / TABLE_MD).write_text(table_markdown(result))
    runs = read_runs_jsonl(root / RUNS_JSONL)
    closed_loop_figure(result, runs, "E4").write_html(root / FIGURE, include_plotlyjs="cdn")
    return result


__all__ = [
    "FIGURE",
    "PAPER_G1",
    "PAPER_G1_PAIRED",
    "PAPER_LATENCY_S",
    "TABLE_JSON",
    "TABLE_MD",
    "e4_rows",
    "run",
]
