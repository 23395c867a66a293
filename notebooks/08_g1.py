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
# # G1: the second platform (paper Sec. V-E)
#
# The Unitree G1 with its waist pitch and two distal wrist joints locked (5-DoF arms, roll and
# yaw waist: the R1's kinematic class), every hyperparameter transferred from the R1 unchanged.
# A live cell runs the reactive tracker B1 in full dynamics on one G1 task of the main suite;
# then the committed G1 results (`results/g1/`: E0, E1/E2 headline, E4 headline rows) beside
# the paper's. Every number is computed by the library; this notebook only calls it.

# %%
from IPython.display import Markdown, display

from ambit_lab.control.track import frozen_body_t_sat_s
from ambit_lab.model import load_robot
from ambit_lab.planner.methods import MethodCfg, run_method
from ambit_lab.provenance import RESULTS
from ambit_lab.tasks import make_shard, shard_spec

g1 = load_robot("g1")
print(g1, f"mass {g1.mass_kg:.1f} kg")
task = make_shard("g1", shard_spec("main").cfg, 0, 3).task(2)
t_sat, _ = frozen_body_t_sat_s(g1, task)
print(task.task_id, task.family, f"T = {task.duration_s:.2f} s, frozen-body t_sat = {t_sat:.2f} s")

# %% [markdown]
# ## B1 on that task, in full dynamics (torque QP, MuJoCo)

# %%
record, summary = run_method(g1, task, MethodCfg(method="b1"))
print({k: summary[f"success_{k}"] for k in ("strict", "mild", "loose")})
print(f"worst hand error {100 * summary['worst_pos_err_m']:.1f} cm, fell: {summary['fell']}")

# %% [markdown]
# ## The committed G1 results

# %%
for name in ("table_e0.md", "table_e4.md", "README.md"):
    path = RESULTS / "g1" / name
    if path.is_file():
        display(Markdown(path.read_text().split("## Paired")[0]))
    else:
        print(f"no {path.name} yet (see results/README.md for the commands)")
