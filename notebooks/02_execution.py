# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Full-dynamics execution: torque QP against joint PD
#
# One task of the main shard executed by B1 (the reactive whole-body diff-IK QP) in MuJoCo,
# under the whole-body torque QP and under joint-space PD. The torque QP keeps the robot up and
# tracks the kinematic reference; joint PD topples it once the body moves (paper Sec. IV-E).
# Every number is computed by `ambit_lab.control`; this notebook only calls it and plots.

# %%
import numpy as np
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from ambit_lab.control.rollout import rollout
from ambit_lab.control.tolerance import MILD
from ambit_lab.control.track import frozen_body_t_sat_s
from ambit_lab.control.validity import rollout_summary
from ambit_lab.model import load_robot
from ambit_lab.tasks import TaskSuiteCfg, sample_task

robot = load_robot("r1")
task = sample_task(TaskSuiteCfg(), "forward_reach", np.random.default_rng(3))
t_sat, _ = frozen_body_t_sat_s(robot, task)
records = {ex: rollout(robot, task, "b1", executor=ex) for ex in ("torque", "pd")}
summaries = {ex: rollout_summary(rec, robot, t_sat) for ex, rec in records.items()}
for ex, s in summaries.items():
    print(
        ex,
        "valid (mild):",
        s["validity"]["mild"]["valid"],
        "failed:",
        s["validity"]["mild"]["failed"],
        "fell:",
        s["fell"],
        f"wall {s['wall_time_s']:.2f} s",
    )

# %% [markdown]
# ## Side by side: hand error, CoM margin, vertical contact force, torques

# %%
fig = make_subplots(
    rows=4,
    cols=2,
    shared_xaxes=True,
    column_titles=["torque QP", "joint PD"],
    row_titles=["hand error [m]", "CoM margin [m]", "contact Fz [N]", "|tau| max [N m]"],
)
for col, (ex, rec) in enumerate(records.items(), start=1):
    t = rec.t_s
    for h, side in enumerate(("left", "right")):
        fig.add_trace(go.Scatter(x=t, y=rec.err_pos_m[:, h], name=f"{ex} {side}"), row=1, col=col)
    fig.add_hline(y=MILD.pos_m, line_dash="dot", row=1, col=col)
    fig.add_trace(go.Scatter(x=t, y=rec.com_support_margin_m, name=f"{ex} CoM"), row=2, col=col)
    fig.add_trace(
        go.Scatter(x=t, y=rec.f_feet_n[:, :, 2].sum(axis=1), name=f"{ex} Fz"), row=3, col=col
    )
    fig.add_trace(
        go.Scatter(x=t, y=np.abs(rec.tau_nm).max(axis=1), name=f"{ex} tau"), row=4, col=col
    )
    fig.add_vline(x=t_sat, line_dash="dash", line_color="gray", row=1, col=col)
fig.update_layout(height=900, showlegend=False, title="B1 on one forward reach (R1)")
fig

# %% [markdown]
# ## The rollout in rerun
# `export_rollout_rrd` writes link poses, hand targets, errors, CoM, contact forces and torques;
# open the file with `rerun torque.rrd`.

# %%
from ambit_lab.viz.rerun_rollout import export_rollout_rrd

path = export_rollout_rrd(records["torque"], robot, "torque.rrd", task=task, every=5)
print(path, path.stat().st_size // 1024, "KiB")
