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
# # ambit-lab quickstart: the two robots
#
# Load the Unitree R1 and the Unitree G1 (24 movable joints each), look at their home posture,
# and print the figures that say the MuJoCo scene (which executes) and the pinocchio model
# (which plans and controls) are the same robot. Every number below is computed by
# `ambit_lab.model`; this notebook only calls it.

# %%
import pandas as pd

from ambit_lab.model import load_robot
from ambit_lab.model.checks import consistency_report
from ambit_lab.viz.plotly_robot import robot_figure

robots = {name: load_robot(name) for name in ("r1", "g1")}
print(robots)

# %% [markdown]
# ## Home posture
# Knees bent, feet flat on the floor, hands in front of the torso. Green: the sole corners and
# the support polygon; the marker inside it is the CoM projection.

# %%
robot_figure(robots["r1"], title="Unitree R1 at home")

# %%
robot_figure(robots["g1"], title="Unitree G1 (waist pitch and distal wrists locked) at home")

# %% [markdown]
# ## Joints, in the project's order

# %%
pd.DataFrame(
    [
        {
            "joint": j.name,
            "group": j.group,
            "tau max [N m]": j.tau_max_nm,
            "v max [rad/s]": j.v_max_radps,
            "home [rad]": j.home_rad,
        }
        for j in robots["r1"].cfg.joints
    ]
)

# %% [markdown]
# ## Consistency figures
# FK of hands and sole corners over random configurations, masses, inverse dynamics (no
# contacts), arm Jacobian ranks, the smallest singular value of the 12 x 12 arms + waist system
# (the paper: median 5e-3 on the R1) and the dimension of the pelvis null space.

# %%
keys = [
    "n_joints",
    "fk_max_err_m",
    "mass_mjcf_kg",
    "mass_pin_kg",
    "mass_urdf_kg",
    "rnea_vs_mj_inverse_max_rel_err",
    "arm_jacobian_rank",
    "arms_waist_min_sv_median",
    "pelvis_nullspace_dim",
    "pelvis_height_home_m",
    "com_margin_home_m",
    "ok",
]
reports = {name: consistency_report(robot) for name, robot in robots.items()}
pd.DataFrame({name: {k: rep[k] for k in keys} for name, rep in reports.items()})
