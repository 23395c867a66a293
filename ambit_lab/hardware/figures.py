"""Plotly figures of hardware analyses (the paper's Fig. 10 and the gravity-offset check)."""

from __future__ import annotations

from typing import Any

import numpy as np
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from ambit_lab.hardware.analysis import ARM_GROUPS, HardwareAnalysis

SIM_NOTE = "SIMULATED logs (supported-robot MuJoCo simulation), not robot data"


def _label(a: HardwareAnalysis) -> str:
    ff = " +ff" if a.feedforward else ""
    return f"ep {a.source_episode} / {a.source_strategy}{ff}"


def _title(text: str, analyses: list[HardwareAnalysis]) -> str:
    return f"{text}<br><sup>{SIM_NOTE}</sup>" if any(a.simulated for a in analyses) else text


def hardware_figure(analyses: list[HardwareAnalysis]) -> go.Figure:
    """Top: pelvis excursion (feet as the fixed frame), measured (solid) against commanded
    (dotted). Bottom: worse hand's position error against the plan. Trajectory phase, time from
    its start [s]."""
    fig = make_subplots(
        rows=2,
        cols=1,
        shared_xaxes=True,
        subplot_titles=("pelvis excursion [cm]", "end-effector error, worse hand [mm]"),
    )
    colors = [f"hsl({int(360 * i / max(len(analyses), 1))},70%,45%)" for i in range(len(analyses))]
    for a, color in zip(analyses, colors, strict=True):
        s = a.series
        m = s.trajectory
        t = s.t_s[m] - s.t_s[m][0]
        name = _label(a)
        fig.add_scatter(
            x=t,
            y=100 * s.pelvis_meas_m[m],
            name=name,
            legendgroup=name,
            line={"color": color},
            row=1,
            col=1,
        )
        fig.add_scatter(
            x=t,
            y=100 * s.pelvis_cmd_m[m],
            name=f"{name} (cmd)",
            legendgroup=name,
            line={"color": color, "dash": "dot"},
            showlegend=False,
            row=1,
            col=1,
        )
        fig.add_scatter(
            x=t,
            y=1e3 * s.hand_err_m[m].max(axis=1),
            name=name,
            legendgroup=name,
            line={"color": color},
            showlegend=False,
            row=2,
            col=1,
        )
    fig.update_xaxes(title_text="time in the trajectory phase [s]", row=2, col=1)
    fig.update_layout(title=_title("Supported execution, trajectory phase", analyses), height=650)
    return fig


def gravity_offset_figure(a: HardwareAnalysis, robot_groups: dict[str, Any]) -> go.Figure:
    """Observed arm-joint offset ``q_cmd - q`` against the predicted ``(tau_g - tau_ff) / kp``
    [mrad], one colour per joint, trajectory phase (every 10th sample)."""
    s = a.series
    m = np.flatnonzero(s.trajectory)[::10]
    arm = [i for g in ARM_GROUPS for i in robot_groups[g]]
    fig = go.Figure()
    for j in arm:
        fig.add_scatter(
            x=1e3 * s.offset_pred_rad[m, j],
            y=1e3 * s.offset_obs_rad[m, j],
            mode="markers",
            marker={"size": 4},
            name=f"joint {j}",
        )
    lim = 1e3 * float(np.abs(s.offset_obs_rad[m][:, arm]).max() + 1e-6)
    fig.add_scatter(
        x=[-lim, lim], y=[-lim, lim], mode="lines", name="tau / kp", line={"dash": "dot"}
    )
    fig.update_layout(
        title=_title(f"Gravity offset, {_label(a)}: slope {a.gravity_offset_slope:.3f}", [a]),
        xaxis_title="predicted (tau_g - tau_ff) / kp [mrad]",
        yaxis_title="observed q_cmd - q [mrad]",
    )
    return fig


def feedforward_figure(effects: list[dict[str, Any]], simulated: bool = True) -> go.Figure:
    """Arm-joint error median and worst, without and with gravity feed-forward [mrad]."""
    labels = [f"ep {e['episode']} / {e['strategy']}" for e in effects]
    fig = make_subplots(rows=1, cols=2, subplot_titles=("median [mrad]", "worst [mrad]"))
    for col, key in ((1, "arm_err_median_mrad"), (2, "arm_err_max_mrad")):
        for i, name in enumerate(("position control", "+ gravity feed-forward")):
            fig.add_bar(
                x=labels,
                y=[e[key][i] for e in effects],
                name=name,
                showlegend=col == 1,
                marker_color=["#888", "#1f77b4"][i],
                row=1,
                col=col,
            )
    title = "Arm-joint error without and with gravity feed-forward"
    fig.update_layout(
        title=f"{title}<br><sup>{SIM_NOTE}</sup>" if simulated else title, barmode="group"
    )
    return fig
