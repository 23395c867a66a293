"""Configuration of the whole-body differential-IK QP, with the paper's defaults (Sec. IV-D)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

#: Controller modes: ``b1`` home reference (reactive baseline); ``soft`` strategy as a weighted
#: twist reference; ``hard`` body prescribed by the strategy, arms solve; ``arms_only`` body
#: fixed to a given trajectory (frozen-body counterfactual, verification), arms solve.
Mode = Literal["b1", "soft", "hard", "arms_only"]
MODES: tuple[str, ...] = ("b1", "soft", "hard", "arms_only")


@dataclass(frozen=True, kw_only=True)
class GroupWeights:
    """Per-group weights: pelvis twist (6), waist (2), arms (10)."""

    pelvis: float
    waist: float
    arms: float


@dataclass(frozen=True, kw_only=True)
class WbikCfg:
    """Every number of the whole-body diff-IK QP. Weights are dimensionless cost weights on
    squared velocity residuals; gains are in s^-1."""

    dt_s: float = 0.01  # control period [s] (100 Hz)
    # hand tasks
    w_ee_pos: float = 30.0
    w_ee_ori: float = 10.0
    k_ee_pos_per_s: float = 20.0  # feedback gain on the hand position error [1/s]
    k_ee_ori_per_s: float = 20.0  # feedback gain on the hand orientation error [1/s]
    # strategy following (soft mode): feed-forward plan velocity + gain on the offset to the plan
    w_strategy: float = 5.0
    k_strategy_per_s: float = 5.0
    # posture toward the reference (home in b1, the plan in soft), per group
    w_posture: float = 1.0
    posture_scale: GroupWeights = field(
        default_factory=lambda: GroupWeights(pelvis=10.0, waist=10.0, arms=0.01)
    )
    k_posture_per_s: float = 2.0
    # small motion regulariser, per group
    w_motion: GroupWeights = field(
        default_factory=lambda: GroupWeights(pelvis=1e-3, waist=1e-3, arms=1e-4)
    )
    # constraints
    v_pelvis_max_mps: float = 0.15  # pelvis linear speed cap [m/s]
    a_pelvis_max_mps2: float = 0.6  # pelvis linear acceleration cap [m/s^2]
    w_pelvis_max_radps: float = 1.0  # pelvis angular speed cap [rad/s] (project choice)
    com_shrink_m: float = 0.03  # the support polygon is shrunk by this for the CoM rows [m]
    # pelvis workspace fence, relative to the pelvis's initial position, world axes [m]
    fence_lo_m: tuple[float, float, float] = (-0.15, -0.12, -0.25)
    fence_hi_m: tuple[float, float, float] = (0.15, 0.12, 0.03)
    # pelvis orientation fence: the rotation vector from the initial orientation (world axes:
    # roll, pitch, yaw), |r_i| <= fence_rot_rad[i] [rad] (project choice)
    fence_rot_rad: tuple[float, float, float] = (0.35, 0.5, 0.6)
    joint_limit_margin_rad: float = 0.0  # extra margin inside the position limits [rad]
    foot_correction_gain: float = 1.0  # share of the foot pose error removed per step [-]
