"""Planner: test-time constraints and their strategy-space filters, the fan's data, the
selector's cost and verification, the selector, the receding-horizon runtime with simulated
latency, and the baselines (paper Sec. IV-C, IV-D, V)."""

from ambit_lab.planner.constraints import (
    CONSTRAINT_TYPES,
    WRIST_SIDES,
    BoundQuantity,
    Constraint,
    ConstraintSet,
    ForbiddenLean,
    LinearBound,
    PelvisKeepOutBox,
    TorsoObstacle,
    WaistRange,
    WristPayload,
    WristSide,
    constraint_from_dict,
)
from ambit_lab.planner.cost import CostCfg, CostModel, CostTerms
from ambit_lab.planner.exceptions import ConstraintError, PlannerError, UnknownConstraintError
from ambit_lab.planner.latency import LATENCY_MODES, LatencyCfg, effect_step
from ambit_lab.planner.runtime import (
    ReplanEvent,
    Runtime,
    RuntimeCfg,
    RuntimeResult,
    executed_constraints,
)
from ambit_lab.planner.samples import BodySamples, as_rotations, body_samples, exp_so3
from ambit_lab.planner.selector import (
    Candidates,
    FixedPlans,
    Selection,
    Selector,
    SelectorCfg,
    commit,
    stack_candidates,
)
from ambit_lab.planner.verify import Verdict, Verifier, VerifyCfg

__all__ = [
    "CONSTRAINT_TYPES",
    "LATENCY_MODES",
    "WRIST_SIDES",
    "BodySamples",
    "BoundQuantity",
    "Candidates",
    "Constraint",
    "ConstraintError",
    "ConstraintSet",
    "CostCfg",
    "CostModel",
    "CostTerms",
    "FixedPlans",
    "ForbiddenLean",
    "LatencyCfg",
    "LinearBound",
    "PelvisKeepOutBox",
    "PlannerError",
    "ReplanEvent",
    "Runtime",
    "RuntimeCfg",
    "RuntimeResult",
    "Selection",
    "Selector",
    "SelectorCfg",
    "TorsoObstacle",
    "UnknownConstraintError",
    "Verdict",
    "Verifier",
    "VerifyCfg",
    "WaistRange",
    "WristPayload",
    "WristSide",
    "as_rotations",
    "body_samples",
    "commit",
    "constraint_from_dict",
    "effect_step",
    "executed_constraints",
    "exp_so3",
    "stack_candidates",
]
