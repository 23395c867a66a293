"""The model kinds by name: their config classes and how to build one from a stored config."""

from __future__ import annotations

from typing import Any, Literal, get_args

from ambit_lab.learn.base import StrategyModel
from ambit_lab.learn.cvae import Cvae, CvaeCfg
from ambit_lab.learn.exceptions import LearnError
from ambit_lab.learn.flow import CouplingFlow, FlowCfg
from ambit_lab.learn.flow_matching import FlowMatching, FlowMatchingCfg
from ambit_lab.learn.regressor import Regressor, RegressorCfg

ModelKind = Literal["cvae", "flow", "fm", "regressor"]
MODEL_KINDS: tuple[str, ...] = get_args(ModelKind)
_REGISTRY: dict[str, tuple[type, type[StrategyModel]]] = {
    "cvae": (CvaeCfg, Cvae),
    "flow": (FlowCfg, CouplingFlow),
    "fm": (FlowMatchingCfg, FlowMatching),
    "regressor": (RegressorCfg, Regressor),
}


def model_cfg(kind: str, overrides: dict[str, Any] | None = None) -> Any:
    """The config of model ``kind`` (its defaults, with ``overrides``)."""
    if kind not in _REGISTRY:
        raise LearnError(f"unknown model kind {kind!r}; kinds: {', '.join(MODEL_KINDS)}")
    cfg_cls, _ = _REGISTRY[kind]
    try:
        return cfg_cls(**(overrides or {}))
    except TypeError as err:
        raise LearnError(f"model {kind!r}: bad config ({err})") from None


def build_model(kind: str, x_dims: int, c_dims: int, cfg: Any = None) -> StrategyModel:
    """A fresh model of ``kind`` (``cfg``: its config object or a dict of overrides)."""
    if cfg is None or isinstance(cfg, dict):
        cfg = model_cfg(kind, cfg)
    _, model_cls = _REGISTRY[kind]
    return model_cls(x_dims, c_dims, cfg)  # type: ignore[call-arg]
