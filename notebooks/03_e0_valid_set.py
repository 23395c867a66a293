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
# # E0: the valid strategy set (paper Sec. V-A)
#
# Reads the committed E0 figures (`results/e0/`, from a run of the oracle on the main shard) and,
# at the tiny scale, also runs a tiny oracle on two episodes with five candidates each, so the
# whole pipeline executes here. Every number is computed by `ambit_lab.oracle`.

# %%
import json
import tempfile
from pathlib import Path

from ambit_lab.experiments.e0_figures import counts_figure, validity_curves_figure
from ambit_lab.experiments.e0_stats import e0_stats
from ambit_lab.oracle.candidates import CandidateCfg
from ambit_lab.oracle.dataset import load_dataset
from ambit_lab.oracle.episode import OracleCfg
from ambit_lab.oracle.runner import run_oracle
from ambit_lab.provenance import RESULTS
from ambit_lab.tasks import TaskSuiteCfg, make_shard

committed = RESULTS / "e0" / "e0_r1_main.json"

# %% [markdown]
# ## A tiny oracle run (2 episodes x 5 candidates)

# %%
out = Path(tempfile.mkdtemp()) / "oracle"
shard = make_shard("r1", TaskSuiteCfg(duration_range_s=(3.0, 3.0)), seed=0, count=2)
tiny = OracleCfg(candidates=CandidateCfg(n_warp=1, n_nullspace=1, n_sobol=1, n_offset=1))
run_oracle(shard, out, episodes=[0, 1], cfg=tiny, workers=1, progress=False)
_, episodes = load_dataset(out)
tiny_stats = e0_stats(list(episodes.values()))
print({t: tiny_stats[t]["valid_per_episode_mean"] for t in ("strict", "mild", "loose")})

# %% [markdown]
# ## The committed E0 figures and the two validity curves

# %%
stats = json.loads(committed.read_text()) if committed.is_file() else tiny_stats
for tol in ("strict", "mild", "loose"):
    print(
        tol,
        {
            k: stats[tol][k]
            for k in (
                "valid_per_episode_mean",
                "unsolvable_share",
                "distinct_per_solvable_mean",
                "multimodal_share_of_solvable",
                "silhouette_k2",
                "twonn_dimension",
            )
        },
    )
validity_curves_figure(stats)

# %% [markdown]
# ## Valid candidates and distinct strategies per episode (the tiny run here)

# %%
counts_figure(list(episodes.values()))
