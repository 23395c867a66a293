"""Playback of an execution: configurations at any time, and the series the workbench plots.

An :class:`Execution` is either a stored oracle execution (``EpisodeResult.exec_q`` at 50 ms,
nan after a rollout that stopped early) or a fresh :class:`RolloutRecord` (100 Hz). Between
samples positions and joints are interpolated linearly and the base quaternion by normalised
linear interpolation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from ambit_lab.control.record import RolloutRecord
from ambit_lab.control.recruitment import recruitment_onset_s
from ambit_lab.control.tolerance import TOLERANCES
from ambit_lab.model import Robot
from ambit_lab.model.support import signed_margin
from ambit_lab.oracle.episode import EpisodeResult
from ambit_lab.tasks import Task
from ambit_lab.viz.plot_cursor import axis_suffix, subplot_layout


@dataclass(frozen=True, eq=False)
class Execution:
    """An executed trajectory (pinocchio layout: base position 3, quaternion xyzw 4, joints).

    Attributes:
        t_s: sample times (E,) [s], only the finite prefix of a stopped rollout.
        q: configurations (E, nq).
        label: what was executed, e.g. ``"candidate 07 (dataset)"``.
        t_rec_s: recruitment onset [s] (inf: never).
        record: the full rollout record when it was run here (None for dataset executions).
        stopped_early: the rollout ended before the task did.
    """

    t_s: np.ndarray
    q: np.ndarray
    label: str
    t_rec_s: float
    record: RolloutRecord | None = None
    stopped_early: bool = False

    @classmethod
    def from_episode(cls, ep: EpisodeResult, k: int) -> Execution:
        """Candidate k's stored execution (the finite prefix of ``exec_q[k]``)."""
        q = np.asarray(ep.exec_q[k], dtype=float)
        finite = np.all(np.isfinite(q), axis=1)
        n = int(np.argmin(finite)) if not finite.all() else len(q)
        n = max(n, 1)
        return cls(
            t_s=np.asarray(ep.exec_t_s[:n], dtype=float),
            q=q[:n],
            label=f"candidate {k:02d} (dataset)",
            t_rec_s=float(ep.t_rec_s[k]),
            stopped_early=n < len(q),
        )

    @classmethod
    def from_record(cls, rec: RolloutRecord, robot: Robot, label: str) -> Execution:
        """A rollout run here (its recruitment onset computed from the executed body)."""
        waist = rec.q[:, robot.index.waist_q]
        t_rec = recruitment_onset_s(rec.t_s, rec.T_world_pelvis, waist)
        return cls(
            t_s=np.asarray(rec.t_s, dtype=float),
            q=np.asarray(rec.q, dtype=float),
            label=label,
            t_rec_s=float(t_rec),
            record=rec,
            stopped_early=bool(rec.meta.get("stopped_early", False)),
        )

    @property
    def t_end_s(self) -> float:
        """Last executed time [s]."""
        return float(self.t_s[-1])

    def q_at(self, t_s: float) -> np.ndarray:
        """Configuration (nq,) at time ``t_s`` [s], clamped to the executed span."""
        t = min(max(t_s, float(self.t_s[0])), self.t_end_s)
        i = int(np.clip(np.searchsorted(self.t_s, t, side="right") - 1, 0, len(self.t_s) - 1))
        if i == len(self.t_s) - 1:
            return self.q[i].copy()
        a = (t - self.t_s[i]) / (self.t_s[i + 1] - self.t_s[i])
        q0, q1 = self.q[i], self.q[i + 1]
        q = (1.0 - a) * q0 + a * q1
        quat1 = q1[3:7] if float(q0[3:7] @ q1[3:7]) >= 0.0 else -q1[3:7]
        quat = (1.0 - a) * q0[3:7] + a * quat1
        q[3:7] = quat / np.linalg.norm(quat)
        return q


class Series(NamedTuple):
    """What the workbench plots of an execution, at its samples (E,).

    Attributes:
        t_s: times (E,) [s].
        err_pos_m: hand position errors (E, 2) [m] (left, right) against the task targets.
        com_support_margin_m: CoM projection margin (E,) [m] to the initial support polygon
            (> 0 inside).
        pelvis_speed_mps: pelvis linear speed (E,) [m/s].
    """

    t_s: np.ndarray
    err_pos_m: np.ndarray
    com_support_margin_m: np.ndarray
    pelvis_speed_mps: np.ndarray


def execution_series(robot: Robot, task: Task, ex: Execution) -> Series:
    """The plotted series of ``ex``: from its record when it has one, else by forward
    kinematics of the stored configurations (uses ``robot.pin_data``: not thread-safe)."""
    speed = np.zeros(len(ex.t_s))
    if len(ex.t_s) > 1:
        speed = np.linalg.norm(np.gradient(ex.q[:, :3], ex.t_s, axis=0), axis=1)
    if ex.record is not None:
        rec = ex.record
        return Series(rec.t_s, rec.err_pos_m, rec.com_support_margin_m, speed)
    q_home = robot.q_home
    T0 = [robot.T_world_frame(q_home, f) for f in robot.cfg.hand_frames]
    targets = np.stack(task.targets_world(T0[0], T0[1], ex.t_s), axis=1)  # (E, 2, 4, 4)
    hull = robot.support_polygon(ex.q[0])
    err = np.zeros((len(ex.t_s), 2))
    margin = np.zeros(len(ex.t_s))
    for i, q in enumerate(ex.q):
        for h, frame in enumerate(robot.cfg.hand_frames):
            err[i, h] = np.linalg.norm(robot.T_world_frame(q, frame)[:3, 3] - targets[i, h, :3, 3])
        margin[i] = signed_margin(robot.p_world_com(q)[:2], hull)
    return Series(ex.t_s, err, margin, speed)


def line_trace(t: list[float], y: np.ndarray, name: str, row: int, **line: str) -> dict[str, Any]:
    """One line of an execution figure (plotly JSON): ``y`` (E,) at times ``t`` [s] in subplot
    ``row`` (0: hand errors, 1: CoM margin, 2: pelvis speed), ``line`` its style (``color``,
    ``dash``)."""
    sfx = axis_suffix(row)
    return {
        "type": "scatter",
        "x": t,
        "y": np.asarray(y, dtype=float).tolist(),
        "name": name,
        "line": line,
        "xaxis": f"x{sfx}",
        "yaxis": f"y{sfx}",
    }


def execution_figure(
    series: Series, tolerance: str, t_sat_s: float | None, t_rec_s: float | None
) -> dict[str, Any]:
    """Three stacked plots: hand errors against the tolerance, CoM margin, pelvis speed, with
    vertical markers at t_sat and t_rec (when finite).

    The figure's plotly JSON (a dict, as ``go.Figure(fig)`` takes it), built on a cached subplot
    layout (``subplot_layout``) with explicit shapes: ``make_subplots`` with
    ``add_hline``/``add_vline`` took about 200 ms a figure, ``go.Figure(..., _validate=False)``
    about 23 ms (its deep copies), the dict well under 1 ms; each held the server's GIL at every
    episode load and closed loop."""
    tol = {t.name: t for t in TOLERANCES}[tolerance]
    layout = subplot_layout(3, 1, ("", "", ""), v_gap=0.06)
    t = np.asarray(series.t_s, dtype=float).tolist()

    data = [
        line_trace(t, 100 * series.err_pos_m[:, 0], "left hand [cm]", 0, color="#1f77b4"),
        line_trace(t, 100 * series.err_pos_m[:, 1], "right hand [cm]", 0, color="#d62728"),
        line_trace(t, 100 * series.com_support_margin_m, "CoM margin [cm]", 1, color="#2ca02c"),
        line_trace(t, series.pelvis_speed_mps, "pelvis [m/s]", 2, color="#9467bd"),
    ]
    shapes: list[dict[str, object]] = [
        {
            "type": "line",
            "xref": f"x{axis_suffix(row)} domain",
            "yref": f"y{axis_suffix(row)}",
            "x0": 0.0,
            "x1": 1.0,
            "y0": y,
            "y1": y,
            "line": {"color": "grey", "dash": dash},
        }
        for row, y, dash in ((0, 100 * tol.pos_m, "dash"), (1, 0.0, "dot"))
    ]
    annotations: list[dict[str, object]] = []
    for name, value, color in (("t_sat", t_sat_s, "#ff7f0e"), ("t_rec", t_rec_s, "#17becf")):
        if value is None or not math.isfinite(value):
            continue
        for row in range(3):
            sfx = axis_suffix(row)
            shapes.append(
                {
                    "type": "line",
                    "xref": f"x{sfx}",
                    "yref": f"y{sfx} domain",
                    "x0": value,
                    "x1": value,
                    "y0": 0.0,
                    "y1": 1.0,
                    "line": {"color": color, "dash": "dash"},
                }
            )
        annotations.append(
            {
                "text": name,
                "x": value,
                "xref": "x",
                "y": 1.0,
                "yref": "y domain",
                "showarrow": False,
                "xanchor": "left",
                "yanchor": "top",
            }
        )
    for row, title in enumerate(("err [cm]", "CoM [cm]", "v [m/s]")):
        layout.setdefault(f"yaxis{axis_suffix(row)}", {})["title"] = {"text": title}
    layout.setdefault(f"xaxis{axis_suffix(2)}", {})["title"] = {"text": "t [s]"}
    layout.update(
        shapes=shapes,
        annotations=annotations,
        height=420,
        margin={"l": 40, "r": 10, "t": 10, "b": 30},
        legend={"orientation": "h", "y": 1.08, "font": {"size": 9}},
        font={"size": 9},
    )
    return {"data": data, "layout": layout}


__all__ = ["Execution", "Series", "execution_figure", "execution_series", "line_trace"]
