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
# # E5: hardware execution on a robot that is not the model (paper Sec. V-F), SIMULATED
#
# Runs E5 at the scale of `AMBIT_SCALE` (tiny: one command file) into a temporary folder:
# oracle-style strategies executed in full dynamics, sealed into command files, gated, and
# executed on the *simulated* supported robot, nominal (the planning model) and mismatched
# (link masses and CoMs, friction, armature, encoder offsets, a control delay), with and
# without gravity feed-forward. Then the committed comparison of `results/e5/` beside the
# paper's 10.6 mm, 13% and "halves". **The logs are simulated, not robot data.** Notebook 05
# analyses one log step by step; this one is the experiment.

# %%
import json
import tempfile
from pathlib import Path

from IPython.display import Markdown, display

from ambit_lab.experiments.e5 import TABLE_MD, E5Cfg, comparison_markdown, run_e5
from ambit_lab.experiments.scale import scale_from_env
from ambit_lab.provenance import RESULTS

scale = scale_from_env("small")
out = Path(tempfile.mkdtemp()) / "e5"
summary = run_e5(out, E5Cfg(robot="r1", scale=scale.name), progress=False)
print(
    sum(c["executed"] for c in summary["candidates"]),
    "files executed,",
    summary["n_refused"],
    "refused",
)
display(Markdown(comparison_markdown(summary)))

# %% [markdown]
# ## The committed E5 (`ambit exp run e5 --robot r1 --scale small --out results/e5`)

# %%
committed = RESULTS / "e5" / "summary.json"
if committed.is_file():
    display(Markdown(comparison_markdown(json.loads(committed.read_text()))))
    display(Markdown((RESULTS / "e5" / TABLE_MD).read_text().split("## One row per log")[0]))
