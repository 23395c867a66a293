"""Plotly figures of E0 (paper Fig. 2): validity against planned pelvis speed and against the
anticipation margin, and the distribution of valid candidates and modes per episode."""

from __future__ import annotations

from typing import Any

import plotly.graph_objects as go
from plotly.subplots import make_subplots

from ambit_lab.control.tolerance import TOLERANCE_NAMES
from ambit_lab.oracle.episode import EpisodeResult


def validity_curves_figure(stats: dict[str, Any]) -> go.Figure:
    """P(valid at the strict tolerance) against planned peak pelvis speed and anticipation
    margin, with the number of strategies per bin as bar labels."""
    speed = stats["validity_vs_planned_speed_strict"]
    margin = stats["validity_vs_anticipation_margin_strict"]["bins"]
    fig = make_subplots(
        rows=1,
        cols=2,
        subplot_titles=(
            "P(valid, strict) vs planned peak pelvis speed [m/s]",
            "P(valid, strict) vs anticipation margin t_sat - t_rec [s]",
        ),
    )
    fig.add_trace(
        go.Bar(
            x=[
                f"{lo:.2f}-{hi:.2f}"
                for lo, hi in zip(speed["bin_lo_mps"], speed["bin_hi_mps"], strict=True)
            ],
            y=speed["p_valid"],
            text=speed["count"],
            name="speed",
        ),
        row=1,
        col=1,
    )
    fig.add_trace(
        go.Bar(
            x=[
                f"{lo:+.2f}..{hi:+.2f}"
                for lo, hi in zip(margin["bin_lo_s"], margin["bin_hi_s"], strict=True)
            ],
            y=margin["p_valid"],
            text=margin["count"],
            name="margin",
        ),
        row=1,
        col=2,
    )
    fig.update_yaxes(range=[0, 1])
    fig.update_layout(showlegend=False, height=420, title="E0: validity of oracle strategies")
    return fig


def counts_figure(episodes: list[EpisodeResult]) -> go.Figure:
    """Histograms of valid candidates (of 41) and of modes per episode, per tolerance."""
    fig = make_subplots(
        rows=1,
        cols=2,
        subplot_titles=(
            "valid candidates per episode",
            "distinct strategies (modes) per solvable episode",
        ),
    )
    for i, name in enumerate(TOLERANCE_NAMES):
        fig.add_trace(
            go.Histogram(x=[int(e.valid[:, i].sum()) for e in episodes], name=name, opacity=0.6),
            row=1,
            col=1,
        )
        fig.add_trace(
            go.Histogram(
                x=[int(e.representatives[i].sum()) for e in episodes if e.valid[:, i].any()],
                name=f"{name} modes",
                opacity=0.6,
            ),
            row=1,
            col=2,
        )
    fig.update_layout(barmode="overlay", height=420, title="E0: valid set per episode")
    return fig
