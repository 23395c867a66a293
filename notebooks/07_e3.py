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
# # E3: zero-shot constraint shift (paper Sec. V-E, Table V)
#
# The five test-time shifts (torso obstacle, pelvis keep-out, reduced waist range, no forward
# lean, 0.75 kg per wrist), as constraint objects relative to the R1's home pose; a live run of
# ours and B1 under one shift; then the committed table and figure of `results/e3/`. Every
# number is computed by `ambit_lab.experiments`; this notebook only calls it.

# %%
import json
import tempfile
from pathlib import Path

from IPython.display import Markdown, display

from ambit_lab.experiments.closed_loop_run import ClosedLoopCfg, run_closed_loop, select_rows
from ambit_lab.experiments.e3 import (
    METHOD_LABELS,
    SHIFT_LABELS,
    TABLE_JSON,
    TABLE_MD,
    e3_rows,
    e3_shifts,
    shift_matrix_markdown,
)
from ambit_lab.experiments.figures import shift_figure
from ambit_lab.experiments.scale import scale_from_env
from ambit_lab.model import load_robot
from ambit_lab.provenance import REPO, RESULTS

scale = scale_from_env("small")
robot = load_robot("r1")
for name, shift in e3_shifts(robot).items():
    print(f"{name:8s}", json.dumps(shift.to_dict()))

# %% [markdown]
# ## A live run: the pelvis keep-out, ours against B1 with the box as a QP bound

# %%
out = Path(tempfile.mkdtemp()) / "e3"
rows = select_rows(e3_rows(robot), ("keepout__ours", "keepout__b1"))
n = 1 if scale.name == "tiny" else 4
live = run_closed_loop("e3", out, rows, ClosedLoopCfg(scale=scale.name, episodes=n, seeds=1))
display(Markdown(shift_matrix_markdown(live)))

# %% [markdown]
# ## The committed E3 table and figure (`ambit exp run e3 --robot r1 --scale small`)

# %%
table = RESULTS / "e3" / TABLE_MD
if table.is_file():
    display(Markdown(table.read_text()))
    result = json.loads((RESULTS / "e3" / TABLE_JSON).read_text())
    shift_figure(result, SHIFT_LABELS, METHOD_LABELS).show()
else:
    print(
        f"no {table.relative_to(REPO)} yet: ambit exp run e3 --robot r1 --scale small "
        "--out results/e3"
    )
