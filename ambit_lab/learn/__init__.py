"""Learning: training examples, the CVAE, the conditional coupling flow, flow matching and the
B2 regressor; training with early stopping, checkpoints and the sampler (paper Sec. IV-B)."""

from ambit_lab.learn.base import StrategyModel
from ambit_lab.learn.checkpoint import (
    CHECKPOINT_SCHEMA,
    Checkpoint,
    load_checkpoint,
    save_checkpoint,
)
from ambit_lab.learn.cvae import Cvae, CvaeCfg
from ambit_lab.learn.dataset import (
    SPLITS,
    DatasetCfg,
    Split,
    StrategyDataset,
    build_dataset,
    codec_roundtrip,
    find_shard,
    oracle_strategy_windows,
    split_episodes,
)
from ambit_lab.learn.exceptions import (
    CheckpointError,
    CheckpointMismatchError,
    LearnError,
    TrainingDataError,
)
from ambit_lab.learn.features import FEATURE_NAMES, strategy_features
from ambit_lab.learn.flow import CouplingFlow, FlowCfg
from ambit_lab.learn.flow_matching import FlowMatching, FlowMatchingCfg
from ambit_lab.learn.models import MODEL_KINDS, ModelKind, build_model, model_cfg
from ambit_lab.learn.regressor import Regressor, RegressorCfg
from ambit_lab.learn.sampler import PlanBatch, Sampler
from ambit_lab.learn.train import (
    EpochStats,
    TrainCfg,
    TrainResult,
    train_model,
    train_on_dataset,
)

__all__ = [
    "CHECKPOINT_SCHEMA",
    "FEATURE_NAMES",
    "MODEL_KINDS",
    "SPLITS",
    "Checkpoint",
    "CheckpointError",
    "CheckpointMismatchError",
    "CouplingFlow",
    "Cvae",
    "CvaeCfg",
    "DatasetCfg",
    "EpochStats",
    "FlowCfg",
    "FlowMatching",
    "FlowMatchingCfg",
    "LearnError",
    "ModelKind",
    "PlanBatch",
    "Regressor",
    "RegressorCfg",
    "Sampler",
    "Split",
    "StrategyDataset",
    "StrategyModel",
    "TrainCfg",
    "TrainResult",
    "TrainingDataError",
    "build_dataset",
    "build_model",
    "codec_roundtrip",
    "find_shard",
    "load_checkpoint",
    "model_cfg",
    "oracle_strategy_windows",
    "save_checkpoint",
    "split_episodes",
    "strategy_features",
    "train_model",
    "train_on_dataset",
]
