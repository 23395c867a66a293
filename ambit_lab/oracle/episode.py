"""One oracle episode: generate the candidates, execute each in full dynamics, label, describe,
deduplicate (paper Sec. IV-A).

The result is a plain bundle of arrays (:class:`EpisodeResult`) that the dataset writes to one
file; it is a deterministic function of (robot, task, episode seed, configuration).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from ambit_lab.control.record import RolloutRecord
from ambit_lab.control.recruitment import recruitment_onset_s
from ambit_lab.control.rollout import RolloutCfg, rollout
from ambit_lab.control.simulation import StepHook
from ambit_lab.control.strategy import Strategy
from ambit_lab.control.tolerance import LOOSE, tolerance_column
from ambit_lab.control.track import frozen_body_t_sat_s, hand_references
from ambit_lab.control.validity import validity_all
from ambit_lab.model import Robot
from ambit_lab.oracle.candidates import FAMILIES, CandidateCfg, generate_candidates
from ambit_lab.oracle.dedup import farthest_point_selection
from ambit_lab.oracle.descriptors import N_DESCRIPTORS, descriptor
from ambit_lab.tasks import Task
from ambit_lab.tasks.taskfile import task_to_dict

#: The validity criteria, in the order of the label arrays.
CRITERIA: tuple[str, ...] = (
    "hands_within_tolerance",
    "com_inside_support",
    "no_fall",
    "no_slip",
    "no_self_collision",
    "joint_position_limits",
    "joint_velocity_limits",
    "torque_saturation",
)
EXEC_DT_S = 0.05  # sample period of the stored executed trajectories [s]


@dataclass(frozen=True, kw_only=True)
class OracleCfg:
    """Configuration of the oracle: candidate families and the rollout."""

    candidates: CandidateCfg = field(default_factory=CandidateCfg)
    rollout: RolloutCfg = field(default_factory=RolloutCfg)
    stop_early: bool = True  # stop a rollout once it fails the loose tolerance

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(kw_only=True)
class EpisodeResult:
    """Everything the oracle keeps of one episode (K candidates, M strategy samples, E stored
    execution samples).

    Arrays: ``family`` (K,) int codes into :data:`FAMILIES`; ``family_index`` (K,);
    ``t_s`` (M,) strategy times; ``z_dev`` (K, M, 8) strategies; ``valid`` (K, 3) per tolerance
    (strict, mild, loose); ``failed`` (K, 3, 8) per criterion (:data:`CRITERIA`);
    ``first_fail_s`` (K, 3, 8) (nan where it passed); ``descriptors`` (K, 11) scaled
    descriptors of the executed motion; ``exec_t_s`` (E,); ``exec_q`` (K, E, 31) executed
    configurations at 50 ms (nan after a rollout stopped); ``worst_pos_err_m`` (K,);
    ``t_rec_s`` (K,) executed recruitment onset (inf: never); ``planned_peak_speed_mps`` (K,);
    ``planned_t_rec_s`` (K,); ``steps`` (K,) executed control steps;
    ``representatives`` (3, K) bool, the dedup representatives of the valid candidates per
    tolerance. Scalars and JSON in ``meta``: task, seed, t_sat, timings.
    """

    family: np.ndarray
    family_index: np.ndarray
    t_s: np.ndarray
    z_dev: np.ndarray
    valid: np.ndarray
    failed: np.ndarray
    first_fail_s: np.ndarray
    descriptors: np.ndarray
    exec_t_s: np.ndarray
    exec_q: np.ndarray
    worst_pos_err_m: np.ndarray
    t_rec_s: np.ndarray
    planned_peak_speed_mps: np.ndarray
    planned_t_rec_s: np.ndarray
    steps: np.ndarray
    representatives: np.ndarray
    meta: dict[str, Any]

    @property
    def n_candidates(self) -> int:
        return len(self.family)

    def mode_count(self, tolerance: str = "mild") -> int:
        """Distinct strategies (dedup representatives) among the valid candidates."""
        return int(self.representatives[tolerance_column(tolerance)].sum())

    def strategy(self, k: int) -> Strategy:
        """Candidate k as a :class:`Strategy`."""
        home = self.meta["home"]
        return Strategy(
            self.t_s,
            self.z_dev[k],
            np.array(home["p_world_pelvis_m"]),
            np.array(home["R_world_pelvis"]),
            np.array(home["waist_rad"]),
        )


def _resample(t_src: np.ndarray, x: np.ndarray, t_dst: np.ndarray) -> np.ndarray:
    """Linear resampling of (N, D) onto t_dst, nan beyond the source span."""
    out = np.full((len(t_dst), x.shape[1]), np.nan)
    inside = t_dst <= t_src[-1] + 1e-9
    for j in range(x.shape[1]):
        out[inside, j] = np.interp(t_dst[inside], t_src, x[:, j])
    return out


def _planned_figures(s: Strategy) -> tuple[float, float]:
    ref = s.sample(s.t_s)
    speed = np.linalg.norm(ref.twist_world[:, :3], axis=1).max()
    return float(speed), recruitment_onset_s(s.t_s, ref.T_world_pelvis, ref.waist_rad)


def run_episode(
    robot: Robot,
    task: Task,
    seed: int,
    cfg: OracleCfg | None = None,
    progress: Callable[[int, int], None] | None = None,
    on_step: StepHook | None = None,
) -> EpisodeResult:
    """Candidates, full-dynamics labels, descriptors and dedup of one episode.

    ``progress(done, total)`` is called once the candidates exist (done = 0) and after each
    candidate's rollout; ``on_step`` after each control step of each rollout (what it raises,
    e.g. a cancel, stops the episode and propagates).
    """
    cfg = cfg or OracleCfg()
    t0 = time.perf_counter()
    dt = cfg.rollout.wbik.dt_s
    hands = hand_references(robot, task, task.control_times_s(dt), robot.q_home)
    t_sat, _ = frozen_body_t_sat_s(robot, task, cfg.rollout.wbik)
    cands = generate_candidates(robot, task, seed, cfg.candidates, cfg.rollout.wbik, hands=hands)
    t_gen = time.perf_counter() - t0
    K = len(cands)
    if progress is not None:
        progress(0, K)
    exec_t = np.arange(0.0, task.duration_s + 1e-9, EXEC_DT_S)
    res = {
        "valid": np.zeros((K, 3), dtype=bool),
        "failed": np.zeros((K, 3, len(CRITERIA)), dtype=bool),
        "first_fail_s": np.full((K, 3, len(CRITERIA)), np.nan),
        "descriptors": np.zeros((K, N_DESCRIPTORS)),
        "exec_q": np.full((K, len(exec_t), robot.nq), np.nan, dtype=np.float32),
        "worst_pos_err_m": np.zeros(K),
        "t_rec_s": np.zeros(K),
        "planned_peak_speed_mps": np.zeros(K),
        "planned_t_rec_s": np.zeros(K),
        "steps": np.zeros(K, dtype=int),
    }
    waist_q = robot.index.waist_q
    for k, cand in enumerate(cands):
        rec: RolloutRecord = rollout(
            robot,
            task,
            "soft",
            strategy=cand.strategy,
            cfg=cfg.rollout,
            hands=hands,
            measure_bare_physics=False,
            stop_on_failure=LOOSE if cfg.stop_early else None,
            on_step=on_step,
        )
        for i, v in enumerate(validity_all(rec, robot).values()):
            res["valid"][k, i] = v.valid
            for c in v.criteria:
                j = CRITERIA.index(c.name)
                res["failed"][k, i, j] = not c.passed
                res["first_fail_s"][k, i, j] = np.nan if c.first_fail_s is None else c.first_fail_s
        T_pelvis = rec.T_world_pelvis
        waist = rec.q[:, waist_q]
        res["descriptors"][k] = descriptor(rec.t_s, T_pelvis, waist, rec.p_world_com_m)
        res["exec_q"][k] = _resample(rec.t_s, rec.q, exec_t)
        res["worst_pos_err_m"][k] = float(rec.err_pos_m.max())
        res["t_rec_s"][k] = recruitment_onset_s(rec.t_s, T_pelvis, waist)
        res["planned_peak_speed_mps"][k], res["planned_t_rec_s"][k] = _planned_figures(
            cand.strategy
        )
        res["steps"][k] = len(rec)
        if progress is not None:
            progress(k + 1, K)
    reps = np.zeros((3, K), dtype=bool)
    for i in range(3):
        idx = np.flatnonzero(res["valid"][:, i])
        if len(idx):
            # start from the lowest-index valid candidate (the reactive one when it is valid)
            sel = farthest_point_selection(res["descriptors"][idx], first=0)
            reps[i, idx[sel.representatives]] = True
    q = robot.q_home
    meta = {
        "task": task_to_dict(task),
        "task_id": task.task_id,
        "family": task.family,
        "seed": seed,
        "t_sat_s": t_sat if math.isfinite(t_sat) else None,
        "candidate_params": [c.params for c in cands],
        "home": {
            "p_world_pelvis_m": q[:3].tolist(),
            "R_world_pelvis": cands[0].strategy.R_world_pelvis_home.tolist(),
            "waist_rad": cands[0].strategy.waist_home_rad.tolist(),
        },
        "timing_s": {"generate": t_gen, "total": time.perf_counter() - t0},
    }
    return EpisodeResult(
        family=np.array([FAMILIES.index(c.family) for c in cands]),
        family_index=np.array([c.family_index for c in cands]),
        t_s=cands[0].strategy.t_s,
        z_dev=np.stack([c.strategy.z_dev for c in cands]).astype(np.float64),
        exec_t_s=exec_t,
        representatives=reps,
        meta=meta,
        **res,
    )


__all__ = ["CRITERIA", "EXEC_DT_S", "EpisodeResult", "OracleCfg", "run_episode"]
