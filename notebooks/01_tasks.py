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
# # The task suite, the frozen body and the reactive B1
#
# One episode of each of the five families, drawn in 3-D (hand target paths from the R1's home
# hand poses); for each, the frozen-body counterfactual's hand error with t_sat marked, and the
# kinematic B1 run's error beside it. The shard-level figures (`ambit tasks stats`) are in
# `results/tasks/`.

# %%
import json

import numpy as np
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from ambit_lab.control import STRICT, frozen_body_t_sat_s, hand_references, track
from ambit_lab.model import load_robot
from ambit_lab.provenance import RESULTS
from ambit_lab.tasks import FAMILY_NAMES, TaskSuiteCfg, sample_task

robot = load_robot("r1")
rng = np.random.default_rng(0)
tasks = {family: sample_task(TaskSuiteCfg(), family, rng) for family in FAMILY_NAMES}

# %% [markdown]
# ## Hand target paths (world frame; the robot's home hand poses are the starts)

# %%
fig = go.Figure()
for family, task in tasks.items():
    t = task.control_times_s(0.01)
    refs = hand_references(robot, task, t, robot.q_home)
    for h, side in enumerate(("left", "right")):
        p = refs.T_world_hand[:, h, :3, 3]
        fig.add_trace(
            go.Scatter3d(x=p[:, 0], y=p[:, 1], z=p[:, 2], mode="lines", name=f"{family} {side}")
        )
fig.update_layout(scene_aspectmode="data", height=600, title="one episode per family")
fig

# %% [markdown]
# ## Frozen body against B1: hand position error, t_sat marked

# %%
fig = make_subplots(rows=len(tasks), cols=1, shared_xaxes=False, subplot_titles=list(tasks))
for row, task in enumerate(tasks.values(), start=1):
    t_sat, frozen = frozen_body_t_sat_s(robot, task)
    b1 = track(robot, task, "b1")
    fig.add_trace(
        go.Scatter(
            x=frozen.t_s,
            y=frozen.err_pos_m.max(axis=1),
            name="frozen body",
            line_color="firebrick",
            showlegend=row == 1,
        ),
        row=row,
        col=1,
    )
    fig.add_trace(
        go.Scatter(
            x=b1.t_s,
            y=b1.err_pos_m.max(axis=1),
            name="B1 (kinematic)",
            line_color="royalblue",
            showlegend=row == 1,
        ),
        row=row,
        col=1,
    )
    fig.add_hline(y=STRICT.pos_m, line_dash="dot", row=row, col=1)
    if np.isfinite(t_sat):
        fig.add_vline(x=t_sat, line_dash="dash", line_color="gray", row=row, col=1)
fig.update_layout(height=250 * len(tasks), title="hand position error [m] (worst hand)")
fig

# %% [markdown]
# ## Shard figures (3000-episode main shard), from `results/tasks/`

# %%
path = RESULTS / "tasks" / "r1_main_stats.json"
if path.is_file():
    stats = json.loads(path.read_text())
    print(
        {
            k: stats[k]
            for k in (
                "episodes",
                "frozen_exceed_strict_frac",
                "t_sat_median_s",
                "b1_kinematic_mild_frac",
            )
        }
    )
