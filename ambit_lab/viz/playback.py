"""Playback of an execution: configurations at any time, and the series the workbench plots.

An :class:`Execution` is either a stored oracle execution (``EpisodeResult.exec_q`` at 50 ms,
nan after a rollout that stopped early) or a fresh :class:`RolloutRecord` (100 Hz). Between
samples positions and joints are interpolated linearly and the base quaternion by normalised
linear interpolation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from ambit_lab.control.record import RolloutRecord
from ambit_lab.control.recruitment import recruitment_onset_s
from ambit_lab.control.tolerance import TOLERANCES
from ambit_lab.model import Robot
from ambit_lab.model.support import signed_margin
from ambit_lab.oracle.episode import EpisodeResult
from ambit_lab.tasks import Task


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


def execution_figure(
    series: Series, tolerance: str, t_sat_s: float | None, t_rec_s: float | None
) -> go.Figure:
    """Three stacked plots: hand errors against the tolerance, CoM margin, pelvis speed, with
    vertical markers at t_sat and t_rec (when finite)."""
    tol = {t.name: t for t in TOLERANCES}[tolerance]
    fig = make_subplots(rows=3, cols=1, shared_xaxes=True, vertical_spacing=0.06)
    t = series.t_s
    for h, (name, color) in enumerate((("left", "#1f77b4"), ("right", "#d62728"))):
        fig.add_trace(
            go.Scatter(
                x=t, y=100 * series.err_pos_m[:, h], name=f"{name} hand [cm]", line_color=color
            ),
            row=1,
            col=1,
        )
    fig.add_hline(y=100 * tol.pos_m, line_dash="dash", line_color="grey", row=1, col=1)
    fig.add_trace(
        go.Scatter(
            x=t, y=100 * series.com_support_margin_m, name="CoM margin [cm]", line_color="#2ca02c"
        ),
        row=2,
        col=1,
    )
    fig.add_hline(y=0.0, line_dash="dot", line_color="grey", row=2, col=1)
    fig.add_trace(
        go.Scatter(x=t, y=series.pelvis_speed_mps, name="pelvis [m/s]", line_color="#9467bd"),
        row=3,
        col=1,
    )
    for name, value, color in (("t_sat", t_sat_s, "#ff7f0e"), ("t_rec", t_rec_s, "#17becf")):
        if value is not None and math.isfinite(value):
            fig.add_vline(x=value, line_color=color, line_dash="dash", annotation_text=name)
    fig.update_yaxes(title_text="err [cm]", row=1, col=1)
    fig.update_yaxes(title_text="CoM [cm]", row=2, col=1)
    fig.update_yaxes(title_text="v [m/s]", row=3, col=1)
    fig.update_xaxes(title_text="t [s]", row=3, col=1)
    fig.update_layout(
        height=420,
        margin={"l": 40, "r": 10, "t": 10, "b": 30},
        legend={"orientation": "h", "y": 1.08, "font": {"size": 9}},
        font={"size": 9},
    )
    return fig


__all__ = ["Execution", "Series", "execution_figure", "execution_series"]
