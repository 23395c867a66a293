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
# # E4: closed-loop success and anticipation (paper Sec. V-D, Table IV, Fig. 5)
#
# Runs the receding-horizon planner and the reactive tracker B1 in full dynamics on held-out
# solvable R1 episodes (the shipped held-out set `data/heldout/r1_main.json` and the shipped
# checkpoints), then shows the table and figure of `results/e4/` (the small-scale run). At the
# tiny scale the live run is one episode and three rows. Every number is computed by
# `ambit_lab.experiments`; this notebook only calls it.

# %%
import tempfile
from pathlib import Path

from IPython.display import Markdown, display

from ambit_lab.experiments.closed_loop import RUNS_JSONL, read_runs_jsonl
from ambit_lab.experiments.closed_loop_run import ClosedLoopCfg, run_closed_loop, select_rows
from ambit_lab.experiments.closed_loop_table import table_markdown
from ambit_lab.experiments.e4 import TABLE_JSON, TABLE_MD, e4_rows
from ambit_lab.experiments.figures import closed_loop_figure
from ambit_lab.experiments.scale import scale_from_env
from ambit_lab.provenance import REPO, RESULTS

scale = scale_from_env("small")
print("scale:", scale.name)

# %% [markdown]
# ## A live run: ours (soft + fallback), ours single plan, B1

# %%
out = Path(tempfile.mkdtemp()) / "e4"
rows = select_rows(e4_rows(), ("ours", "ours_single", "b1"))
n = 1 if scale.name == "tiny" else 4
live = run_closed_loop("e4", out, rows, ClosedLoopCfg(scale=scale.name, episodes=n, seeds=1))
display(Markdown(table_markdown(live).split("## First failure")[0]))

# %% [markdown]
# ## The committed E4 table and figure (`ambit exp run e4 --robot r1 --scale small`)

# %%
import json

table = RESULTS / "e4" / TABLE_MD
if table.is_file():
    display(Markdown(table.read_text()))
    result = json.loads((RESULTS / "e4" / TABLE_JSON).read_text())
    fig = closed_loop_figure(result, read_runs_jsonl(RESULTS / "e4" / RUNS_JSONL), "E4")
    fig.show()
else:
    print(
        f"no {table.relative_to(REPO)} yet: ambit exp run e4 --robot r1 --scale small "
        "--out results/e4"
    )
