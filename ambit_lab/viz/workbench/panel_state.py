"""The state, as data, of two workbench panels: the strategy-coordinate plot
(:class:`CoordsState`) and the hardware-log viewer (:class:`HardwareLogState`). Both are parts
of :class:`~ambit_lab.viz.workbench.state.TabState`."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from ambit_lab.hardware.analysis import HardwareAnalysis
from ambit_lab.provenance import REPO
from ambit_lab.viz.playback import Execution

#: The E5 demo pair: the nominal robot's position-control log of episode 5's ``b1`` file, as
#: ``ambit exp run e5`` writes it (or ``ambit hw simulate results/e5/commands/ep5_b1.json
#: --out results/e5/nominal/logs/ep5_b1_pd.parquet``), and that sealed file.
DEFAULT_LOG = REPO / "results" / "e5" / "nominal" / "logs" / "ep5_b1_pd.parquet"
DEFAULT_COMMAND = REPO / "results" / "e5" / "commands" / "ep5_b1.json"

LogStatus = Literal["closed", "opening", "open", "refused"]


@dataclass(kw_only=True)
class CoordsState:
    """The strategy-coordinate panel as last drawn.

    Attributes:
        figures: figures built so far.
        revision: the data revision of the figure shown ("" before the first).
        struck: (K,) oracle candidates drawn struck out (dotted, faded).
        selected: the candidate drawn highlighted (None: none).
        n_samples: samples drawn in it.
        build_ms: wall time of the last figure's build and send [ms].
    """

    figures: int = 0
    revision: str = ""
    struck: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    selected: int | None = None
    n_samples: int = 0
    build_ms: float = 0.0


@dataclass(kw_only=True, eq=False)
class HardwareLogState:
    """The hardware-log viewer: the files chosen and what opening them gave.

    Attributes:
        log_path: the encoder log (``.parquet``, ``.csv``, ``.mcap`` or a ros2 bag folder).
        command_path: the sealed command file it executed.
        status: ``closed``, ``opening``, ``open`` (the tab replays it) or ``refused``.
        reason: why the pair was refused (the library's message), or the open log's summary.
        analysis: the library's analysis of the pair (None unless open).
        measured: the encoders' poses with the feet as the fixed frame, at the log's times.
        planned: the command file's poses (feet fixed) at the same times: the ghost.
        opened: pairs opened so far.
    """

    log_path: str = str(DEFAULT_LOG)
    command_path: str = str(DEFAULT_COMMAND)
    status: LogStatus = "closed"
    reason: str = ""
    analysis: HardwareAnalysis | None = None
    measured: Execution | None = None
    planned: Execution | None = None
    opened: int = 0

    @property
    def active(self) -> bool:
        """A log is open: the robot, the ghost and the time slider replay it."""
        return self.status == "open" and self.measured is not None

    @property
    def duration_s(self) -> float:
        """The open log's duration [s] (0 when none is open)."""
        return self.measured.t_end_s if self.active and self.measured is not None else 0.0


__all__ = ["DEFAULT_COMMAND", "DEFAULT_LOG", "CoordsState", "HardwareLogState", "LogStatus"]
