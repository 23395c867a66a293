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
# # Hardware logs: a sealed command file on the supported robot (SIMULATED)
#
# A command file from `results/e5/commands` (a sealed joint trajectory of an executed strategy)
# is checked (seal, then the gate's inflated margins), executed on the supported robot in
# MuJoCo (pelvis held, joint PD at the hardware gains, 500 Hz, encoder noise) with and without
# gravity feed-forward, written as an encoder log, read back, and analysed against the plan as
# in Sec. V-F of the paper. **The logs are simulated, not robot data.** With a real log, replace
# the simulation cell by `read_log(path)` (or `import_csv` / `import_mcap`). Every number below
# is computed by `ambit_lab.hardware`; this notebook only calls it.

# %%
import os
import tempfile
from pathlib import Path

import ambit_lab
from ambit_lab.hardware import (
    RobotMismatch,
    SupportedSimCfg,
    analyze,
    feedforward_effect,
    gate_command,
    load_command_file,
    read_log,
    results_table,
    simulate_supported,
    write_log,
)
from ambit_lab.hardware.figures import feedforward_figure, gravity_offset_figure, hardware_figure
from ambit_lab.hardware.rerun_log import write_rrd
from ambit_lab.model import load_robot

SCALE = os.environ.get("AMBIT_SCALE", "small")
root = Path(ambit_lab.__file__).resolve().parents[1]  # the checkout
commands = sorted((root / "results" / "e5" / "commands").glob("*.json"))
files = [root / "results" / "e5" / "commands" / "ep5_b1.json"] if SCALE == "tiny" else commands
robot = load_robot("r1")
work = Path(tempfile.mkdtemp(prefix="ambit_hw_"))

# %% [markdown]
# ## The seal and the gate
# Loading verifies the seal first; the gate then re-checks every sample against the inflated
# margins (balance x1.5, joint limits -10%, velocity x0.5, torque x0.6 by inverse dynamics).

# %%
cmds = []
for path in files:
    cmd = load_command_file(path)
    report = gate_command(robot, cmd)
    print(cmd, "PASS" if report.passed else [f.message() for f in report.failures])
    if report.passed:  # a refused file is never executed
        cmds.append(cmd)

# %% [markdown]
# ## Simulate on the supported robot, write and read back the logs

# %%
logs = {}
for cmd in cmds:
    for ff in (False, True):
        log = simulate_supported(robot, cmd, SupportedSimCfg(feedforward=ff))
        path = write_log(log, work / f"{cmd.sha256[:12]}_{'ff' if ff else 'pd'}.parquet")
        logs[(cmd.sha256, ff)] = read_log(path)
print(next(iter(logs.values())))

# %% [markdown]
# ## Analysis: the Table V figures

# %%
by_sha = {c.sha256: c for c in cmds}
analyses = {key: analyze(robot, log, by_sha[key[0]]) for key, log in logs.items()}
results_table(list(analyses.values()))

# %% [markdown]
# ## Figures: pelvis excursion and hand error; the gravity offset; feed-forward

# %%
pd_runs = [a for (_, ff), a in analyses.items() if not ff]
ff_runs = [a for (_, ff), a in analyses.items() if ff]
hardware_figure(pd_runs)

# %%
gravity_offset_figure(pd_runs[0], robot.index.groups)

# %%
feedforward_figure([feedforward_effect(a, b) for a, b in zip(pd_runs, ff_runs, strict=True)])

# %% [markdown]
# ## A robot that is not the model
# The same file on a simulated robot whose link masses and CoMs, joint friction and armature,
# encoder offsets, control delay and torque constants differ from the planning model
# (`RobotMismatch`; ranges and reasons in `ambit_lab.hardware.mismatch`). The feed-forward is
# still the nominal model's, as on hardware, so it removes less of the arm error (E5 runs this
# for every file: `ambit exp run e5`).

# %%
mismatch = RobotMismatch(seed=0)
ff_ratio = {}
for name, mm in (("nominal", None), ("mismatch", mismatch)):
    pair = [
        analyze(
            robot,
            simulate_supported(robot, cmds[0], SupportedSimCfg(feedforward=ff, mismatch=mm)),
            cmds[0],
        )
        for ff in (False, True)
    ]
    ff_ratio[name] = round(feedforward_effect(*pair)["median_ratio"], 3)
ff_ratio

# %% [markdown]
# ## The rerun view of the log against the plan
# The recording holds the planned and measured hand and pelvis paths (feet fixed), the errors
# and every joint's plan and encoder trace. Open it with `rerun <file>`; in a notebook with
# `rerun-notebook` installed it is shown inline.

# %%
key = next(iter(logs))
rrd = write_rrd(logs[key], by_sha[key[0]], analyses[key], work / "log_vs_plan.rrd")
print(f"rerun {rrd}  ({rrd.stat().st_size / 1e6:.1f} MB)")
try:
    import rerun as rr
    import rerun_notebook  # noqa: F401

    rr.notebook_show()
except ImportError:
    print("rerun-notebook is not installed: open the file with the rerun viewer")
