"""Planner: test-time constraints on strategies and their strategy-space filters (paper Sec.
IV-C, E3)."""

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
from ambit_lab.planner.exceptions import ConstraintError, PlannerError, UnknownConstraintError
from ambit_lab.planner.samples import BodySamples, as_rotations, body_samples, exp_so3

__all__ = [
    "CONSTRAINT_TYPES",
    "WRIST_SIDES",
    "BodySamples",
    "BoundQuantity",
    "Constraint",
    "ConstraintError",
    "ConstraintSet",
    "ForbiddenLean",
    "LinearBound",
    "PelvisKeepOutBox",
    "PlannerError",
    "TorsoObstacle",
    "UnknownConstraintError",
    "WaistRange",
    "WristPayload",
    "WristSide",
    "as_rotations",
    "body_samples",
    "constraint_from_dict",
    "exp_so3",
]
