"""E5 (paper Sec. V-F) without a robot: command files from executed strategies, the gate, the
supported-robot simulation with and without gravity feed-forward, on the nominal robot (the
planning model) and on a mismatched one (:class:`~ambit_lab.hardware.mismatch.RobotMismatch`:
link masses and CoMs, joint friction and armature, encoder offsets, a control delay, torque
constants), the analysis, the tables and the figures. Every log here is SIMULATED.

Executed strategies: full-dynamics rollouts (``ambit_lab.control.rollout``, torque QP in MuJoCo)
of shard episodes; only candidates valid at the mild tolerance in full dynamics and passing the
gate are executed on the supported robot. Per episode the candidates are B1 with the planner's
margins, B1 planned with hardware margins (CoM 5 cm, joint limits 0.2 rad inside), and the
latter's body path scaled (hard mode, the arms solve) to give distinct strategies. The planner,
the command files, the gate, the feed-forward and the analysis all use the nominal model.

Outputs (``out``): ``commands/``, ``gate/`` and ``candidates/ep{E}.json`` per episode;
``{nominal,mismatch}/logs/*.parquet`` (and one ``.rrd``), ``{nominal,mismatch}/analysis/*.json``,
``{nominal,mismatch}/figures/*.html``; ``table_e5.csv`` / ``table_e5.md`` (one row per log, a
``robot`` column, and the comparison with the paper), ``summary.json`` (with provenance),
``e5_config.json``. Resumable: an episode whose ``candidates/ep{E}.json`` exists is not rolled
out again, and a log whose parquet and analysis JSON exist is not simulated again (the analysis
is recomputed from the log for the figures: deterministic). A folder holding another
configuration is refused.

Usage: ``ambit exp run e5 --robot r1 --scale small --out results/e5``.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ambit_lab.control import MILD, Strategy, WbikCfg, track
from ambit_lab.control.record import RolloutRecord
from ambit_lab.control.rollout import RolloutCfg, rollout
from ambit_lab.control.validity import validity
from ambit_lab.experiments.exceptions import ExperimentInputError, ResumeMismatchError
from ambit_lab.experiments.scale import get_scale
from ambit_lab.hardware.analysis import (
    HardwareAnalysis,
    analyze,
    feedforward_effect,
    results_table,
    table_markdown,
)
from ambit_lab.hardware.command_file import (
    CommandFile,
    command_file_from_run,
    load_command_file,
    save_command_file,
)
from ambit_lab.hardware.figures import feedforward_figure, gravity_offset_figure, hardware_figure
from ambit_lab.hardware.gate import GateCfg, gate_command
from ambit_lab.hardware.log_schema import read_log, write_log
from ambit_lab.hardware.mismatch import RobotMismatch
from ambit_lab.hardware.rerun_log import write_rrd
from ambit_lab.hardware.supported_sim import SupportedRobot, SupportedSimCfg
from ambit_lab.model import Robot, load_robot
from ambit_lab.provenance import provenance
from ambit_lab.tasks import Task, TaskSuiteCfg, make_shard
from ambit_lab.tasks.atomic import atomic_write

#: The paper's Sec. V-F figures the simulated runs are compared with.
PAPER = {
    "hand_err_median_mm": 10.6,
    "hand_err_max_mm": 24.7,
    "joint_err_median_mrad": 6.8,
    "gravity_prediction_within": 0.13,
    "ff_arm_err_median_mrad": (3.8, 2.1),
    "ff_arm_err_max_mrad": (17.5, 8.1),
    "ff_median_ratio": 2.1 / 3.8,
    "ankle_pitch_torque_max_nm": 2.7,
    "tilt_max_rad": 0.078,
    "pelvis_undershoot": (0.08, 0.17),
}
#: The simulated robots: the planning model itself, and one that differs as hardware does.
ROBOT_VARIANTS = ("nominal", "mismatch")
TABLE_MD = "table_e5.md"
TABLE_CSV = "table_e5.csv"


@dataclass(frozen=True, kw_only=True)
class E5Cfg:
    """The E5 run.

    Attributes:
        robot: robot name.
        scale: ``tiny``, ``small`` or ``paper``: the episodes and candidates
            (:mod:`ambit_lab.experiments.scale`).
        shard_seed: seed of the task shard.
        shard_count: episodes in the shard (the family order depends on it).
        episodes: (episode, strategies to execute) pairs; None: the scale's.
        body_scales: body-path scales of the extra hard-mode candidates; None: the scale's.
        hw_com_shrink_m: support-polygon shrink the hardware candidates are planned with [m].
        hw_joint_limit_margin_rad: joint-limit margin they are planned with [rad].
        sim_seed: encoder-noise seed.
        mismatch: the mismatched simulated robot (its own seed).
        variants: which simulated robots to run (``nominal``, ``mismatch``).
    """

    robot: str = "r1"
    scale: str = "small"
    shard_seed: int = 0
    shard_count: int = 20
    episodes: tuple[tuple[int, int], ...] | None = None
    body_scales: tuple[float, ...] | None = None
    hw_com_shrink_m: float = 0.05
    hw_joint_limit_margin_rad: float = 0.2
    sim_seed: int = 0
    mismatch: RobotMismatch = field(default_factory=RobotMismatch)
    variants: tuple[str, ...] = ROBOT_VARIANTS

    def __post_init__(self) -> None:
        get_scale(self.scale)
        bad = [v for v in self.variants if v not in ROBOT_VARIANTS]
        if bad or not self.variants:
            raise ExperimentInputError(
                f"E5Cfg.variants: unknown {bad}; choose from {list(ROBOT_VARIANTS)}"
            )

    def resolved_episodes(self) -> tuple[tuple[int, int], ...]:
        return self.episodes if self.episodes is not None else get_scale(self.scale).e5_episodes

    def resolved_body_scales(self) -> tuple[float, ...]:
        if self.body_scales is not None:
            return self.body_scales
        return get_scale(self.scale).e5_body_scales

    def sim_cfg(self, variant: str, feedforward: bool) -> SupportedSimCfg:
        """The supported-robot simulation of one variant."""
        return SupportedSimCfg(
            feedforward=feedforward,
            seed=self.sim_seed,
            mismatch=self.mismatch if variant == "mismatch" else None,
        )

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["episodes"] = [list(e) for e in self.resolved_episodes()]
        d["body_scales"] = list(self.resolved_body_scales())
        return json.loads(json.dumps(d))


def _candidates(robot: Robot, task: Task, cfg: E5Cfg) -> dict[str, RolloutRecord]:
    """Full-dynamics executions (torque QP in MuJoCo) of the candidate strategies."""
    hw = WbikCfg(
        com_shrink_m=cfg.hw_com_shrink_m, joint_limit_margin_rad=cfg.hw_joint_limit_margin_rad
    )
    hw_roll = RolloutCfg(wbik=hw)
    runs = {
        "b1": rollout(robot, task, "b1", measure_bare_physics=False),
        "b1-hw": rollout(robot, task, "b1", cfg=hw_roll, measure_bare_physics=False),
    }
    scales = cfg.resolved_body_scales()
    if not scales:
        return runs
    base = track(robot, task, "b1", cfg=hw)
    T = base.T_world_pelvis
    body = Strategy.from_body_trajectory(
        base.t_s,
        T,
        base.waist_rad,
        p_world_pelvis_home_m=T[0, :3, 3],
        R_world_pelvis_home=T[0, :3, :3],
        waist_home_rad=base.waist_rad[0],
    )
    for scale in scales:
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


def _write_json(path: Path, data: Any) -> None:
    atomic_write(path, lambda tmp: tmp.write_text(json.dumps(data, indent=2) + "\n"))


def _episode_candidates(
    root: Path, robot: Robot, task: Task, ep: int, n_exec: int, cfg: E5Cfg, gate_cfg: GateCfg
) -> list[dict[str, Any]]:
    """Roll out, seal and gate the candidates of one episode (or read them back)."""
    marker = root / "candidates" / f"ep{ep}.json"
    if marker.exists():
        return json.loads(marker.read_text())
    source = f"{cfg.robot}/main/seed{cfg.shard_seed}/count{cfg.shard_count}/ep{ep}"
    records: list[dict[str, Any]] = []
    n_done = 0
    for name, run in _candidates(robot, task, cfg).items():
        valid_mild = validity(run, robot, MILD).valid
        cmd = command_file_from_run(robot, run, source_episode=source, source_strategy=name)
        stem = f"ep{ep}_{name}"
        save_command_file(cmd, root / "commands" / f"{stem}.json")
        report = gate_command(robot, cmd, gate_cfg)
        _write_json(root / "gate" / f"{stem}.json", report.to_dict())
        selected = report.passed and valid_mild and n_done < n_exec
        n_done += int(selected)
        records.append(
            {
                "episode": ep,
                "family": task.family,
                "strategy": name,
                "stem": stem,
                "rollout_valid_mild": valid_mild,
                "sha256": cmd.sha256,
                "gate": "pass" if report.passed else "refused",
                "reasons": [f.message() for f in report.failures],
                "executed": selected,
            }
        )
    _write_json(marker, records)  # last: the episode is done
    return records


def _run_log(
    root: Path,
    cfg: E5Cfg,
    robot: Robot,
    sims: dict[tuple[str, bool], SupportedRobot],
    variant: str,
    ff: bool,
    stem: str,
    cmd: CommandFile,
    gate_cfg: GateCfg,
    first: bool,
) -> tuple[HardwareAnalysis, float | None]:
    """Simulate one (variant, feed-forward, file), or read its log back; analyse it."""
    key = f"{stem}_{'ff' if ff else 'pd'}"
    log_path = root / variant / "logs" / f"{key}.parquet"
    ana_path = root / variant / "analysis" / f"{key}.json"
    sim_s = None
    if log_path.exists() and ana_path.exists():
        log = read_log(log_path)
        if log.header.command_sha256 != cmd.sha256:
            raise ResumeMismatchError(f"{log_path}: the log executed another command file")
    else:
        if (variant, ff) not in sims:
            sims[(variant, ff)] = SupportedRobot(robot, cfg.sim_cfg(variant, ff))
        t0 = time.perf_counter()
        log = sims[(variant, ff)].run(cmd, gate=gate_cfg)
        sim_s = time.perf_counter() - t0
        write_log(log, log_path)
    a = analyze(robot, log, cmd)
    if not ana_path.exists():
        _write_json(ana_path, a.to_dict())
    rrd = root / variant / "logs" / f"{key}.rrd"
    if first and not rrd.exists():
        write_rrd(log, cmd, a, rrd)
    return a, sim_s


def _pooled(runs: list[HardwareAnalysis], attr: str, scale: float) -> list[float]:
    vals = [getattr(a, attr) for a in runs]
    return [scale * float(np.min(vals)), scale * float(np.max(vals))]


def _variant_summary(
    pd_runs: list[HardwareAnalysis], effects: list[dict[str, Any]]
) -> dict[str, Any]:
    return {
        "hand_err_median_mm_range": _pooled(pd_runs, "hand_err_median_m", 1e3),
        "hand_err_max_mm_range": _pooled(pd_runs, "hand_err_max_m", 1e3),
        "joint_err_median_mrad_range": _pooled(pd_runs, "joint_err_median_rad", 1e3),
        "gravity_pred_median_mrad_range": _pooled(pd_runs, "gravity_offset_pred_median_rad", 1e3),
        "gravity_obs_median_mrad_range": _pooled(pd_runs, "gravity_offset_obs_median_rad", 1e3),
        "gravity_prediction_error_range": _pooled(pd_runs, "gravity_prediction_error", 1.0),
        "gravity_offset_slope_range": _pooled(pd_runs, "gravity_offset_slope", 1.0),
        "corr_err_speed_range": _pooled(pd_runs, "corr_err_speed", 1.0),
        "corr_err_gravity_range": _pooled(pd_runs, "corr_err_gravity", 1.0),
        "corr_joint_err_speed_range": _pooled(pd_runs, "corr_joint_err_speed", 1.0),
        "corr_joint_err_gravity_range": _pooled(pd_runs, "corr_joint_err_gravity", 1.0),
        "pelvis_undershoot_range": _pooled(pd_runs, "pelvis_undershoot", 1.0),
        "ankle_pitch_torque_peak_nm": _pooled(pd_runs, "ankle_pitch_torque_peak_nm", 1.0)[1],
        "tilt_peak_rad": _pooled(pd_runs, "tilt_peak_rad", 1.0)[1],
        "ff_arm_err_median_mrad": [
            [float(e["arm_err_median_mrad"][0]) for e in effects],
            [float(e["arm_err_median_mrad"][1]) for e in effects],
        ],
        "ff_median_ratio_range": [
            float(min(e["median_ratio"] for e in effects)),
            float(max(e["median_ratio"] for e in effects)),
        ],
        "ff_max_ratio_range": [
            float(min(e["max_ratio"] for e in effects)),
            float(max(e["max_ratio"] for e in effects)),
        ],
    }


def _rng(r: list[float], fmt: str = "{:.1f}") -> str:
    lo, hi = (fmt.format(v) for v in r)
    return lo if lo == hi else f"{lo} to {hi}" if "+" in fmt else f"{lo}-{hi}"


def comparison_markdown(summary: dict[str, Any]) -> str:
    """The E5 figures beside the paper's: one column per simulated robot."""
    variants = [v for v in ROBOT_VARIANTS if v in summary["robots"]]
    rows: list[tuple[str, str, list[str]]] = []

    def add(label: str, paper: str, cell: Callable[[dict[str, Any]], str]) -> None:
        rows.append((label, paper, [cell(summary["robots"][v]) for v in variants]))

    add("hand error median [mm]", "10.6", lambda s: _rng(s["hand_err_median_mm_range"]))
    add("hand error max [mm]", "24.7", lambda s: _rng(s["hand_err_max_mm_range"]))
    add("joint error median [mrad]", "6.8", lambda s: _rng(s["joint_err_median_mrad_range"]))
    add(
        "pelvis: measured vs commanded",
        "8-17% undershoot",
        lambda s: _rng([100 * x for x in s["pelvis_undershoot_range"]], "{:+.0f}") + "% undershoot",
    )
    add(
        "gravity offset tau/kp: pred vs obs [mrad]",
        "10.1-11.3 vs 10.3-12.1 (within 13%)",
        lambda s: (
            f"{_rng(s['gravity_pred_median_mrad_range'])} vs "
            f"{_rng(s['gravity_obs_median_mrad_range'])} "
            f"({_rng([100 * x for x in s['gravity_prediction_error_range']], '{:.0f}')}% apart)"
        ),
    )
    add(
        "feed-forward: arm error median [mrad]",
        "3.8 -> 2.1",
        lambda s: " -> ".join(_rng([min(x), max(x)]) for x in s["ff_arm_err_median_mrad"]),
    )
    add(
        "feed-forward: ratio, median (worst)",
        "x0.55 (x0.46), 'halves'",
        lambda s: (
            f"x{_rng(s['ff_median_ratio_range'], '{:.2f}')} "
            f"(x{_rng(s['ff_max_ratio_range'], '{:.2f}')})"
        ),
    )
    add(
        "corr(arm-joint error, gravity torque)",
        "0.96 to 0.99",
        lambda s: _rng(s["corr_joint_err_gravity_range"], "{:.2f}"),
    )
    add(
        "corr(arm-joint error, joint speed)",
        "-0.24 to +0.05",
        lambda s: _rng(s["corr_joint_err_speed_range"], "{:+.2f}"),
    )
    head = ["figure", "paper (robot)", *[f"{v} robot (sim)" for v in variants]]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join([a, b, *c]) + " |" for a, b, c in rows]
    return "\n".join(lines) + "\n"


def run_e5(
    out: Path | str,
    cfg: E5Cfg | None = None,
    *,
    progress: bool = True,
    on_log_done: Callable[[str, str], None] | None = None,
) -> dict[str, Any]:
    """Run (or resume) E5 into ``out`` (see the module docstring); return the summary.

    Args:
        out: the output folder (created; a folder of an earlier run with the same config is
            resumed).
        cfg: the run.
        progress: show a rich progress bar on stderr.
        on_log_done: called with (variant, log key) after each log and its analysis are on disk.

    Raises:
        ResumeMismatchError: ``out`` holds a run with another configuration.
    """
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    cfg = cfg or E5Cfg()
    root = Path(out)
    for sub in ("commands", "gate", "candidates"):
        (root / sub).mkdir(parents=True, exist_ok=True)
    for v in cfg.variants:
        for sub in ("logs", "analysis", "figures"):
            (root / v / sub).mkdir(parents=True, exist_ok=True)
    cfg_path = root / "e5_config.json"
    if cfg_path.exists():
        old = json.loads(cfg_path.read_text())
        if old != cfg.to_dict():
            raise ResumeMismatchError(
                f"{root} holds an E5 run with another configuration ({cfg_path}); use another "
                "--out or remove the folder"
            )
    else:
        _write_json(cfg_path, cfg.to_dict())
    robot = load_robot(cfg.robot)
    shard = make_shard(cfg.robot, TaskSuiteCfg(), seed=cfg.shard_seed, count=cfg.shard_count)
    gate_cfg = GateCfg()
    episodes = cfg.resolved_episodes()
    console = Console(stderr=True)
    columns = [
        TextColumn("e5 {task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
    ]
    candidates: list[dict[str, Any]] = []
    timings: dict[str, float] = {}
    with Progress(*columns, console=console, disable=not progress) as bar:
        t_ep = bar.add_task("episodes (rollouts, seal, gate)", total=len(episodes))
        for ep, n_exec in episodes:
            t0 = time.perf_counter()
            marker_existed = (root / "candidates" / f"ep{ep}.json").exists()
            candidates += _episode_candidates(
                root, robot, shard.task(ep), ep, n_exec, cfg, gate_cfg
            )
            if not marker_existed:
                timings[f"ep{ep}_candidates_s"] = time.perf_counter() - t0
            bar.advance(t_ep)
        executed = [c for c in candidates if c["executed"]]
        cmds = {
            c["stem"]: load_command_file(root / "commands" / f"{c['stem']}.json") for c in executed
        }
        for c in executed:
            if cmds[c["stem"]].sha256 != c["sha256"]:
                raise ResumeMismatchError(f"{c['stem']}: the command file changed since the run")
        t_log = bar.add_task(
            "logs (supported sim, analysis)", total=len(cfg.variants) * 2 * len(executed)
        )
        sims: dict[tuple[str, bool], SupportedRobot] = {}
        analyses: dict[str, dict[bool, list[HardwareAnalysis]]] = {}
        for v in cfg.variants:
            analyses[v] = {False: [], True: []}
            for i, c in enumerate(executed):
                for ff in (False, True):
                    a, sim_s = _run_log(
                        root, cfg, robot, sims, v, ff, c["stem"], cmds[c["stem"]], gate_cfg, i == 0
                    )
                    analyses[v][ff].append(a)
                    key = f"{c['stem']}_{'ff' if ff else 'pd'}"
                    if sim_s is not None:
                        timings[f"{v}/{key}_sim_s"] = sim_s
                    if on_log_done is not None:
                        on_log_done(v, key)
                    bar.advance(t_log)

    if not executed:
        raise ExperimentInputError("E5: no candidate passed the gate and the mild validity")
    html = {"include_plotlyjs": "cdn", "full_html": True}
    tables = []
    robots_summary: dict[str, Any] = {}
    for v in cfg.variants:
        pd_runs, ff_runs = analyses[v][False], analyses[v][True]
        t = results_table(pd_runs + ff_runs)
        t.insert(0, "robot", v)
        tables.append(t)
        effects = [feedforward_effect(a, b) for a, b in zip(pd_runs, ff_runs, strict=True)]
        tag = f"[{v} robot] "
        figs = {
            "fig_hardware.html": hardware_figure(pd_runs),
            "fig_hardware_ff.html": hardware_figure(ff_runs),
            "fig_gravity_offset.html": gravity_offset_figure(pd_runs[0], robot.index.groups),
            "fig_feedforward.html": feedforward_figure(effects),
        }
        for name, fig in figs.items():
            fig.update_layout(title_text=tag + str(fig.layout.title.text))
            fig.write_html(root / v / "figures" / name, **html)
        robots_summary[v] = {**_variant_summary(pd_runs, effects), "feedforward": effects}
        if v == "mismatch":
            robots_summary[v]["mismatch"] = cfg.mismatch.to_dict()
            robots_summary[v]["draw"] = cfg.mismatch.draw(robot).to_dict()

    import pandas as pd

    table = pd.concat(tables, ignore_index=True)
    table.to_csv(root / TABLE_CSV, index=False, float_format="%.4g")
    summary: dict[str, Any] = {
        "SIMULATED": "every log is from the supported-robot MuJoCo simulation, not a robot",
        "config": cfg.to_dict(),
        "sim": {v: json.loads(json.dumps(asdict(cfg.sim_cfg(v, False)))) for v in cfg.variants},
        "candidates": candidates,
        "n_refused": sum(c["gate"] == "refused" for c in candidates),
        "robots": robots_summary,
        "paper": PAPER,
    }
    md = (
        "# E5 (Sec. V-F), SIMULATED supported robot\n\n"
        f"Scale `{cfg.scale}`; {len(executed)} executed files; position control (`pd`) and with "
        "gravity feed-forward (`ff`), on the nominal robot (the planning model) and on the "
        "mismatched one.\n\n## Beside the paper\n\n"
        + comparison_markdown(summary)
        + "\n## One row per log\n\n"
        + table_markdown(table)
    )
    atomic_write(root / TABLE_MD, lambda tmp: tmp.write_text(md))
    summary["timings_s_this_run"] = timings
    summary["provenance"] = provenance(scale=cfg.scale, sim_seed=cfg.sim_seed)
    _write_json(root / "summary.json", summary)
    return summary


__all__ = [
    "PAPER",
    "ROBOT_VARIANTS",
    "TABLE_CSV",
    "TABLE_MD",
    "E5Cfg",
    "comparison_markdown",
    "run_e5",
]
