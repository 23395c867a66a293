"""The strategy-coordinate panel of a tab (:class:`CoordsPanel`): the eight coordinates of the
oracle candidates and of the drawn samples over time (:mod:`ambit_lab.viz.coords_figure`),
styled as the 3-D fan, with a time cursor and a candidate picker.

The picker stands in for clicks on the lines: viser 1.1's plotly panel forwards no plotly
events to Python (``GuiPlotlyHandle`` has no click callback), so a line cannot be clicked;
hovering a line names its candidate, and the picker (or a click on the 3-D curve) selects it.

The figure is built off the GUI's callback threads (``submit``: the tab's plot worker, which
waits 150 ms, after the scene's batch), so the answer to an edit ("survive: N") leaves first.
The lines are simplified once per fan and per draw (about 0.2 s for 41 candidates); a restyle
(tolerance, constraints, selection) then costs about 10 ms of server CPU: 3 ms to build the
8 x (41 + 16) lines merged into a few dozen traces, the rest to serialise and send them.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
import viser

from ambit_lab.planner.fan import tolerance_index
from ambit_lab.viz.coords_figure import (
    CoordLines,
    CurveStyle,
    Points,
    coord_names,
    coordinate_figure,
    curve_points,
)
from ambit_lab.viz.fan import fan_styles, sample_styles
from ambit_lab.viz.plot_cursor import CursorPlot
from ambit_lab.viz.workbench.gui import _set, empty_figure
from ambit_lab.viz.workbench.panel_state import CoordsState
from ambit_lab.viz.workbench.sampling import SampleResult
from ambit_lab.viz.workbench.state import TabState

NO_PICK = "(none)"
LEGEND = (
    "green valid, orange invalid at the tolerance; grey dotted: struck out by a constraint; "
    "blue: selected; purple dashed: samples (amber: chosen). Hover a line for its name."
)


def sample_verdicts(result: SampleResult) -> tuple[np.ndarray, int | None]:
    """Of a draw: the samples (K,) that failed verification, and the chosen one (None:
    not selected yet, or the fallback)."""
    failed = np.zeros(result.n_samples, dtype=bool)
    sel = result.selection
    if sel is None:
        return failed, None
    for i, v in sel.verdicts:
        failed[i] = not v.passed
    return failed, sel.index


def _one_hot(n: int, i: int | None) -> np.ndarray:
    out = np.zeros(n, dtype=bool)
    if i is not None and 0 <= i < n:
        out[i] = True
    return out


class CoordsPanel:
    """The "Strategy coordinates" folder: the plot, the candidate picker, a legend.

    Args:
        api: the tab's client (or a server, in tests).
        waist_joint_names: the waist group's joints (the last two subplots' titles).
        select: the tab's action selecting candidate k.
        submit: ``submit(key, fn)`` of the worker that builds and sends the figure.
        gate: passed between building the figure and sending it (answers first); returns
            the time it waited [s].
    """

    def __init__(
        self,
        api: viser.ViserServer | viser.ClientHandle,
        waist_joint_names: tuple[str, ...],
        select: Callable[[int], None],
        submit: Callable[[str, Callable[[], None]], None],
        gate: Callable[[], float] | None = None,
    ) -> None:
        self.names = coord_names(waist_joint_names)
        self.select = select
        self.submit = submit
        self.gate = gate
        self._quiet = False
        self._key: tuple[int, int] | None = None  # (fan number, draw) of the data revision
        self._fan: object = None  # the fan shown (held: its number stays its own)
        self._fans = 0  # fans shown so far
        self._revision = 0
        # the simplified lines, computed once per fan and per draw: (key, points)
        self._oracle_points: tuple[int, Points] | None = None
        self._sample_points: tuple[int, Points | None] | None = None
        self._labels: tuple[str, ...] = ()
        self._fan_lines: tuple[tuple[str, ...], np.ndarray] = ((), np.zeros((0, 0, 8)))
        self.last_lines: tuple[CoordLines, CoordLines | None] | None = None  # (oracle, samples)
        g = api.gui
        with g.add_folder("Strategy coordinates"):
            self.handle = g.add_plotly(empty_figure(), aspect=1.35)
            self.picker = g.add_dropdown("select candidate", (NO_PICK,))
            g.add_markdown(LEGEND)
        self.plot = CursorPlot(self.handle)
        self.picker.on_update(self._picked)

    def __repr__(self) -> str:
        return f"CoordsPanel(revision={self._revision}, plot={self.plot!r})"

    def _picked(self, _: Any) -> None:
        label = self.picker.value
        if not self._quiet and label != NO_PICK and label in self._labels:
            self.select(self._labels.index(label))

    def pick(self, k: int) -> None:
        """Choose candidate k in the picker, as a user does (selects it)."""
        _set(self.picker, self._labels[k])

    def refresh(self, st: TabState) -> None:
        """Show the tab's fan, tolerance, constraints, selection and samples: the picker at
        once, the figure on the worker, which then records it in ``st.coords`` (call with the
        tab's lock held: reads ``st``)."""
        fan = st.fan
        if fan is None:
            return
        if fan is not self._fan:  # its labels and coordinates (K, N, 8), once per fan
            self._fan, self._fans = fan, self._fans + 1
            labels = tuple(fan.label(k) for k in range(len(fan)))
            self._fan_lines = (labels, np.stack([s.z_dev for s in fan.strategies]))
        labels, z_dev = self._fan_lines
        self._show_picker(labels, st.selected)
        valid = fan.valid[:, tolerance_index(st.tolerance)]
        mask = st.mask.copy() if len(st.mask) == len(fan) else np.ones(len(fan), dtype=bool)
        rgb, opacity = fan_styles(valid, mask, st.selected)
        oracle = CoordLines(
            t_s=fan.strategies[0].t_s,
            z_dev=z_dev,
            labels=labels,
            style=CurveStyle(rgb, opacity, ~mask, _one_hot(len(fan), st.selected)),
        )
        samples = None
        sp = st.sample
        if sp.result is not None:
            r = sp.result
            feasible = (
                sp.feasible if len(sp.feasible) == r.n_samples else np.ones(r.n_samples, bool)
            )
            failed, chosen = sample_verdicts(r)
            s_rgb, s_opacity = sample_styles(feasible, failed, chosen)
            samples = CoordLines(
                t_s=r.candidates.t_s,
                z_dev=r.candidates.z_dev,
                labels=tuple(f"sample {i}" for i in range(r.n_samples)),
                style=CurveStyle(s_rgb, s_opacity, ~feasible, _one_hot(r.n_samples, chosen)),
            )
        key = (self._fans, 0 if sp.result is None else sp.result.run)
        if key != self._key:
            self._key = key
            self._revision += 1
        revision, selected = f"coords-{self._revision}", st.selected
        self.last_lines = (oracle, samples)

        def build() -> None:
            t0 = time.perf_counter()
            if self._oracle_points is None or self._oracle_points[0] != key[0]:
                self._oracle_points = (key[0], curve_points(oracle))
            if self._sample_points is None or self._sample_points[0] != key[1]:
                self._sample_points = (key[1], None if samples is None else curve_points(samples))
            points = (self._oracle_points[1], self._sample_points[1])
            figure = coordinate_figure(oracle, samples, self.names, revision, points=points)
            waited = self.gate() if self.gate is not None else 0.0  # [s]
            self.plot.show(figure)
            st.coords = CoordsState(
                figures=st.coords.figures + 1,
                revision=revision,
                struck=~mask,
                selected=selected,
                n_samples=0 if samples is None else len(samples.labels),
                build_ms=1e3 * (time.perf_counter() - t0 - waited),
            )

        self.submit("coords", build)

    def _show_picker(self, labels: tuple[str, ...], selected: int | None) -> None:
        self._quiet = True
        try:
            if labels != self._labels:
                self._labels = labels
                self.picker.options = (NO_PICK, *labels)
            value = NO_PICK if selected is None else labels[selected]
            if self.picker.value != value:
                _set(self.picker, value)
        finally:
            self._quiet = False


__all__ = ["LEGEND", "NO_PICK", "CoordsPanel", "sample_verdicts"]
