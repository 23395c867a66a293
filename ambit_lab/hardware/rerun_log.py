"""A rerun recording (``.rrd``) of an encoder log against its plan.

Entities (timeline ``t``, seconds since the first command sample):

- ``world/plan/hands/{left,right}``: planned hand paths (static line strips) and
  ``world/measured/hands``: the hands from the encoders (points over time), feet fixed;
- ``world/{plan,measured}/pelvis``: the pelvis, the same way;
- ``plots/pelvis_excursion_cm/{cmd,meas}``, ``plots/hand_err_mm/{left,right}``;
- ``plots/joints/<name>/{plan,meas}`` [rad] for every joint.

Open it with ``rerun FILE.rrd``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import rerun as rr

from ambit_lab.hardware.analysis import HardwareAnalysis
from ambit_lab.hardware.command_file import CommandFile
from ambit_lab.hardware.log_schema import EncoderLog


def write_rrd(
    log: EncoderLog, cmd: CommandFile, analysis: HardwareAnalysis, path: str | Path
) -> Path:
    """Write the recording of ``log`` against ``cmd`` (with its ``analysis``) to ``path``."""
    path = Path(path)
    kind = "SIMULATED" if log.header.simulated else "robot"
    rec = rr.RecordingStream(f"ambit_hw_{cmd.sha256[:12]}")
    rec.save(path)
    s = analysis.series
    times = rr.TimeColumn("t", duration=s.t_s)
    rec.log(
        "info",
        rr.TextDocument(
            f"{kind} log of command {cmd.sha256}\nepisode {cmd.header.source_episode}, "
            f"strategy {cmd.header.source_strategy}, supported={log.header.supported}"
        ),
        static=True,
    )
    for h, side in enumerate(("left", "right")):
        rec.log(
            f"world/plan/hands/{side}",
            rr.LineStrips3D([s.p_world_hand_cmd_m[:, h]], colors=[[120, 120, 120]]),
            static=True,
        )
        rec.send_columns(
            f"world/measured/hands/{side}",
            indexes=[times],
            columns=rr.Points3D.columns(positions=s.p_world_hand_meas_m[:, h]).partition(
                np.ones(len(s.t_s), dtype=int)
            ),
        )
        rec.send_columns(
            f"plots/hand_err_mm/{side}",
            indexes=[times],
            columns=rr.Scalars.columns(scalars=1e3 * s.hand_err_m[:, h]),
        )
    rec.log(
        "world/plan/pelvis",
        rr.LineStrips3D([s.p_world_pelvis_cmd_m], colors=[[120, 120, 120]]),
        static=True,
    )
    rec.send_columns(
        "world/measured/pelvis",
        indexes=[times],
        columns=rr.Points3D.columns(positions=s.p_world_pelvis_meas_m).partition(
            np.ones(len(s.t_s), dtype=int)
        ),
    )
    for key, series in (("cmd", s.pelvis_cmd_m), ("meas", s.pelvis_meas_m)):
        rec.send_columns(
            f"plots/pelvis_excursion_cm/{key}",
            indexes=[times],
            columns=rr.Scalars.columns(scalars=100 * series),
        )
    q_plan = log.q_rad + s.joint_err_rad
    for j, name in enumerate(log.header.joint_names):
        for key, series in (("plan", q_plan[:, j]), ("meas", log.q_rad[:, j])):
            rec.send_columns(
                f"plots/joints/{name}/{key}",
                indexes=[times],
                columns=rr.Scalars.columns(scalars=series),
            )
    rec.flush()
    return path
