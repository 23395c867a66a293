"""Control: the whole-body differential-IK QP (B1, soft, hard, arms-only), the torque QP, the
steppable simulation and its body references, strategies, tolerances, recruitment timing,
rollouts and kinematic tracking."""

from ambit_lab.control.body_reference import (
    BlendReference,
    BodyReference,
    HoldReference,
    PlanReference,
)
from ambit_lab.control.config import MODES, GroupWeights, Mode, WbikCfg
from ambit_lab.control.hands import HandReferences
from ambit_lab.control.recruitment import anticipation_margin_s, recruitment_onset_s
from ambit_lab.control.simulation import Measurement, RolloutCfg, Simulation, StepHook
from ambit_lab.control.strategy import STRATEGY_DT_S, BodyRef, Strategy
from ambit_lab.control.tolerance import (
    LOOSE,
    MILD,
    STRICT,
    TOLERANCE_NAMES,
    TOLERANCES,
    Tolerance,
    tolerance_column,
)
from ambit_lab.control.track import KinematicRun, frozen_body_t_sat_s, hand_references, track
from ambit_lab.control.wbik import BodyState, HandsRef, QpProblem, StepResult, WholeBodyIK

__all__ = [
    "LOOSE",
    "MILD",
    "MODES",
    "STRATEGY_DT_S",
    "STRICT",
    "TOLERANCES",
    "TOLERANCE_NAMES",
    "BlendReference",
    "BodyRef",
    "BodyReference",
    "BodyState",
    "GroupWeights",
    "HandReferences",
    "HandsRef",
    "HoldReference",
    "KinematicRun",
    "Measurement",
    "Mode",
    "PlanReference",
    "QpProblem",
    "RolloutCfg",
    "Simulation",
    "StepHook",
    "StepResult",
    "Strategy",
    "Tolerance",
    "WbikCfg",
    "WholeBodyIK",
    "anticipation_margin_s",
    "frozen_body_t_sat_s",
    "hand_references",
    "recruitment_onset_s",
    "tolerance_column",
    "track",
]
