"""The state of one workbench tab as data (:class:`TabState`): the single source of truth that
the tab's GUI reads and writes and its scene draws. Counts (valid, surviving, modes, samples
that pass the filters) live here, not in the page's markdown.

What a state file holds is :class:`~ambit_lab.viz.workbench_state.WorkbenchState`
(``TabState.saved``); the rest is derived from it and from the data (the loaded episode, the
fan, its constraint mask and counts, the execution shown, the latest samples).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ambit_lab.oracle.episode import EpisodeResult
from ambit_lab.planner import ConstraintSet
from ambit_lab.planner.fan import Fan, FanCounts
from ambit_lab.tasks import Task
from ambit_lab.viz.playback import Execution
from ambit_lab.viz.workbench.authoring import AuthoringState
from ambit_lab.viz.workbench.closed_loop import ClosedLoopState
from ambit_lab.viz.workbench.jobs import JobState
from ambit_lab.viz.workbench.panel_state import CoordsState, HardwareLogState
from ambit_lab.viz.workbench.sampling import SampleResult
from ambit_lab.viz.workbench.shifts import ShiftState
from ambit_lab.viz.workbench_state import WorkbenchState

SPEEDS: tuple[float, ...] = (0.25, 0.5, 1.0, 2.0)  # playback speeds offered [-]


@dataclass(kw_only=True)
class SampleState:
    """The Sample panel: what to draw from and the latest draw.

    Attributes:
        ckpt: checkpoint path of the sampler.
        k: samples per draw.
        seed: the draw's seed.
        runs: draws made so far in this tab.
        result: the latest draw and its selection (None: none yet).
        drawn_run: the draw whose curves the scene has sent to the browser (0: none).
        feasible: (K,) samples passing the tab's current constraints (the filter stage, live).
        busy: a draw or a re-selection is running.
        error: the last failure, shown to the user ("" when none).
    """

    ckpt: str
    k: int = 16
    seed: int = 0
    runs: int = 0
    result: SampleResult | None = None
    drawn_run: int = 0
    feasible: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    busy: bool = False
    error: str = ""

    @property
    def n_drawn(self) -> int:
        """Samples drawn by the latest draw (0: none)."""
        return 0 if self.result is None else self.result.n_samples

    @property
    def drawn(self) -> bool:
        """The latest draw's curves have been sent to the browser."""
        return self.result is not None and self.drawn_run == self.result.run

    @property
    def n_feasible(self) -> int:
        """Samples of the latest draw that pass the current constraints."""
        return int(self.feasible[: self.n_drawn].sum())


@dataclass(kw_only=True)
class Forms:
    """What the user typed or chose in the GUI that is not yet applied: the new-task form, the
    source and file paths.

    Attributes:
        family: family of a new task; seed: its seed; quick: 5 candidates instead of 41.
        source: a shard folder or a task file; source_index: the shard episode.
        state_file: where Save state / Load state go; rrd_file: where the export goes.
    """

    family: str = "forward_reach"
    seed: int = 0
    quick: bool = True
    source: str = ""
    source_index: int = 0
    state_file: str = "workbench_state.json"
    rrd_file: str = "workbench_execution.rrd"


@dataclass(kw_only=True, eq=False)
class TabState:
    """Everything one tab shows.

    Attributes:
        saved: what a state file holds (episode or task, tolerance, selection, ghosts, times,
            constraints).
        labels: one GUI label per constraint of ``saved.constraints`` (``keep-out box 1``).
        n_added: constraints added so far (numbers the labels).
        episode: the episode shown (dataset or generated); task: its task.
        fan: its fan; mask: (K,) candidates passing the constraints; counts: the fan's counts
            at the tolerance under the constraints; violating: (K, N) samples that violate.
        execution: the execution shown (stored or run here).
        playing: the playback clock runs; speed: its rate [-].
        magnification: the pelvis curves and constraint shapes are drawn this many times their
            true size about the home pelvis [-] (1: true scale).
        waist_curves: the waist curves (chest paths) are drawn.
        sample: the Sample panel.
        forms: the GUI's forms (new task, paths).
        job: the heavy job running (closed loop, generation, run anew), its progress and how
            the last one ended.
        closed_loop: the Closed loop panel (ours and B1 on the task, their figures).
        notes: one status line per panel (``task``, ``constraints``, ``execution``, ``state``).
        last_refilter_s: wall time of the last refilter [s].
        authoring: the Author task panel (the edited task, t_sat, the last refused edit).
        shift: the shift presets (the payload check's masks; the payload is in ``saved``).
        coords: the strategy-coordinate panel as drawn.
        hwlog: the hardware-log viewer (while a log is open, the playback replays it).
    """

    saved: WorkbenchState
    labels: list[str] = field(default_factory=list)
    n_added: int = 0
    episode: EpisodeResult | None = None
    task: Task | None = None
    fan: Fan | None = None
    mask: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    counts: FanCounts | None = None
    violating: np.ndarray | None = None
    execution: Execution | None = None
    playing: bool = False
    speed: float = 1.0
    magnification: float = 1.0
    waist_curves: bool = True
    sample: SampleState = field(default_factory=lambda: SampleState(ckpt=""))
    forms: Forms = field(default_factory=Forms)
    job: JobState = field(default_factory=JobState)
    closed_loop: ClosedLoopState = field(default_factory=ClosedLoopState)
    notes: dict[str, str] = field(default_factory=dict)
    last_refilter_s: float = math.nan
    authoring: AuthoringState = field(default_factory=AuthoringState)
    shift: ShiftState = field(default_factory=ShiftState)
    # the strategy-coordinate panel and the hardware-log viewer
    coords: CoordsState = field(default_factory=CoordsState)
    hwlog: HardwareLogState = field(default_factory=HardwareLogState)

    # read-only views of the saved part, the names the callers use
    @property
    def tolerance(self) -> str:
        return self.saved.tolerance

    @property
    def constraints(self) -> ConstraintSet:
        return self.saved.constraints

    @property
    def episode_index(self) -> int | None:
        return self.saved.episode

    @property
    def selected(self) -> int | None:
        return self.saved.selected

    @property
    def ghosts(self) -> list[int]:
        return self.saved.ghosts

    @property
    def playback_t_s(self) -> float:
        return self.saved.playback_t_s

    @property
    def payload_kg(self) -> float:
        """The test-time payload on each wrist [kg] (0: none)."""
        return self.saved.payload_kg

    @property
    def duration_s(self) -> float:
        """The playback's duration [s]: the open hardware log's, else the task's (0 without a
        task)."""
        if self.hwlog.active:
            return self.hwlog.duration_s
        return 0.0 if self.task is None else float(self.task.duration_s)

    def to_dict(self) -> dict[str, object]:
        """The saved part as JSON (:meth:`WorkbenchState.to_dict`)."""
        return self.saved.to_dict()

    def constraint_label_index(self, label: str) -> int:
        """Index of the constraint labelled ``label``.

        Raises:
            KeyError: no such label; the message lists them.
        """
        try:
            return self.labels.index(label)
        except ValueError:
            raise KeyError(f"no constraint {label!r}; constraints: {self.labels}") from None

    def with_constraints(self, constraints: ConstraintSet, labels: list[str]) -> None:
        """Replace the constraints and their labels (same length)."""
        if len(constraints) != len(labels):
            raise ValueError(f"{len(constraints)} constraints but {len(labels)} labels")
        self.saved.constraints = constraints
        self.labels = list(labels)


__all__ = ["SPEEDS", "Forms", "SampleState", "TabState"]
