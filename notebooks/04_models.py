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
# # E1/E2: the learned strategy models (paper Sec. V-B, Table II, Fig. 4)
#
# Trains a CVAE on the shipped demo dataset (`data/r1_demo`, 9 R1 oracle episodes; at the tiny
# scale only a few epochs), samples body plans for a held-out task, decodes them, executes one
# in full dynamics (soft mode, torque QP in MuJoCo) and labels it. Then it shows the E1/E2
# table of `results/e1e2/` if a run put one there. Every number is computed by
# `ambit_lab.learn`, `ambit_lab.control` and `ambit_lab.experiments`; the demo model shows the
# pipeline, not the paper's figures.

# %%
import tempfile
from pathlib import Path

from IPython.display import Markdown, display

from ambit_lab.control.rollout import rollout
from ambit_lab.control.tolerance import LOOSE
from ambit_lab.control.validity import validity_all
from ambit_lab.experiments.e1e2 import TABLE_MD
from ambit_lab.experiments.figures import plans_figure
from ambit_lab.experiments.scale import scale_from_env
from ambit_lab.experiments.train_models import train_model_set
from ambit_lab.learn import Sampler, load_checkpoint
from ambit_lab.model import load_robot
from ambit_lab.oracle.dataset import done_episodes, read_episode
from ambit_lab.provenance import REPO, RESULTS
from ambit_lab.tasks import task_from_dict

scale = scale_from_env("small")
data = REPO / "data" / "r1_demo"
print("scale:", scale)

# %% [markdown]
# ## Train a CVAE (the scale bounds the epochs)

# %%
ckpt_dir = Path(tempfile.mkdtemp()) / "models"
paths = train_model_set(data, ckpt_dir, seed=0, scale=scale.name, models=("cvae",))
ckpt = load_checkpoint(paths["cvae"], robot="r1")
print(ckpt, "epochs:", ckpt.train["epochs"], "best val loss:", ckpt.train["best_val_loss"])
print("held-out test episodes:", ckpt.split.test)

# %% [markdown]
# ## Sample and decode K body plans for a held-out task at t0 = 0

# %%
episode = ckpt.split.test[0]
task = task_from_dict(read_episode(done_episodes(data)[episode]).meta["task"])
sampler = Sampler(ckpt)
batch = sampler.sample(task, k=4, t0_s=0.0, seed=0)
print(task.task_id, task.family, f"{task.duration_s:.2f} s:", batch.z_dev.shape, "(K, N, 8)")
plans_figure(batch.t_s, batch.z_dev, title=f"4 CVAE plans for episode {episode}")

# %% [markdown]
# ## Execute the first plan in full dynamics and label it

# %%
robot = load_robot("r1")
strategy = sampler.strategies(batch)[0]
record = rollout(
    robot, task, "soft", strategy=strategy, measure_bare_physics=False, stop_on_failure=LOOSE
)
for name, v in validity_all(record, robot).items():
    print(f"{name:6s} valid: {v.valid}  failed: {v.failed}")

# %% [markdown]
# ## The E1/E2 table
# Made by `ambit exp train-models` then `ambit exp run e1e2` (see README.md); shown here when
# `results/e1e2/` holds one.

# %%
table = RESULTS / "e1e2" / TABLE_MD
if table.is_file():
    display(Markdown(table.read_text()))
else:
    print(
        f"no {table.relative_to(REPO)} yet; make it with\n"
        "  ambit exp train-models --data DATA --seed 0 --out runs/models\n"
        "  ambit exp run e1e2 --robot r1 --scale small --data DATA --ckpt-dir runs/models "
        "--out results/e1e2"
    )
