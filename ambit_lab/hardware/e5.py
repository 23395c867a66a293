"""E5 (paper Sec. V-F) without a robot: command files from executed strategies, the gate, the
supported-robot simulation with and without gravity feed-forward, the analysis, the table and
the figures. Every log here is SIMULATED.

Executed strategies: full-dynamics rollouts (``ambit_lab.control.rollout``, torque QP in MuJoCo)
of shard episodes; only candidates valid at the mild tolerance in full dynamics and passing the
gate are executed on the supported robot. Per episode the candidates are B1 with the
planner's margins, B1 planned with hardware margins (CoM 5 cm, joint limits 0.2 rad inside), and
the latter's body path scaled (hard mode, the arms solve) to give distinct strategies.

Usage: ``python -m ambit_lab.hardware.e5 --out results/e5 [--seed 0]``.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ambit_lab.control import MILD, Strategy, WbikCfg, track
from ambit_lab.control.record import RolloutRecord
from ambit_lab.control.rollout import RolloutCfg, rollout
from ambit_lab.control.validity import validity
from ambit_lab.hardware.analysis import (
    HardwareAnalysis,
    analyze,
    feedforward_effect,
    results_table,
    table_markdown,
)
from ambit_lab.hardware.command_file import (
    command_file_from_run,
    git_revision,
    save_command_file,
)
from ambit_lab.hardware.figures import feedforward_figure, gravity_offset_figure, hardware_figure
from ambit_lab.hardware.gate import GateCfg, gate_command
from ambit_lab.hardware.log_schema import write_log
from ambit_lab.hardware.rerun_log import write_rrd
from ambit_lab.hardware.supported_sim import SupportedRobot, SupportedSimCfg
from ambit_lab.model import Robot, load_robot
from ambit_lab.tasks import Task, TaskSuiteCfg, make_shard

#: The paper's Sec. V-F figures the simulated runs are compared with.
PAPER = {
    "hand_err_median_mm": 10.6,
    "hand_err_max_mm": 24.7,
    "joint_err_median_mrad": 6.8,
    "gravity_prediction_within": 0.13,
    "ff_arm_err_median_mrad": (3.8, 2.1),
    "ff_arm_err_max_mrad": (17.5, 8.1),
    "ankle_pitch_torque_max_nm": 2.7,
    "tilt_max_rad": 0.078,
    "pelvis_undershoot": (0.08, 0.17),
}


@dataclass(frozen=True, kw_only=True)
class E5Cfg:
    """The E5 run: which episodes, how many strategies of each, the shard that holds them.

    Attributes:
        robot: robot name.
        shard_seed: seed of the task shard.
        shard_count: episodes in the shard (the family order depends on it).
        episodes: episode index -> number of strategies to execute.
        hw_com_shrink_m: support-polygon shrink the hardware candidates are planned with [m].
        hw_joint_limit_margin_rad: joint-limit margin they are planned with [rad].
        body_scales: scales of the hardware B1 body path for the extra strategies (hard mode).
        sim_seed: encoder-noise seed.
    """

    robot: str = "r1"
    shard_seed: int = 0
    shard_count: int = 20
    episodes: dict[int, int] = field(default_factory=lambda: {10: 3, 5: 2})
    hw_com_shrink_m: float = 0.05
    hw_joint_limit_margin_rad: float = 0.2
    body_scales: tuple[float, ...] = (0.6, 1.2, 0.8)
    sim_seed: int = 0


def _candidates(robot: Robot, task: Task, cfg: E5Cfg) -> dict[str, RolloutRecord]:
    """Full-dynamics executions (torque QP in MuJoCo) of the candidate strategies."""
    hw = WbikCfg(
        com_shrink_m=cfg.hw_com_shrink_m, joint_limit_margin_rad=cfg.hw_joint_limit_margin_rad
    )
    hw_roll = RolloutCfg(wbik=hw)
    base = track(robot, task, "b1", cfg=hw)
    runs = {
        "b1": rollout(robot, task, "b1", measure_bare_physics=False),
        "b1-hw": rollout(robot, task, "b1", cfg=hw_roll, measure_bare_physics=False),
    }
    T = base.T_world_pelvis
    body = Strategy.from_body_trajectory(
        base.t_s,
        T,
        base.waist_rad,
        p_world_pelvis_home_m=T[0, :3, 3],
        R_world_pelvis_home=T[0, :3, :3],
        waist_home_rad=base.waist_rad[0],
    )
    for scale in cfg.body_scales:
        scaled = Strategy(
            body.t_s,
            body.z_dev * scale,
            body.p_world_pelvis_home_m,
            body.R_world_pelvis_home,
            body.waist_home_rad,
        )
        runs[f"hard-x{scale:g}"] = rollout(
            robot, task, "hard", strategy=scaled, cfg=hw_roll, measure_bare_physics=False
        )
    return runs


def run_e5(out: Path, cfg: E5Cfg | None = None) -> dict[str, Any]:
    """Run E5 into ``out`` (see the module docstring); return the summary written there."""
    cfg = cfg or E5Cfg()
    out = Path(out)
    for sub in ("commands", "gate", "logs", "analysis", "figures"):
        (out / sub).mkdir(parents=True, exist_ok=True)
    robot = load_robot(cfg.robot)
    shard = make_shard(cfg.robot, TaskSuiteCfg(), seed=cfg.shard_seed, count=cfg.shard_count)
    gate_cfg = GateCfg()
    candidates: list[dict[str, Any]] = []
    executed: list[tuple[str, Any]] = []
    for ep, n_exec in cfg.episodes.items():
        task = shard.task(ep)
        source = f"{cfg.robot}/main/seed{cfg.shard_seed}/count{cfg.shard_count}/ep{ep}"
        n_done = 0
        for name, run in _candidates(robot, task, cfg).items():
            valid_mild = validity(run, robot, MILD).valid
            cmd = command_file_from_run(robot, run, source_episode=source, source_strategy=name)
            stem = f"ep{ep}_{name}"
            save_command_file(cmd, out / "commands" / f"{stem}.json")
            report = gate_command(robot, cmd, gate_cfg)
            (out / "gate" / f"{stem}.json").write_text(json.dumps(report.to_dict(), indent=2))
            selected = report.passed and valid_mild and n_done < n_exec
            candidates.append(
                {
                    "episode": ep,
                    "family": task.family,
                    "strategy": name,
                    "rollout_valid_mild": valid_mild,
                    "sha256": cmd.sha256,
                    "gate": "pass" if report.passed else "refused",
                    "reasons": [f.message() for f in report.failures],
                    "executed": selected,
                }
            )
            if selected:
                executed.append((stem, cmd))
                n_done += 1
    analyses: dict[str, HardwareAnalysis] = {}
    timings: dict[str, float] = {}
    for stem, cmd in executed:
        for ff in (False, True):
            sim = SupportedRobot(robot, SupportedSimCfg(feedforward=ff, seed=cfg.sim_seed))
            t0 = time.perf_counter()
            log = sim.run(cmd, gate=gate_cfg)
            timings[f"{stem}_{'ff' if ff else 'pd'}_sim_s"] = time.perf_counter() - t0
            key = f"{stem}_{'ff' if ff else 'pd'}"
            write_log(log, out / "logs" / f"{key}.parquet")
            a = analyze(robot, log, cmd)
            analyses[key] = a
            (out / "analysis" / f"{key}.json").write_text(json.dumps(a.to_dict(), indent=2))
            if stem == executed[0][0]:
                write_rrd(log, cmd, a, out / "logs" / f"{key}.rrd")

    pd_runs = [a for k, a in analyses.items() if k.endswith("_pd")]
    ff_runs = [a for k, a in analyses.items() if k.endswith("_ff")]
    table = results_table(list(analyses.values()))
    table.to_csv(out / "table_e5.csv", index=False, float_format="%.4g")
    (out / "table_e5.md").write_text(table_markdown(table))
    effects = [feedforward_effect(a, b) for a, b in zip(pd_runs, ff_runs, strict=True)]
    html = {"include_plotlyjs": "cdn", "full_html": True}
    hardware_figure(pd_runs).write_html(out / "figures" / "fig_hardware.html", **html)
    hardware_figure(ff_runs).write_html(out / "figures" / "fig_hardware_ff.html", **html)
    gravity_offset_figure(pd_runs[0], robot.index.groups).write_html(
        out / "figures" / "fig_gravity_offset.html", **html
    )
    feedforward_figure(effects).write_html(out / "figures" / "fig_feedforward.html", **html)

    def pooled(runs: list[HardwareAnalysis], attr: str, scale: float) -> list[float]:
        return [
            scale * float(np.min([getattr(a, attr) for a in runs])),
            scale * float(np.max([getattr(a, attr) for a in runs])),
        ]

    summary: dict[str, Any] = {
        "SIMULATED": "every log is from the supported-robot MuJoCo simulation, not a robot",
        "git_revision": git_revision(),
        "config": asdict(cfg),
        "sim": asdict(SupportedSimCfg(seed=cfg.sim_seed)),
        "candidates": candidates,
        "n_refused": sum(c["gate"] == "refused" for c in candidates),
        "position_control": {
            "hand_err_median_mm_range": pooled(pd_runs, "hand_err_median_m", 1e3),
            "hand_err_max_mm_range": pooled(pd_runs, "hand_err_max_m", 1e3),
            "joint_err_median_mrad_range": pooled(pd_runs, "joint_err_median_rad", 1e3),
            "gravity_pred_median_mrad_range": pooled(
                pd_runs, "gravity_offset_pred_median_rad", 1e3
            ),
            "gravity_obs_median_mrad_range": pooled(pd_runs, "gravity_offset_obs_median_rad", 1e3),
            "gravity_prediction_error_range": pooled(pd_runs, "gravity_prediction_error", 1.0),
            "gravity_offset_slope_range": pooled(pd_runs, "gravity_offset_slope", 1.0),
            "corr_err_speed_range": pooled(pd_runs, "corr_err_speed", 1.0),
            "corr_err_gravity_range": pooled(pd_runs, "corr_err_gravity", 1.0),
            "corr_joint_err_speed_range": pooled(pd_runs, "corr_joint_err_speed", 1.0),
            "corr_joint_err_gravity_range": pooled(pd_runs, "corr_joint_err_gravity", 1.0),
            "pelvis_undershoot_range": pooled(pd_runs, "pelvis_undershoot", 1.0),
            "ankle_pitch_torque_peak_nm": pooled(pd_runs, "ankle_pitch_torque_peak_nm", 1.0)[1],
            "tilt_peak_rad": pooled(pd_runs, "tilt_peak_rad", 1.0)[1],
        },
        "feedforward": effects,
        "paper": PAPER,
        "timings_s": timings,
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    return summary


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--out", type=Path, default=Path("results/e5"))
    parser.add_argument("--seed", type=int, default=0, help="encoder-noise seed")
    args = parser.parse_args()
    summary = run_e5(args.out, E5Cfg(sim_seed=args.seed))
    print(json.dumps({k: summary[k] for k in ("n_refused", "position_control")}, indent=2))


if __name__ == "__main__":
    main()
