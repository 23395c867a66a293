"""Codec: strategies and conditions as DCT coefficients over the remaining window, windows at
replan times, the robot's home frame and normalisers (paper Sec. IV-B)."""

from ambit_lab.codec.condition import (
    BODY_COORDS,
    HAND_COORDS,
    ConditionCfg,
    ConditionCodec,
    hand_trajectory,
)
from ambit_lab.codec.dct import N_COEFFS, DctCfg, DctCodec, dct_basis
from ambit_lab.codec.exceptions import CodecError, CodecInputError
from ambit_lab.codec.home import HomeFrame
from ambit_lab.codec.normalizer import Normalizer, NormalizerCfg
from ambit_lab.codec.so3 import log_so3, quat_from_matrix, rotvec_angle_between
from ambit_lab.codec.strategy import (
    STRATEGY_COORDS,
    RoundTripErrors,
    StrategyCodec,
    StrategyCodecCfg,
    roundtrip_errors,
    sample_errors,
)
from ambit_lab.codec.windows import (
    WINDOW_DT_S,
    WindowCfg,
    replan_times,
    window_start,
    window_times,
)

__all__ = [
    "BODY_COORDS",
    "HAND_COORDS",
    "N_COEFFS",
    "STRATEGY_COORDS",
    "WINDOW_DT_S",
    "CodecError",
    "CodecInputError",
    "ConditionCfg",
    "ConditionCodec",
    "DctCfg",
    "DctCodec",
    "HomeFrame",
    "Normalizer",
    "NormalizerCfg",
    "RoundTripErrors",
    "StrategyCodec",
    "StrategyCodecCfg",
    "WindowCfg",
    "dct_basis",
    "hand_trajectory",
    "log_so3",
    "quat_from_matrix",
    "replan_times",
    "rotvec_angle_between",
    "roundtrip_errors",
    "sample_errors",
    "window_start",
    "window_times",
]
