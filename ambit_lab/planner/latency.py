"""Planning latency: measured on every plan, and optionally simulated.

The paper measures latency but pauses the rollout clock while the planner runs (a zero-latency
planner). Here the runtime can also simulate it: a plan computed from the state measured at t
takes effect at ``t + latency`` (rounded up to the control grid) while the robot keeps executing
the previous reference. The latency is the plan's measured wall time (``measured``) or a fixed
value (``fixed``, deterministic); ``zero`` reproduces the paper's protocol.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from ambit_lab.planner.exceptions import PlannerError

LatencyMode = Literal["zero", "measured", "fixed"]
LATENCY_MODES: tuple[str, ...] = ("zero", "measured", "fixed")


@dataclass(frozen=True, kw_only=True)
class LatencyCfg:
    """How long a plan takes to take effect.

    Attributes:
        mode: ``zero`` (clock paused), ``measured`` (the plan's wall time) or ``fixed``.
        fixed_s: the latency of ``fixed`` [s] >= 0.
    """

    mode: LatencyMode = "zero"
    fixed_s: float = 0.0

    def __post_init__(self) -> None:
        if self.mode not in LATENCY_MODES:
            raise PlannerError(
                f"latency.mode: {self.mode!r} is not one of {', '.join(LATENCY_MODES)}"
            )
        if not (math.isfinite(self.fixed_s) and self.fixed_s >= 0.0):
            raise PlannerError(f"latency.fixed_s: must be a finite number >= 0; got {self.fixed_s}")

    @classmethod
    def parse(cls, text: str) -> LatencyCfg:
        """``zero``, ``measured`` or a number of seconds (``0.3``)."""
        if text in ("zero", "measured"):
            return cls(mode=text)  # type: ignore[arg-type]
        try:
            value = float(text)
        except ValueError:
            raise PlannerError(
                f"latency: expected zero, measured or a number of seconds; got {text!r}"
            ) from None
        return cls(mode="fixed", fixed_s=value)

    def delay_s(self, measured_s: float) -> float:
        """The simulated delay [s] of a plan whose wall time was ``measured_s``."""
        if self.mode == "zero":
            return 0.0
        return measured_s if self.mode == "measured" else self.fixed_s

    def label(self) -> str:
        return f"{self.fixed_s:g}" if self.mode == "fixed" else self.mode


def effect_step(k: int, delay_s: float, dt_s: float) -> int:
    """The control step at which a plan computed at step k takes effect: the first step at or
    after ``t_k + delay_s``."""
    return k + max(0, math.ceil(delay_s / dt_s - 1e-9))


__all__ = ["LATENCY_MODES", "LatencyCfg", "LatencyMode", "effect_step"]
