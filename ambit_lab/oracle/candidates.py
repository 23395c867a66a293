"""The 41 candidate strategies of an episode (paper Sec. IV-A), all from the whole-body QP.

Families (counts in :class:`CandidateCfg`):

- ``reactive`` (1): the body motion of the kinematic B1 run (home reference).
- ``warp`` (8): anticipatory time-warps of the reactive strategy that start earlier: four
  power warps ``phi(t) = T (t / T)^gamma`` (gamma < 1) and four shifts ``phi(t) = t + d
  s(t)`` with a smooth 0.5 s ramp ``s``; the strategy is ``z(phi(t))``.
- ``nullspace`` (8): the soft-mode QP tracking the reactive strategy plus a random smooth
  pelvis and waist offset (minimum-jerk to random offsets at random times): the hand tasks
  dominate, so the body moves within the task's null space around the offsets.
- ``sobol`` (16): B1 with the per-group posture and motion weights (pelvis, waist, arms) drawn
  from a scrambled Sobol sequence, log-uniform over two decades around the defaults.
- ``offset`` (8, the project's own family): B1 with its posture reference moved from home by a
  constant body offset (pelvis lowered, shifted sideways, leaned forward, waist twisted; signs
  and sizes sampled). Why: the other families perturb timing and weighting around the same
  home reference and rarely leave its basin; a displaced reference seeds the distinct modes
  (crouch, lean, shift, twist) that the valid set is made of.

Every candidate is the body trajectory of a kinematic QP run, resampled at 50 ms; the oracle
then executes each one in full dynamics (soft mode, torque QP). Candidate generation is a
deterministic function of (task, seed).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import pinocchio as pin
from scipy.stats import qmc

from ambit_lab.control.config import GroupWeights, WbikCfg
from ambit_lab.control.strategy import STRATEGY_DT_S, Strategy
from ambit_lab.control.track import HandReferences, KinematicRun, hand_references, track
from ambit_lab.control.wbik import BodyState
from ambit_lab.model import Robot
from ambit_lab.tasks import Task
from ambit_lab.tasks.minjerk import minjerk_scaling

FAMILIES: tuple[str, ...] = ("reactive", "warp", "nullspace", "sobol", "offset")


@dataclass(frozen=True, kw_only=True)
class CandidateCfg:
    """Counts and ranges of the candidate families."""

    n_warp: int = 8
    n_nullspace: int = 8
    n_sobol: int = 16
    n_offset: int = 8
    warp_gammas: tuple[float, ...] = (0.55, 0.65, 0.75, 0.85)
    warp_shifts_s: tuple[float, ...] = (0.15, 0.3, 0.45, 0.6)
    warp_ramp_s: float = 0.5
    # nullspace offsets: half-ranges of the random body offsets
    ns_pelvis_m: tuple[float, float, float] = (0.05, 0.05, 0.05)
    ns_pelvis_rot_rad: tuple[float, float, float] = (0.08, 0.12, 0.15)
    ns_waist_rad: float = 0.35
    ns_waypoints: int = 3
    # sobol: log10 half-range of the weight multipliers
    sobol_log10_range: float = 1.0
    # offset references: pelvis lowered [m], sideways [m], lean [rad], waist twist [rad]
    offset_drop_m: tuple[float, float] = (0.02, 0.08)
    offset_side_m: float = 0.04
    offset_lean_rad: tuple[float, float] = (0.05, 0.2)
    offset_twist_rad: float = 0.4

    @property
    def total(self) -> int:
        return 1 + self.n_warp + self.n_nullspace + self.n_sobol + self.n_offset


class Candidate(NamedTuple):
    """One candidate: its family, index within the family, strategy and the parameters that
    produced it (JSON scalars)."""

    family: str
    family_index: int
    strategy: Strategy
    params: dict[str, float]


def _home(robot: Robot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    q = robot.q_home
    R = pin.Quaternion(q[3:7]).toRotationMatrix()
    waist = q[robot.index.waist_q]
    return q[:3].copy(), R, waist.copy()


def strategy_of_run(robot: Robot, run: KinematicRun) -> Strategy:
    """The body motion of a kinematic run as a strategy (deviations from home at 50 ms)."""
    p_home, R_home, w_home = _home(robot)
    return Strategy.from_body_trajectory(
        run.t_s,
        run.T_world_pelvis,
        run.waist_rad,
        p_world_pelvis_home_m=p_home,
        R_world_pelvis_home=R_home,
        waist_home_rad=w_home,
    )


def _retime(s: Strategy, phi: np.ndarray) -> Strategy:
    """The strategy evaluated at warped times ``phi(t_s)`` on its own grid."""
    z, _ = s.coords(phi)
    return Strategy(s.t_s, z, s.p_world_pelvis_home_m, s.R_world_pelvis_home, s.waist_home_rad)


def warps(reactive: Strategy, cfg: CandidateCfg) -> list[Candidate]:
    """Anticipatory time-warps of the reactive strategy (start earlier, end at the same place)."""
    t = reactive.t_s
    T = t[-1]
    out = []
    for gamma in cfg.warp_gammas:
        phi = T * (t / T) ** gamma
        out.append(("power", gamma, phi))
    for shift in cfg.warp_shifts_s:
        ramp = minjerk_scaling(np.clip(t / cfg.warp_ramp_s, 0.0, 1.0))[0]
        out.append(("shift", shift, np.minimum(t + shift * ramp, T)))
    cands = [
        Candidate("warp", i, _retime(reactive, phi), {"kind": float(kind == "shift"), "value": v})
        for i, (kind, v, phi) in enumerate(out[: cfg.n_warp])
    ]
    return cands


def _smooth_offsets(
    rng: np.random.Generator, t: np.ndarray, half: np.ndarray, n_waypoints: int
) -> np.ndarray:
    """A smooth random trajectory (len(t), D) from zero through random offsets within
    ``+-half`` (minimum-jerk between waypoints at sorted random times)."""
    T = t[-1]
    times = np.sort(rng.uniform(0.15 * T, 0.9 * T, n_waypoints))
    times = np.concatenate([[0.0], times])
    values = np.vstack([np.zeros(len(half)), rng.uniform(-half, half, (n_waypoints, len(half)))])
    out = np.zeros((len(t), len(half)))
    for k in range(n_waypoints):
        t0, t1 = times[k], times[k + 1]
        s = minjerk_scaling(np.clip((t - t0) / (t1 - t0), 0.0, 1.0))[0]
        seg = (t >= t0) if k == 0 else (t > t0)
        out[seg] = values[k] + s[seg, None] * (values[k + 1] - values[k])
    out[t > times[-1]] = values[-1]
    return out


def _run_b1(
    robot: Robot, task: Task, wbik: WbikCfg, hands: HandReferences, home: BodyState | None = None
) -> KinematicRun:
    return track(robot, task, "b1", cfg=wbik, home=home, hands=hands)


def generate_candidates(
    robot: Robot,
    task: Task,
    seed: int,
    cfg: CandidateCfg | None = None,
    wbik: WbikCfg | None = None,
    hands: HandReferences | None = None,
) -> list[Candidate]:
    """All candidates of one episode, deterministic in ``(task, seed)``.

    Args:
        robot: the robot.
        task: the episode's task.
        seed: the episode seed (the oracle derives it from the run seed and the episode index).
        cfg: family counts and ranges.
        wbik: the diff-IK configuration the candidates are produced with.
        hands: the task's hand references from home (computed when None).
    """
    cfg = cfg or CandidateCfg()
    wbik = wbik or WbikCfg()
    rng = np.random.default_rng(seed)
    if hands is None:
        hands = hand_references(robot, task, task.control_times_s(wbik.dt_s), robot.q_home)
    reactive_run = _run_b1(robot, task, wbik, hands)
    reactive = strategy_of_run(robot, reactive_run)
    cands = [Candidate("reactive", 0, reactive, {})]
    cands += warps(reactive, cfg)

    # null-space samples: soft mode around the reactive strategy plus smooth random offsets
    half = np.array([*cfg.ns_pelvis_m, *cfg.ns_pelvis_rot_rad, cfg.ns_waist_rad, cfg.ns_waist_rad])
    for i in range(cfg.n_nullspace):
        offset = _smooth_offsets(rng, reactive.t_s, half, cfg.ns_waypoints)
        ref = Strategy(
            reactive.t_s,
            reactive.z_dev + offset,
            reactive.p_world_pelvis_home_m,
            reactive.R_world_pelvis_home,
            reactive.waist_home_rad,
        )
        run = track(robot, task, "soft", strategy=ref, cfg=wbik, hands=hands)
        cands.append(
            Candidate(
                "nullspace",
                i,
                strategy_of_run(robot, run),
                {"offset_peak": float(np.abs(offset).max())},
            )
        )

    # Sobol samples over the per-group posture and motion weights
    sobol = qmc.Sobol(d=6, scramble=True, seed=rng).random(cfg.n_sobol)
    r = cfg.sobol_log10_range
    for i, u in enumerate(sobol):
        m = 10.0 ** (r * (2.0 * u - 1.0))
        ps, wm = wbik.posture_scale, wbik.w_motion
        w = dataclasses.replace(
            wbik,
            posture_scale=GroupWeights(
                pelvis=ps.pelvis * m[0], waist=ps.waist * m[1], arms=ps.arms * m[2]
            ),
            w_motion=GroupWeights(
                pelvis=wm.pelvis * m[3], waist=wm.waist * m[4], arms=wm.arms * m[5]
            ),
        )
        run = _run_b1(robot, task, w, hands)
        cands.append(
            Candidate(
                "sobol",
                i,
                strategy_of_run(robot, run),
                {f"m{j}": float(x) for j, x in enumerate(m)},
            )
        )

    # displaced posture references
    p_home, R_home, w_home = _home(robot)
    for i in range(cfg.n_offset):
        drop = rng.uniform(*cfg.offset_drop_m)
        side = rng.uniform(-cfg.offset_side_m, cfg.offset_side_m)
        lean = rng.uniform(*cfg.offset_lean_rad) * rng.choice([0.0, 1.0])
        twist = rng.uniform(-cfg.offset_twist_rad, cfg.offset_twist_rad)
        T = np.eye(4)
        T[:3, :3] = pin.exp3(np.array([0.0, lean, 0.0])) @ R_home
        T[:3, 3] = p_home + np.array([0.0, side, -drop])
        waist = w_home.copy()
        waist[robot.cfg.group("waist").index(_yaw_joint(robot))] += twist
        home = BodyState(T, waist, np.zeros(6), np.zeros(2))
        run = _run_b1(robot, task, wbik, hands, home=home)
        cands.append(
            Candidate(
                "offset",
                i,
                strategy_of_run(robot, run),
                {"drop_m": drop, "side_m": side, "lean_rad": lean, "twist_rad": twist},
            )
        )
    return cands


def _yaw_joint(robot: Robot) -> str:
    names = robot.cfg.group("waist")
    return next(n for n in names if "yaw" in n)


__all__ = [
    "FAMILIES",
    "STRATEGY_DT_S",
    "Candidate",
    "CandidateCfg",
    "generate_candidates",
    "strategy_of_run",
    "warps",
]
