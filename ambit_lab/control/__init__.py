"""Control: the whole-body differential-IK QP (B1, soft, hard, arms-only), strategies,
tolerances, recruitment timing and kinematic tracking."""

from ambit_lab.control.config import MODES, GroupWeights, Mode, WbikCfg
from ambit_lab.control.recruitment import anticipation_margin_s, recruitment_onset_s
from ambit_lab.control.strategy import STRATEGY_DT_S, BodyRef, Strategy
from ambit_lab.control.tolerance import LOOSE, MILD, STRICT, TOLERANCES, Tolerance
from ambit_lab.control.track import KinematicRun, frozen_body_t_sat_s, hand_references, track
from ambit_lab.control.wbik import BodyState, HandsRef, QpProblem, StepResult, WholeBodyIK

__all__ = [
    "LOOSE",
    "MILD",
    "MODES",
    "STRATEGY_DT_S",
    "STRICT",
    "TOLERANCES",
    "BodyRef",
    "BodyState",
    "GroupWeights",
    "HandsRef",
    "KinematicRun",
    "Mode",
    "QpProblem",
    "StepResult",
    "Strategy",
    "Tolerance",
    "WbikCfg",
    "WholeBodyIK",
    "anticipation_margin_s",
    "frozen_body_t_sat_s",
    "hand_references",
    "recruitment_onset_s",
    "track",
]
