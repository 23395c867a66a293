"""Loading the compiled extension ``_fastqp`` and handing it the robot's pinocchio model."""

from __future__ import annotations

import importlib
from types import ModuleType
from typing import Any

import pinocchio as pin

BUILD_HINT = "the fast path is not built: run `make ext` (CMake, nanobind, pinocchio from pin)"


def _load() -> tuple[ModuleType | None, str]:
    try:
        return importlib.import_module("ambit_lab.control.fast._fastqp"), ""
    except ImportError as exc:  # not built, or built against other libraries
        return None, f"{BUILD_HINT} ({exc})"


_EXT, _ERROR = _load()


def available() -> bool:
    """Whether the compiled extension is built and loads."""
    return _EXT is not None


def build_hint() -> str:
    """Why the extension is unavailable (empty when it is available)."""
    return _ERROR


def extension() -> Any:
    """The extension module; raises ImportError with the build hint when it is missing."""
    if _EXT is None:
        raise ImportError(_ERROR)
    return _EXT


_TEXTS: dict[int, tuple[pin.Model, str]] = {}


def model_text(model: pin.Model) -> str:
    """The model as pinocchio's text archive (``saveToString``), which the C++ side loads;
    serialised once per model object (a few ms each; every simulation builds three parts)."""
    hit = _TEXTS.get(id(model))
    if hit is None or hit[0] is not model:
        hit = _TEXTS[id(model)] = (model, str(model.saveToString()))
    return hit[1]


def check_same_model(fast: Any, model: pin.Model) -> None:
    """The C++ copy of the model has the same dimensions and the same frames, in the same
    order (frame ids are passed as integers); raises RuntimeError otherwise."""
    names = [f.name for f in model.frames]
    if (fast.nq, fast.nv) != (model.nq, model.nv) or list(fast.frame_names()) != names:
        raise RuntimeError("the C++ model differs from the pinocchio model it was loaded from")
