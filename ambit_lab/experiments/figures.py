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
