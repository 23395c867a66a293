"""The GUI of one workbench tab (:class:`TabGui`): the panels' widgets, wired to the tab's
actions, and the functions that show the tab's state in them.

A widget callback calls one action of the tab (which writes the state); showing the state
writes the widgets' values back, and callbacks ignore those echoes (``_quiet``). The labels
the tests and users rely on ("Add keep-out box", the "survive: N" line) are kept as they were.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import math
from collections.abc import Callable, Iterator
from typing import TYPE_CHECKING, Any

import viser

from ambit_lab.planner import (
    Constraint,
    ForbiddenLean,
    PelvisKeepOutBox,
    TorsoObstacle,
    WaistRange,
)
from ambit_lab.planner.fan import TOLERANCE_NAMES
from ambit_lab.tasks import FAMILY_NAMES
from ambit_lab.viz.plot_cursor import CursorPlot
from ambit_lab.viz.workbench.closed_loop_gui import ClosedLoopGui, JobGui
from ambit_lab.viz.workbench.quick import QuickCallback
from ambit_lab.viz.workbench.state import SPEEDS, TabState

if TYPE_CHECKING:
    from ambit_lab.viz.workbench.tab import Tab

log = logging.getLogger(__name__)

RANDOM_NEW = "random new"
NO_CANDIDATE = "(none)"
#: The page's own CSS, sent once per tab as an HTML element (viser has no stylesheet API): each
#: plotly plot gets its layout and paint contained and a compositing layer of its own. An answer
#: that changes a text above a plot moves the plot; without this the browser repainted its SVG
#: (the coordinate plot: about 600 paths). Headless Chromium, "Add keep-out box" / box edit,
#: 24 answers each, interleaved in one page: median 74 / 76 ms plain, 65 / 67 with containment,
#: 59 / 55 with containment and the layer.
PAGE_CSS = "<style>.js-plotly-plot { contain: layout paint; will-change: transform; }</style>"


def _set(handle: Any, value: Any) -> None:
    """Assign a widget's value (mypy sees the property as read-only)."""
    handle.value = value


def _log_failure(done: asyncio.Future[Any]) -> None:
    """Log the failure of a callback handed to a thread (as viser's own thread pool does)."""
    if not done.cancelled() and (err := done.exception()) is not None:
        log.error("workbench: a callback failed", exc_info=err)


def _text(md: viser.GuiMarkdownHandle, content: str) -> None:
    """Set a markdown's content, sending nothing when it is unchanged (each message costs the
    browser a re-render)."""
    if md.content != content:
        md.content = content


def empty_figure() -> Any:
    """A blank plotly figure for the execution plot."""
    import plotly.graph_objects as go

    fig = go.Figure()
    fig.update_layout(height=120, margin={"l": 10, "r": 10, "t": 10, "b": 10})
    return fig


class ConstraintFields:
    """The GUI fields of one constraint in its folder; :meth:`read` builds the constraint.

    A removed constraint's fields are hidden and kept for the next constraint of their type
    (:meth:`reuse`): mounting a folder of fields took the painter 10-20 ms of the interpreter
    under load, a hold that delayed other tabs' answers; showing kept ones is a few messages."""

    def __init__(self, gui: TabGui, label: str) -> None:
        self.gui = gui
        self.label = label
        self.folder = gui.api.gui.add_folder(label, order=gui.next_order())

    def read(self) -> Constraint:
        raise NotImplementedError

    def write(self, c: Constraint) -> None:
        raise NotImplementedError

    def _edited(self) -> None:
        self.gui.tab.edit_constraint(self.label, self.read)

    def _remove_button(self) -> None:
        with self.folder:
            button = self.gui.api.gui.add_button("Remove", color="red")
        button.on_click(self.gui.quick(lambda: self.gui.tab.remove_constraint(self.label)))

    def hide(self) -> None:
        """Hide the folder (kept for :meth:`reuse`)."""
        self.folder.visible = False

    def reuse(self, label: str, c: Constraint) -> None:
        """Show the hidden folder again for constraint ``c`` labelled ``label``, after the
        constraints shown."""
        self.label = label
        self.write(c)
        folder = self.folder
        folder.label, folder.order, folder.visible = label, self.gui.next_order(), True


class BoxFields(ConstraintFields):
    """Keep-out box: centre, size and yaw (the scene's gizmo moves the centre too)."""

    def __init__(self, gui: TabGui, label: str, c: PelvisKeepOutBox) -> None:
        super().__init__(gui, label)
        g = gui.api.gui
        with self.folder:
            self.center = g.add_vector3("center [m]", c.center_m, step=0.001)  # type: ignore[arg-type]
            self.size = g.add_vector3("size [m]", c.size_m, min=(0.001,) * 3, step=0.001)  # type: ignore[arg-type]
            self.yaw = g.add_number("yaw [deg]", c.yaw_deg, step=1.0)
        self._remove_button()
        for field in (self.center, self.size, self.yaw):
            field.on_update(gui.quick(self._edited))

    def read(self) -> PelvisKeepOutBox:
        return PelvisKeepOutBox(
            center_m=self.center.value, size_m=self.size.value, yaw_deg=self.yaw.value
        )

    def write(self, c: Constraint) -> None:
        assert isinstance(c, PelvisKeepOutBox)
        _set(self.center, c.center_m)
        _set(self.size, c.size_m)
        _set(self.yaw, c.yaw_deg)


class TorsoFields(ConstraintFields):
    """Torso obstacle: a pelvis height cap."""

    def __init__(self, gui: TabGui, label: str, c: TorsoObstacle) -> None:
        super().__init__(gui, label)
        with self.folder:
            self.z = gui.api.gui.add_number("z max [m]", c.z_max_m, step=0.001)
        self._remove_button()
        self.z.on_update(gui.quick(self._edited))

    def read(self) -> TorsoObstacle:
        return TorsoObstacle(z_max_m=self.z.value)

    def write(self, c: Constraint) -> None:
        assert isinstance(c, TorsoObstacle)
        _set(self.z, c.z_max_m)


class WaistFields(ConstraintFields):
    """Waist range, per joint in degrees (the constraint holds radians)."""

    def __init__(self, gui: TabGui, label: str, c: WaistRange) -> None:
        super().__init__(gui, label)
        g = gui.api.gui
        with self.folder:
            self.lo = g.add_vector2("lo [deg]", _deg(c.lo_rad), step=0.5)  # type: ignore[arg-type]
            self.hi = g.add_vector2("hi [deg]", _deg(c.hi_rad), step=0.5)  # type: ignore[arg-type]
        self._remove_button()
        self.lo.on_update(gui.quick(self._edited))
        self.hi.on_update(gui.quick(self._edited))

    def read(self) -> WaistRange:
        return WaistRange(
            lo_rad=tuple(math.radians(x) for x in self.lo.value),
            hi_rad=tuple(math.radians(x) for x in self.hi.value),
        )

    def write(self, c: Constraint) -> None:
        assert isinstance(c, WaistRange)
        _set(self.lo, _deg(c.lo_rad))
        _set(self.hi, _deg(c.hi_rad))


class LeanFields(ConstraintFields):
    """Forbidden lean: no more than ``max`` degrees toward a horizontal direction."""

    def __init__(self, gui: TabGui, label: str, c: ForbiddenLean) -> None:
        super().__init__(gui, label)
        g = gui.api.gui
        with self.folder:
            self.max_deg = g.add_number("max lean [deg]", c.max_deg, min=-89.0, max=89.0, step=0.5)
            self.direction = g.add_vector2("direction xy", c.direction_xy, step=0.1)  # type: ignore[arg-type]
        self._remove_button()
        self.max_deg.on_update(gui.quick(self._edited))
        self.direction.on_update(gui.quick(self._edited))

    def read(self) -> ForbiddenLean:
        return ForbiddenLean(max_deg=self.max_deg.value, direction_xy=self.direction.value)

    def write(self, c: Constraint) -> None:
        assert isinstance(c, ForbiddenLean)
        _set(self.max_deg, c.max_deg)
        _set(self.direction, c.direction_xy)


def _deg(rad: tuple[float, ...]) -> tuple[float, ...]:
    return tuple(round(math.degrees(x), 9) for x in rad)


FIELDS: dict[type[Constraint], type[ConstraintFields]] = {
    PelvisKeepOutBox: BoxFields,
    TorsoObstacle: TorsoFields,
    WaistRange: WaistFields,
    ForbiddenLean: LeanFields,
}


class TabGui:
    """The panels of one tab: Task, Strategy fan, Sample, Execution, Constraints, State.

    Args:
        api: the tab's client handle (or a server, in tests).
        tab: the tab whose actions the widgets call.
        episode_labels: the dataset's episodes as dropdown labels, in index order.
        robot_name: shown in the Task panel.
    """

    def __init__(
        self, api: viser.ViserServer | viser.ClientHandle, tab: Tab, episode_labels: list[str]
    ) -> None:
        self.api = api
        self.tab = tab
        self.editors: dict[str, ConstraintFields] = {}
        #: a removed constraint's fields are hidden and kept for the next of their type
        #: (:meth:`ConstraintFields.reuse`); False: removed (a lever the load check measures)
        self.reuse_editors = True
        self._spare: dict[type[ConstraintFields], list[ConstraintFields]] = {}  # hidden ones
        self._order = 0
        self._quiet_depth = 0
        g = api.gui
        st = tab.state
        g.add_markdown("**ambit-lab workbench**")
        g.add_html(PAGE_CSS)
        self.job = JobGui(api, tab.cancel_job)  # the heavy job's progress bar and Cancel
        with g.add_folder("Task"):
            g.add_dropdown("robot", (tab.data.robot.name,), disabled=True)
            self.episode_dd = g.add_dropdown("episode", (*episode_labels, RANDOM_NEW))
            self.episode_dd.on_update(lambda _: self.user(self._episode_chosen))
            self.family_dd = g.add_dropdown("family", FAMILY_NAMES, initial_value=st.forms.family)
            self.seed_num = g.add_number("seed", st.forms.seed, step=1)
            self.quick_cb = g.add_checkbox("quick (5 candidates)", st.forms.quick)
            self.generate_btn = g.add_button("Generate new task")
            self.source_txt = g.add_text("shard dir or task file", st.forms.source)
            self.source_idx = g.add_number("shard episode", st.forms.source_index, step=1, min=0)
            self.source_btn = g.add_button("Load from shard / task file")
            self.task_md = g.add_markdown("")
        self.author_folder = g.add_folder("Author task")  # filled by the tab's AuthorPanel
        with g.add_folder("Strategy fan"):
            self.tol_dd = g.add_dropdown("tolerance", TOLERANCE_NAMES, initial_value=st.tolerance)
            self.counts_md = g.add_markdown("")
            self.magnify_sl = g.add_slider("magnify curves", 1.0, 10.0, 0.5, st.magnification)
            self.waist_cb = g.add_checkbox("waist curves (chest point)", st.waist_curves)
            self.candidate_dd = g.add_dropdown("candidate", (NO_CANDIDATE,))
            self.ghost_btn = g.add_button("Add ghost of selected")
            self.reps_btn = g.add_button("Ghosts: mode representatives")
            self.clear_ghosts_btn = g.add_button("Clear ghosts")
            self.ghost_t = g.add_slider("ghost t [s]", 0.0, 6.0, 0.05, 0.0)
        with g.add_folder("Sample"):
            self.ckpt_txt = g.add_text("checkpoint", st.sample.ckpt)
            self.k_num = g.add_number("K", st.sample.k, step=1, min=1, max=256)
            self.sample_seed = g.add_number("sample seed", st.sample.seed, step=1, min=0)
            self.sample_btn = g.add_button("Sample")
            self.sample_md = g.add_markdown("no samples yet")
            self.stages_md = g.add_markdown("")
        with g.add_folder("Execution"):
            self.time_slider = g.add_slider("t [s]", 0.0, 6.0, 0.01, 0.0)
            # a read-only text field: it re-renders at once (markdown re-renders lag at 20 Hz)
            self.time_txt = g.add_text("time", "t = 0.00 s", disabled=True)
            self.play_btn = g.add_button("Play", icon=viser.Icon.PLAYER_PLAY)
            self.pause_btn = g.add_button("Pause", icon=viser.Icon.PLAYER_PAUSE)
            self.speed_dd = g.add_dropdown(
                "speed", tuple(f"{s:g}" for s in SPEEDS), initial_value=f"{st.speed:g}"
            )
            self.run_btn = g.add_button("Run selected anew")
            self.b1_btn = g.add_button("Run B1 (reactive)")
            self.exec_md = g.add_markdown("")
            self.plot = g.add_plotly(empty_figure(), aspect=0.9)
            self.exec_plot = CursorPlot(self.plot)  # the figure with the playback cursor
            self.rrd_txt = g.add_text("rrd path", st.forms.rrd_file)
            self.rrd_btn = g.add_button("Export execution (.rrd)")
        self.closed_loop = ClosedLoopGui(api, lambda: self.user(tab.run_closed_loop))
        self.constraints_folder = g.add_folder("Constraints")  # the ShiftPanel adds its presets
        with self.constraints_folder:
            self.add_box_btn = g.add_button("Add keep-out box")
            self.add_torso_btn = g.add_button("Add torso obstacle")
            self.add_waist_btn = g.add_button("Add waist range")
            self.add_lean_btn = g.add_button("Add forbidden lean")
            self.clear_btn = g.add_button("Clear constraints")
            self.constraint_md = g.add_markdown("")
        self._constraint_anchor = g.add_folder("Constraint list")
        with g.add_folder("State"):
            self.state_txt = g.add_text("state file", st.forms.state_file)
            self.save_btn = g.add_button("Save state")
            self.load_btn = g.add_button("Load state")
            self.state_md = g.add_markdown("")
        self._wire()

    def __repr__(self) -> str:
        return f"TabGui(editors={sorted(self.editors)})"

    # -- wiring --------------------------------------------------------------------------------
    @contextlib.contextmanager
    def quiet(self) -> Iterator[None]:
        """While showing the state, the widgets' callbacks do nothing (their echoes)."""
        self._quiet_depth += 1
        try:
            yield
        finally:
            self._quiet_depth -= 1

    def user(self, action: Callable[[], object]) -> None:
        """Run a user action, unless the event is the echo of showing the state (checked under
        the tab's lock: the painter thread shows new constraints' fields quietly, and a user's
        edit on another thread must wait for it, not be taken for an echo)."""
        with self.tab.foreground.answering(self.tab), self.tab.lock:
            if self._quiet_depth == 0:
                action()

    def quick(self, action: Callable[[], object]) -> QuickCallback:
        """``action`` (a quick answer: a few ms, no wait) as a callback that viser runs on its
        event loop for a browser's event, which answers there when the tab is free
        (:meth:`answer_on_loop`) and hands it to a thread otherwise; a value assigned in Python
        answers at once, on the assigning thread (:mod:`~ambit_lab.viz.workbench.quick`)."""

        async def on_loop() -> None:
            if not self.answer_on_loop(action):
                done = asyncio.get_running_loop().run_in_executor(None, self.user, action)
                done.add_done_callback(_log_failure)

        return QuickCallback(on_loop, lambda: self.user(action))

    def answer_on_loop(self, action: Callable[[], object]) -> bool:
        """Run a user's ``action`` here, on viser's event loop, if the gate allows it and the
        tab's lock is free now (what follows the answer goes to the tab's tail thread:
        :meth:`~ambit_lab.viz.workbench.tab.Tab.after_answer`); False: nothing was run."""
        tab = self.tab
        if not tab.foreground.on_loop or not tab.lock.acquire(blocking=False):
            return False
        try:
            with tab.foreground.answering(tab):
                if self._quiet_depth == 0:
                    tab.answering_on_loop = True
                    action()
        except Exception:  # as viser's thread pool does: logged, the loop goes on
            log.exception("workbench: a quick answer failed")
        finally:
            tab.answering_on_loop = False
            tab.lock.release()
        return True

    def _on(self, handle: Any, action: Callable[[], object], *, quick: bool = False) -> None:
        cb = self.quick(action) if quick else (lambda _: self.user(action))
        (handle.on_click if hasattr(handle, "on_click") else handle.on_update)(cb)

    def _wire(self) -> None:
        tab, forms = self.tab, self.tab.state.forms

        def form(attr: str, handle: Any, cast: Callable[[Any], Any]) -> None:
            handle.on_update(lambda _: setattr(forms, attr, cast(handle.value)))

        form("family", self.family_dd, str)
        form("seed", self.seed_num, int)
        form("quick", self.quick_cb, bool)
        form("source", self.source_txt, str)
        form("source_index", self.source_idx, int)
        form("state_file", self.state_txt, str)
        form("rrd_file", self.rrd_txt, str)
        self._on(self.generate_btn, lambda: tab.start_job("generate new task", tab.generate_new))
        self._on(self.source_btn, lambda: tab.start_job("load task", tab.load_source))
        self._on(self.candidate_dd, self._candidate_chosen)
        self._on(self.magnify_sl, lambda: tab.set_magnification(float(self.magnify_sl.value)))
        self._on(self.waist_cb, lambda: tab.set_waist_curves(bool(self.waist_cb.value)))
        self._on(self.ghost_btn, tab.add_ghost)
        self._on(self.reps_btn, tab.ghost_representatives)
        self._on(self.clear_ghosts_btn, lambda: tab.set_ghosts([]))
        self._on(self.ghost_t, lambda: tab.set_ghost_time(float(self.ghost_t.value)))
        self._on(self.ckpt_txt, lambda: tab.set_sample_params(ckpt=self.ckpt_txt.value))
        self._on(self.k_num, lambda: tab.set_sample_params(k=int(self.k_num.value)))
        self._on(self.sample_seed, lambda: tab.set_sample_params(seed=int(self.sample_seed.value)))
        self._on(self.sample_btn, tab.sample)
        self._on(self.time_slider, lambda: tab.seek(float(self.time_slider.value)))
        self._on(self.play_btn, tab.play)
        self._on(self.pause_btn, tab.pause)
        self._on(self.speed_dd, lambda: tab.set_speed(float(self.speed_dd.value)))
        self._on(self.run_btn, lambda: tab.start_job("run anew", lambda: tab.run_anew(b1=False)))
        self._on(self.b1_btn, lambda: tab.start_job("run B1", lambda: tab.run_anew(b1=True)))
        self._on(self.rrd_btn, tab.export_rrd)
        # the constraints' edits and the tolerance are quick answers (see ``quick``)
        self._on(self.tol_dd, lambda: tab.set_tolerance(self.tol_dd.value), quick=True)
        self._on(self.add_box_btn, lambda: tab.add_constraint(tab.default_box()), quick=True)
        self._on(self.add_torso_btn, lambda: tab.add_constraint(tab.default_torso()), quick=True)
        self._on(
            self.add_waist_btn,
            lambda: tab.add_constraint(
                WaistRange(lo_rad=(-math.radians(5),) * 2, hi_rad=(math.radians(5),) * 2)
            ),
            quick=True,
        )
        self._on(
            self.add_lean_btn, lambda: tab.add_constraint(ForbiddenLean(max_deg=3.0)), quick=True
        )
        self._on(self.clear_btn, tab.clear_constraints, quick=True)
        self._on(self.save_btn, tab.save_state)
        self._on(self.load_btn, lambda: tab.load_state())

    def _episode_chosen(self) -> None:
        label = self.episode_dd.value
        if label == RANDOM_NEW:
            self.tab.start_job("generate new task", self.tab.generate_new)
        else:
            self.tab.load_episode_label(label)

    def _candidate_chosen(self) -> None:
        if self.candidate_dd.value != NO_CANDIDATE:
            self.tab.select(int(self.candidate_dd.value.split()[0]))

    # -- showing the state ---------------------------------------------------------------------
    def show_task(self, st: TabState, episode_label: str | None) -> None:
        """The task line, the time ranges, the candidate list, the episode chosen."""
        with self.quiet():
            if st.task is None:
                return
            task = st.task
            if st.fan is None:  # an authored task: its t_sat is computed here
                t_sat, fan = st.authoring.t_sat_s, "no oracle fan (authored)"
            else:
                t_sat = st.episode.meta.get("t_sat_s") if st.episode is not None else None
                fan = f"{len(st.fan)} candidates"
            _text(
                self.task_md,
                f"`{task.task_id}` {task.family}, T = {task.duration_s:.2f} s, "
                f"t_sat = {'-' if t_sat is None else f'{t_sat:.2f} s'}, {fan}",
            )
            self.time_slider.max = round(st.duration_s, 2)  # the task's, or an open log's
            self.ghost_t.max = round(task.duration_s, 2)
            self.candidate_dd.options = (
                (NO_CANDIDATE,)
                if st.fan is None
                else tuple(st.fan.label(k) for k in range(len(st.fan)))
            )
            if episode_label is not None:
                _set(self.episode_dd, episode_label)

    def show_counts(self, st: TabState) -> None:
        """The fan's counts: ``N valid / K``, modes, ``survive: N``."""
        n_shifts = len(st.constraints) + (st.payload_kg > 0)  # a payload counts as a shift
        if st.fan is None and st.task is not None:
            _text(self.counts_md, no_fan_markdown(st))
        elif st.counts is not None:
            _text(self.counts_md, st.counts.markdown(st.tolerance, n_shifts))
        n = len(st.constraints)
        _text(self.constraint_md, st.notes.get("constraints") or f"{n} constraint(s)")

    def show_selection(self, st: TabState) -> None:
        with self.quiet():
            if st.fan is not None and st.selected is not None:
                _set(self.candidate_dd, st.fan.label(st.selected))
            _set(self.tol_dd, st.tolerance)

    def show_magnification(self, st: TabState) -> None:
        with self.quiet():
            _set(self.magnify_sl, st.magnification)

    def show_ghost_time(self, st: TabState) -> None:
        with self.quiet():
            _set(self.ghost_t, st.saved.ghost_t_s)

    def show_time(self, st: TabState) -> None:
        """The playback time on the slider and in the read-only display."""
        with self.quiet():
            t = st.playback_t_s
            _set(self.time_slider, round(t, 2))
            _set(self.time_txt, f"t = {t:.2f} s / {st.duration_s:.2f} s")

    def show_execution(self, note: str, figure: Any | None) -> None:
        _text(self.exec_md, note)
        if figure is not None:
            self.exec_plot.show(figure)

    def show_note(self, st: TabState, panel: str) -> None:
        """A panel's status line (``task``, ``execution``, ``state``)."""
        md = {"task": self.task_md, "execution": self.exec_md, "state": self.state_md}[panel]
        _text(md, st.notes.get(panel, ""))

    def show_constraints(self, st: TabState) -> None:
        """One folder of fields per constraint, in order; fields show the state's values."""
        with self.quiet():
            labels = set(st.labels)
            for label in list(self.editors):
                if label not in labels:
                    gone = self.editors.pop(label)
                    if self.reuse_editors:
                        gone.hide()
                        self._spare.setdefault(type(gone), []).append(gone)
                    else:
                        gone.folder.remove()
            for label, c in zip(st.labels, st.constraints, strict=True):
                if (shown := self.editors.get(label)) is not None:
                    shown.write(c)
                    continue
                spare = self._spare.get(FIELDS[type(c)])
                if spare:
                    editor = spare.pop()
                    editor.reuse(label, c)
                else:
                    with self._constraint_anchor:
                        editor = FIELDS[type(c)](self, label, c)  # type: ignore[call-arg]
                self.editors[label] = editor
        self.show_counts(st)

    def show_samples(self, st: TabState) -> None:
        """The Sample panel: its fields, the draw (``drawn: K samples`` once the scene has sent
        the curves) and the selector's stages."""
        sp = st.sample
        with self.quiet():
            _set(self.ckpt_txt, sp.ckpt)
            _set(self.k_num, sp.k)
            _set(self.sample_seed, sp.seed)
        if sp.error:
            _text(self.sample_md, f"sampling failed: {sp.error}")
        elif sp.result is None:
            _text(self.sample_md, "sampling ..." if sp.busy else "no samples yet")
        elif not sp.drawn:
            _text(self.sample_md, f"drawing {sp.result.n_samples} samples ...")
        else:
            _text(self.sample_md, sample_markdown(st))
        _text(self.stages_md, stages_markdown(st))

    def next_order(self) -> float:
        """The GUI order of the next constraint folder shown (after those shown)."""
        self._order += 1
        return float(self._order)

    def editor(self, label: str) -> ConstraintFields:
        """The fields of the constraint labelled ``label``."""
        return self.editors[label]


def sample_markdown(st: TabState) -> str:
    """``drawn: K samples (run n)`` and how many pass the filters now."""
    sp = st.sample
    r = sp.result
    assert r is not None
    return (
        f"**drawn: {r.n_samples} samples (run {r.run})**, seed {r.seed}, "
        f"{r.sample_ms:.0f} ms  \n**{sp.n_feasible} pass the filters**"
        f" ({len(st.constraints)} constraint(s)"
        f"{f', payload {st.payload_kg:g} kg per wrist' if st.payload_kg > 0 else ''})"
    )


def no_fan_markdown(st: TabState) -> str:
    """The fan panel of a task without an oracle fan (an authored one): the samples' counts."""
    sp = st.sample
    samples = (
        f"samples: {sp.n_drawn} drawn, **{sp.n_feasible} pass the filters**"
        if sp.result is not None
        else "no samples yet"
    )
    return (
        "**authored task: no oracle fan** (*Run oracle on this task* in Author task "
        f"generates one)  \n{samples}"
    )


def stages_markdown(st: TabState) -> str:
    """The selector's stages: survivors, costs, each verification, the chosen one."""
    sp = st.sample
    r = sp.result
    if r is None or r.selection is None:
        return "selecting ..." if sp.busy and r is not None else ""
    sel = r.selection
    c, ms = sel.counts, sel.timings_ms
    lines = [
        f"filter: {c['survivors']} / {c['candidates']} survive ({ms.get('filter', 0):.1f} ms)",
        f"cost: {c['survivors']} costed ({ms.get('cost', 0):.1f} ms)",
    ]
    tried = ", ".join(
        f"#{i} {'pass' if v.passed else 'fail'} (C = {sel.terms.total[i]:.3g})"
        for i, v in sel.verdicts
    )
    lines.append(f"verify: {tried or 'nothing to verify'} ({ms.get('verify', 0):.1f} ms)")
    if sel.index is None:
        lines.append("**chosen: none (fallback to home)**")
    else:
        lines.append(f"**chosen: #{sel.index}** (C = {sel.terms.total[sel.index]:.3g})")
    if sp.busy:
        lines.append("re-selecting ...")
    return "  \n".join(lines)


__all__ = [
    "FIELDS",
    "NO_CANDIDATE",
    "RANDOM_NEW",
    "ConstraintFields",
    "TabGui",
    "empty_figure",
    "no_fan_markdown",
    "sample_markdown",
    "stages_markdown",
]
