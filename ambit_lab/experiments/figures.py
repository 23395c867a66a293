"""Figures of the experiments (plotly).

- :func:`e1_fan_figure` (paper Fig. 4, E1 mode averaging): on the held-out episode with the
  most valid oracle strategies, the oracle fan (grey), the regressor's single output (orange)
  and the CVAE's samples (blue) over time, pelvis lateral position and waist yaw; solid lines
  are valid at the run's tolerance, dotted ones are not.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from ambit_lab.control.tolerance import tolerance_column
from ambit_lab.oracle.dataset import done_episodes, read_episode

PELVIS_Y = 1  # strategy coordinate: pelvis lateral position deviation [m]
WAIST_YAW = 7  # strategy coordinate: waist yaw deviation [rad] (waist = roll, yaw)
COLOURS = {"oracle": "rgba(128,128,128,0.45)", "regressor": "#ff7f0e", "cvae": "#1f77b4"}


def fan_episode(data: str | Path, episodes: list[int], tolerance: str) -> int:
    """The episode of ``episodes`` with the most valid oracle strategies at ``tolerance`` (the
    lowest index on ties)."""
    files = done_episodes(Path(data))
    col = tolerance_column(tolerance)
    counts = {e: int(read_episode(files[e]).valid[:, col].sum()) for e in episodes}
    return max(sorted(counts), key=lambda e: counts[e])


def e1_fan_figure(out: Path, result: dict[str, Any], set_name: str = "main") -> go.Figure | None:
    """The E1 fan figure of a run's table (None when the run has neither a regressor nor a
    CVAE)."""
    from ambit_lab.experiments.e1e2 import EpisodeEval, result_path

    s = result["sets"].get(set_name)
    models = [m for m in ("regressor", "cvae") if s is not None and m in s["models"]]
    if s is None or not models:
        return None
    tol = result["config"]["tolerance"]
    col = tolerance_column(tol)
    ep = fan_episode(s["data"], s["episodes"], tol)
    oracle = read_episode(done_episodes(Path(s["data"]))[ep])
    fig = make_subplots(
        rows=2,
        cols=1,
        shared_xaxes=True,
        row_titles=["pelvis lateral [cm]", "waist yaw [deg]"],
        vertical_spacing=0.06,
    )

    def add(t: np.ndarray, z: np.ndarray, name: str, colour: str, dash: str, show: bool) -> None:
        for row, (coord, unit) in enumerate(((PELVIS_Y, 100.0), (WAIST_YAW, np.degrees(1.0)))):
            fig.add_trace(
                go.Scatter(
                    x=t,
                    y=z[:, coord] * unit,
                    mode="lines",
                    line={
                        "color": colour,
                        "dash": dash,
                        "width": 1 if colour == COLOURS["oracle"] else 2,
                    },
                    name=name,
                    legendgroup=name,
                    showlegend=show and row == 0,
                ),
                row=row + 1,
                col=1,
            )

    valid_k = np.flatnonzero(oracle.valid[:, col])
    for i, k in enumerate(valid_k):
        add(
            oracle.t_s,
            oracle.z_dev[k],
            f"oracle valid ({len(valid_k)})",
            COLOURS["oracle"],
            "solid",
            i == 0,
        )
    for model in models:
        ev = EpisodeEval.load(result_path(out, set_name, model, ep))
        label = s["models"][model]["label"]
        shown: set[bool] = set()
        for i in range(len(ev.valid)):
            ok = bool(ev.valid[i, col])
            name = f"{label}: {'valid' if ok else 'invalid'}"
            add(
                ev.t_s, ev.z_dev[i], name, COLOURS[model], "solid" if ok else "dot", ok not in shown
            )
            shown.add(ok)
    fig.update_xaxes(title_text="time [s]", row=2, col=1)
    fig.update_layout(
        title=(
            f"E1: episode {ep} ({oracle.meta.get('family', '')}), {len(valid_k)} valid oracle "
            f"strategies at {tol}; solid = valid, dotted = invalid"
        ),
        height=700,
    )
    return fig


def plans_figure(
    t_s: np.ndarray, z_dev: np.ndarray, valid: np.ndarray | None = None, title: str = ""
) -> go.Figure:
    """K sampled body plans (K, N, 8) over time: pelvis lateral position and waist yaw; with
    ``valid`` (K,) each plan is solid (valid) or dotted (invalid), else all solid."""
    fig = make_subplots(
        rows=2, cols=1, shared_xaxes=True, row_titles=["pelvis lateral [cm]", "waist yaw [deg]"]
    )
    for i, z in enumerate(np.asarray(z_dev)):
        ok = True if valid is None else bool(valid[i])
        for row, (coord, unit) in enumerate(((PELVIS_Y, 100.0), (WAIST_YAW, np.degrees(1.0)))):
            fig.add_trace(
                go.Scatter(
                    x=t_s,
                    y=z[:, coord] * unit,
                    mode="lines",
                    line={"color": COLOURS["cvae"], "dash": "solid" if ok else "dot"},
                    name=f"sample {i}"
                    + ("" if valid is None else f" ({'valid' if ok else 'invalid'})"),
                    legendgroup=str(i),
                    showlegend=row == 0,
                ),
                row=row + 1,
                col=1,
            )
    fig.update_xaxes(title_text="time [s]", row=2, col=1)
    fig.update_layout(title=title, height=600)
    return fig


__all__ = ["e1_fan_figure", "fan_episode", "plans_figure"]


def closed_loop_figure(
    result: dict[str, Any], runs: dict[str, list[dict[str, Any]]], title: str
) -> go.Figure:
    """Paper Fig. 5 for a closed-loop table: per row of the main group, the anticipation
    margins t_sat - t_rec (clipped to +-1 s: the outer bins collect the rest), the hand error
    around t_sat [cm] and the corrective pelvis motion after t_sat [cm]; ``runs`` maps a row
    name to its episode-run results (``runs.jsonl``)."""
    fig = make_subplots(
        rows=1,
        cols=3,
        subplot_titles=(
            "anticipation margin t_sat - t_rec [s]",
            "hand error within 0.25 s of t_sat [cm]",
            "pelvis path after t_sat [cm]",
        ),
    )
    palette = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2"]
    main = [r for r in result["table"]["rows"] if r["group"] == "main"]
    for i, row in enumerate(main):
        rs = runs.get(row["name"], [])
        colour = palette[i % len(palette)]
        margins = [r["anticipation_margin_s"] for r in rs if r["anticipation_margin_s"] is not None]
        common = {"name": row["label"].strip(), "legendgroup": row["name"], "marker_color": colour}
        fig.add_trace(
            go.Histogram(
                x=np.clip(margins, -1.05, 1.05),
                xbins={"start": -1.1, "end": 1.1, "size": 0.1},
                opacity=0.55,
                **common,
            ),
            row=1,
            col=1,
        )
        err = [100 * r["boundary_err_m"] for r in rs if r["boundary_err_m"] is not None]
        fig.add_trace(go.Box(y=err, showlegend=False, **common), row=1, col=2)
        corr = [100 * r["corrective_pelvis_m"] for r in rs]
        fig.add_trace(go.Box(y=corr, showlegend=False, **common), row=1, col=3)
    fig.update_layout(
        title=f"{title}: {result['robot']}, {result['episodes']} held-out episodes x "
        f"{result['seeds']} seed(s), scale {result['scale']}",
        barmode="overlay",
        height=480,
        width=1400,
    )
    return fig


def shift_figure(
    result: dict[str, Any], shifts: dict[str, str], methods: dict[str, str]
) -> go.Figure:
    """E3 (Table V) as grouped bars: success at mild per shift and method, with the 95% CI as
    error bars and the paper's figure as a marker; the payload sweep beside it."""
    by = {r["name"]: r for r in result["table"]["rows"]}
    fig = make_subplots(
        rows=1,
        cols=2,
        column_widths=[0.7, 0.3],
        subplot_titles=("success at mild per shift", "payload sweep (mild)"),
    )
    palette = ["#1f77b4", "#17becf", "#d62728", "#2ca02c"]
    for i, (m, mlabel) in enumerate(methods.items()):
        xs, ys, lo, hi, paper = [], [], [], [], []
        for s, slabel in shifts.items():
            r = by.get(f"{s}__{m}")
            if r is None or r["success_mild"]["mean"] is None:
                continue
            e = r["success_mild"]
            xs.append(slabel)
            ys.append(e["mean"])
            lo.append(e["mean"] - (e["lo"] if e["lo"] is not None else e["mean"]))
            hi.append((e["hi"] if e["hi"] is not None else e["mean"]) - e["mean"])
            paper.append(r["paper"].get("mild"))
        colour = palette[i % len(palette)]
        fig.add_trace(
            go.Bar(
                x=xs,
                y=ys,
                name=mlabel,
                marker_color=colour,
                legendgroup=m,
                error_y={"type": "data", "array": hi, "arrayminus": lo},
            ),
            row=1,
            col=1,
        )
        fig.add_trace(
            go.Scatter(
                x=xs,
                y=paper,
                mode="markers",
                name=f"{mlabel} (paper)",
                legendgroup=m,
                marker={"symbol": "line-ew-open", "size": 18, "color": colour},
                showlegend=False,
            ),
            row=1,
            col=1,
        )
        kgs, ys2 = [], []
        for kg in (0.5, 0.75, 1.0):
            r = by.get(f"payload__{m}" if kg == 0.75 else f"payload{kg:g}__{m}")
            if r is not None and r["success_mild"]["mean"] is not None:
                kgs.append(kg)
                ys2.append(r["success_mild"]["mean"])
        if kgs:
            fig.add_trace(
                go.Scatter(
                    x=kgs,
                    y=ys2,
                    mode="lines+markers",
                    name=mlabel,
                    legendgroup=m,
                    line={"color": colour},
                    showlegend=False,
                ),
                row=1,
                col=2,
            )
    fig.update_layout(
        title=f"E3: {result['robot']}, {result['episodes']} held-out episodes x "
        f"{result['seeds']} seed(s), scale {result['scale']} (paper: open markers)",
        barmode="group",
        height=480,
        width=1300,
    )
    fig.update_yaxes(range=[0, 1.05])
    fig.update_xaxes(title_text="payload per wrist [kg]", row=1, col=2)
    return fig
