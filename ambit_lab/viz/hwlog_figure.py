"""A hardware log against its plan over the log's whole time base, as a plotly figure (a JSON
dict), for the workbench's time cursor: four stacked plots of a
:class:`~ambit_lab.hardware.analysis.HardwareAnalysis`'s series.

1. pelvis excursion with the feet as the fixed frame [cm]: measured (solid), commanded (dotted);
2. hand position error by forward kinematics, left and right [mm];
3. joint error ``|q_plan - q|`` [mrad]: the worst joint and the median over the 24;
4. gravity offset of the arm joints [mrad]: predicted ``(tau_g - tau_ff) / kp`` (dotted)
   against observed ``q_cmd - q`` (solid), medians of their magnitudes over the 10 arm joints.

The trajectory phase (between the ramps) is shaded. Every ``step``-th sample is drawn (the
log is at 500 Hz). :mod:`ambit_lab.hardware.figures` plots the trajectory phase only, from
its start, for several logs at once; this figure keeps the log's own clock, on which the
workbench replays it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ambit_lab.hardware.analysis import HardwareAnalysis
from ambit_lab.hardware.figures import SIM_NOTE
from ambit_lab.viz.plot_cursor import axis_suffix, subplot_layout

TITLES = (
    "pelvis excursion, feet fixed [cm]",
    "hand error [mm]",
    "joint error [mrad]",
    "arm gravity offset tau/kp [mrad]",
)
MEASURED_RGB = "rgb(31,119,180)"
PLANNED_RGB = "rgb(255,127,14)"
STEP = 5  # draw every 5th sample: 100 Hz of a 500 Hz log


def _line(x: list[float], y: np.ndarray, row: int, name: str, color: str, dash: str) -> dict:
    ax = axis_suffix(row)
    return {
        "type": "scatter",
        "mode": "lines",
        "x": x,
        "y": np.round(np.asarray(y, dtype=float), 3).tolist(),
        "xaxis": f"x{ax}",
        "yaxis": f"y{ax}",
        "name": name,
        "meta": {"row": row, "series": name},
        "line": {"color": color, "width": 1.2, "dash": dash},
        "hovertemplate": f"{name}<br>t %{{x:.2f}} s: %{{y:.1f}}<extra></extra>",
    }


def hardware_log_figure(
    a: HardwareAnalysis, arm_joints: list[int] | np.ndarray, step: int = STEP
) -> dict[str, Any]:
    """The four plots (plotly JSON) of analysis ``a``.

    Args:
        a: the analysis of one log against its command file.
        arm_joints: indices (10,) of the arm joints in the log's joint order.
        step: draw every ``step``-th sample.
    """
    s = a.series
    i = np.arange(0, len(s.t_s), step)
    x = np.round(s.t_s[i], 3).tolist()
    arm = np.asarray(arm_joints, dtype=int)
    je = 1e3 * np.abs(s.joint_err_rad[i])
    data = [
        _line(x, 100 * s.pelvis_meas_m[i], 0, "pelvis measured", MEASURED_RGB, "solid"),
        _line(x, 100 * s.pelvis_cmd_m[i], 0, "pelvis commanded", PLANNED_RGB, "dot"),
        _line(x, 1e3 * s.hand_err_m[i, 0], 1, "left hand", "rgb(31,119,180)", "solid"),
        _line(x, 1e3 * s.hand_err_m[i, 1], 1, "right hand", "rgb(214,39,40)", "solid"),
        _line(x, je.max(axis=1), 2, "worst joint", "rgb(148,103,189)", "solid"),
        _line(x, np.median(je, axis=1), 2, "median joint", "rgb(44,160,44)", "solid"),
        _line(
            x,
            1e3 * np.median(np.abs(s.offset_pred_rad[i][:, arm]), axis=1),
            3,
            "predicted tau/kp",
            PLANNED_RGB,
            "dot",
        ),
        _line(
            x,
            1e3 * np.median(np.abs(s.offset_obs_rad[i][:, arm]), axis=1),
            3,
            "observed q_cmd - q",
            MEASURED_RGB,
            "solid",
        ),
    ]
    layout = subplot_layout(4, 1, TITLES, v_gap=0.07)
    traj = s.t_s[s.trajectory]
    shapes = [
        {
            "type": "rect",
            "xref": f"x{axis_suffix(r)}",
            "yref": f"y{axis_suffix(r)} domain",
            "x0": float(traj[0]),
            "x1": float(traj[-1]),
            "y0": 0.0,
            "y1": 1.0,
            "fillcolor": "rgba(120,120,120,0.12)",
            "line": {"width": 0},
            "layer": "below",
        }
        for r in range(4)
        if len(traj)
    ]
    kind = "SIMULATED log" if a.simulated else "robot log"
    title = f"{kind}: ep {a.source_episode} / {a.source_strategy}" + (
        " +ff" if a.feedforward else ""
    )
    layout.update(
        shapes=shapes,
        showlegend=True,
        legend={"orientation": "h", "y": -0.06, "font": {"size": 8}},
        margin={"l": 34, "r": 8, "t": 62, "b": 20},
        font={"size": 9},
        title={"text": f"{title}<br><sup>{SIM_NOTE if a.simulated else ''}</sup>", "x": 0.02},
    )
    for ann in layout.get("annotations", []):
        ann["font"] = {"size": 10}
    layout["xaxis4"]["title"] = {"text": "log time [s] (shaded: trajectory phase)", "standoff": 2}
    return {"data": data, "layout": layout}


__all__ = ["STEP", "TITLES", "hardware_log_figure"]
