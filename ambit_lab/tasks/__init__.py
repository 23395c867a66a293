"""Task suite: bimanual hand trajectories relative to the initial hand poses, five families,
shards of sampled episodes, and hand-written task files."""

from ambit_lab.tasks.exceptions import (
    ShardIntegrityError,
    TaskError,
    TaskFileError,
    TaskValidationError,
    UnknownFamilyError,
)
from ambit_lab.tasks.families import (
    FamilyMix,
    ForwardReachRanges,
    LateralAsymRanges,
    LowReachRanges,
    TaskSuiteCfg,
    TransportArcRanges,
    TraversalRanges,
    build_task,
    sample_task,
)
from ambit_lab.tasks.minjerk import PoseSample, minjerk_scaling, minjerk_waypoints
from ambit_lab.tasks.shard import (
    SHARD_KINDS,
    Shard,
    ShardSpec,
    make_shard,
    read_shard,
    shard_spec,
    write_shard,
)
from ambit_lab.tasks.taskfile import load_task_file, save_task_file, task_from_dict, task_to_dict
from ambit_lab.tasks.trajectory import (
    DURATION_RANGE_S,
    FAMILY_NAMES,
    FamilyName,
    HandTrajectory,
    Task,
    TaskSample,
    Waypoint,
)

__all__ = [
    "DURATION_RANGE_S",
    "FAMILY_NAMES",
    "SHARD_KINDS",
    "FamilyMix",
    "FamilyName",
    "ForwardReachRanges",
    "HandTrajectory",
    "LateralAsymRanges",
    "LowReachRanges",
    "PoseSample",
    "Shard",
    "ShardIntegrityError",
    "ShardSpec",
    "Task",
    "TaskError",
    "TaskFileError",
    "TaskSample",
    "TaskSuiteCfg",
    "TaskValidationError",
    "TransportArcRanges",
    "TraversalRanges",
    "UnknownFamilyError",
    "Waypoint",
    "build_task",
    "load_task_file",
    "make_shard",
    "minjerk_scaling",
    "minjerk_waypoints",
    "read_shard",
    "sample_task",
    "save_task_file",
    "shard_spec",
    "task_from_dict",
    "task_to_dict",
    "write_shard",
]
