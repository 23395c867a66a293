"""The Author task folder of one tab (:class:`AuthorPanel`): "Edit waypoints" puts a
translation gizmo on each movable hand-target waypoint (:class:`WaypointGizmos`) and its
arrival time on a slider; on a gizmo's release, a slider's or the duration's change, the
edited task is validated like a task file (an invalid edit is refused with the task library's
message, the task kept), shown without an oracle fan (the tab's ``show_authored``), its
frozen-body t_sat computed on the job thread, the samples drawn anew when there were some.
"Save task" writes a task file ``ambit rollout --task-file`` runs; "Open task for editing"
loads one without running the oracle; "Run oracle on this task" runs it (the Task folder's
generation path). The state is :class:`~ambit_lab.viz.workbench.authoring.AuthoringState`.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import viser

from ambit_lab.control.track import frozen_body_t_sat_s
from ambit_lab.tasks import (
    DURATION_RANGE_S,
    Task,
    TaskError,
    load_task_file,
    save_task_file,
    task_to_dict,
)
from ambit_lab.viz.workbench.authoring import (
    WaypointKey,
    moved_waypoint,
    renamed,
    retimed_waypoint,
    validated,
    waypoint_keys,
    waypoint_targets_world,
    waypoint_time_s,
    with_duration,
)
from ambit_lab.viz.workbench.gui import _set, _text
from ambit_lab.viz.workbench.worker import ScenePainter

if TYPE_CHECKING:
    from ambit_lab.viz.workbench.tab import Tab

log = logging.getLogger(__name__)
GIZMO_SCALE = 0.1  # gizmo size [m]
MOVE_TOL_M = 1e-6  # a release closer than this to the waypoint is no edit [m]


class WaypointGizmos:
    """Translation gizmos on hand-target waypoints, drawn through the tab's painter.

    Args:
        api: the tab's client handle (or a server, in tests).
        painter: the tab's scene painter.
        on_release: called with (waypoint, world position (3,) [m]) when a gizmo is let go.
    """

    def __init__(
        self,
        api: viser.ViserServer | viser.ClientHandle,
        painter: ScenePainter,
        on_release: Callable[[WaypointKey, np.ndarray], None],
    ) -> None:
        self.api = api
        self.painter = painter
        self.on_release = on_release
        self.handles: dict[WaypointKey, viser.TransformControlsHandle] = {}
        self._labels: dict[WaypointKey, viser.LabelHandle] = {}

    def __repr__(self) -> str:
        return f"WaypointGizmos({sorted(self.handles)})"

    def show(self, positions: dict[WaypointKey, np.ndarray]) -> None:
        """One gizmo per waypoint at its world position (3,) [m]; others removed."""
        pos = {k: np.array(v, dtype=float) for k, v in positions.items()}
        self.painter.submit("author_gizmos", lambda: self._paint(pos))

    def _paint(self, pos: dict[WaypointKey, np.ndarray]) -> None:
        for key in [k for k in self.handles if k not in pos]:
            self.handles.pop(key).remove()
            self._labels.pop(key).remove()
        scene = self.api.scene
        for key, p in pos.items():
            handle = self.handles.get(key)
            if handle is None:
                side, k = key
                name = f"/author/{side}_{k}"
                handle = scene.add_transform_controls(
                    name, scale=GIZMO_SCALE, disable_rotations=True, position=p
                )
                handle.on_update(self._released(key))
                self.handles[key] = handle
                self._labels[key] = scene.add_label(f"{name}/label", f"{side[0].upper()}{k}")
            elif not np.allclose(handle.position, p, atol=1e-9):
                handle.position = p

    def _released(self, key: WaypointKey) -> Callable[[viser.TransformControlsEvent], None]:
        def callback(event: viser.TransformControlsEvent) -> None:
            if event.phase == "end":
                self.on_release(key, np.asarray(event.target.position, dtype=float))

        return callback


class AuthorPanel:
    """The Author task folder of ``tab`` (its widgets go in ``tab.gui.author_folder``)."""

    def __init__(self, tab: Tab) -> None:
        self.tab = tab
        au = tab.state.authoring
        g = tab.api.gui
        lo, hi = DURATION_RANGE_S
        with tab.gui.author_folder:
            self.edit_cb = g.add_checkbox("Edit waypoints", au.editing)
            self.status_md = g.add_markdown(au.markdown())
            self.duration_sl = g.add_slider("duration [s]", lo, hi, 0.01, lo, visible=False)
            self.times_folder = g.add_folder("waypoint times [s]", visible=False)
            self.path_txt = g.add_text("task file", au.path)
            self.save_btn = g.add_button("Save task")
            self.open_btn = g.add_button("Open task for editing")
            self.oracle_btn = g.add_button("Run oracle on this task")
        self.time_sliders: dict[WaypointKey, viser.GuiSliderHandle[float]] = {}
        self.gizmos = WaypointGizmos(tab.api, tab.scene.painter, self.move_waypoint)
        rob = tab.data.robot  # its pinocchio scratch is per thread
        self.T_world_hand0 = np.stack(  # (2, 4, 4) initial hand poses, left and right
            [rob.T_world_frame(rob.q_home, f) for f in rob.cfg.hand_frames]
        )
        user = tab.gui.user
        self.edit_cb.on_update(lambda _: user(lambda: self.set_editing(bool(self.edit_cb.value))))
        self.duration_sl.on_update(
            lambda _: user(lambda: self.set_duration(float(self.duration_sl.value)))
        )
        self.path_txt.on_update(lambda _: setattr(au, "path", str(self.path_txt.value)))
        self.save_btn.on_click(lambda _: user(self.save))
        self.open_btn.on_click(lambda _: user(lambda: self.open()))
        self.oracle_btn.on_click(lambda _: user(self.run_oracle))

    def __repr__(self) -> str:
        au = self.tab.state.authoring
        return f"AuthorPanel(editing={au.editing}, active={au.active}, dirty={au.dirty})"

    # -- actions -------------------------------------------------------------------------------
    def set_editing(self, on: bool) -> None:
        """Show (or hide) the waypoint gizmos and time sliders; editing starts from the tab's
        current task."""
        tab = self.tab
        with tab.lock:
            st, au = tab.state, tab.state.authoring
            au.editing = on
            if on and au.task is None and st.task is not None:
                self._start(st.task)
            self.show()

    def _start(self, task: Task) -> None:
        """Author ``task`` (the tab's task with its fan): its t_sat from the episode."""
        st, au = self.tab.state, self.tab.state.authoring
        au.task, au.dirty, au.revision, au.error, au.note = task_to_dict(task), False, 0, "", ""
        au.active = False
        t_sat = st.episode.meta.get("t_sat_s") if st.episode is not None else None
        au.t_sat_s = None if t_sat is None else float(t_sat)
        if au.t_sat_s is None:
            self._compute_t_sat(task)

    def task_shown(self) -> None:
        """The tab shows a task with its oracle fan (an episode, or the oracle run on the
        edited task): authoring follows it."""
        st, au = self.tab.state, self.tab.state.authoring
        if st.task is None:
            return
        if au.task is not None and task_to_dict(st.task) == au.task:
            au.active = False  # the oracle ran on the edited task
        elif au.editing:
            self._start(st.task)
        else:
            au.task, au.active, au.dirty, au.error = None, False, False, ""
        self.show()

    def move_waypoint(self, key: WaypointKey, p_world_m: np.ndarray) -> None:
        """A gizmo was released at ``p_world_m`` (3,) [m]: move that waypoint's target there."""
        tab = self.tab
        with tab.lock:
            task, au = tab.state.task, tab.state.authoring
            if task is None or au.task is None or key not in waypoint_keys(au.task):
                return
            now = waypoint_targets_world(task, self.T_world_hand0, [key])[key]
            delta = np.asarray(p_world_m, dtype=float) - now
            if np.linalg.norm(delta) < MOVE_TOL_M:
                return
            self.apply(moved_waypoint(au.task, key, delta))

    def retime(self, key: WaypointKey, t_s: float) -> None:
        """Waypoint ``key`` arrives at ``t_s`` [s]."""
        with self.tab.lock:
            au = self.tab.state.authoring
            if au.task is not None and waypoint_time_s(au.task, key) != t_s:
                self.apply(retimed_waypoint(au.task, key, t_s))

    def set_duration(self, duration_s: float) -> None:
        """The task lasts ``duration_s`` [s]."""
        with self.tab.lock:
            au = self.tab.state.authoring
            if au.task is not None and float(au.task["duration_s"]) != duration_s:
                self.apply(with_duration(au.task, duration_s))

    def apply(self, edited: dict[str, Any]) -> bool:
        """Validate ``edited`` like a task file and show it (True), or refuse it with the task
        library's message and keep the task (False)."""
        tab = self.tab
        with tab.lock:
            au = tab.state.authoring
            named = renamed(edited, au.revision + 1)
            try:
                task = validated(named)
            except TaskError as err:
                au.error = str(err)
                self.show()  # the sliders and gizmos go back to the kept task
                return False
            au.task, au.revision, au.dirty, au.active = named, au.revision + 1, True, True
            au.error, au.note, au.t_sat_s = "", "", None
            tab.show_authored(task)
            self._compute_t_sat(task)
            self.show()
            return True

    def save(self) -> Path | None:
        """Write the tab's task (edited or not) to the panel's task file, atomically."""
        tab = self.tab
        with tab.lock:
            st, au = tab.state, tab.state.authoring
            path = Path(au.path)
            try:
                if st.task is None:
                    raise ValueError("no task to save")
                save_task_file(st.task, path)
            except (TaskError, OSError, ValueError) as err:
                au.note = f"cannot save `{path}`: {err}"
                self.show()
                return None
            au.dirty = False
            au.note = f"saved `{path}`"
            self.show()
            return path

    def open(self, path: str | Path | None = None) -> bool:
        """Load a task file into authoring (no oracle run): the tab shows it without a fan."""
        tab = self.tab
        with tab.lock:
            au = tab.state.authoring
            path = Path(path or au.path)
            try:
                task = load_task_file(path)
            except (TaskError, OSError) as err:
                au.note = f"cannot open: {err}"
                self.show()
                return False
            au.task, au.revision, au.dirty, au.active = task_to_dict(task), 0, False, True
            au.editing, au.error, au.note, au.t_sat_s = True, "", f"opened `{path}`", None
            au.path = str(path)
            tab.show_authored(task)
            self._compute_t_sat(task)
            self.show()
            return True

    def run_oracle(self) -> None:
        """Run the oracle on the tab's task (the Task folder's generation, with its form), as
        a heavy job (progress bar, Cancel)."""
        task = self.tab.state.task
        if task is not None:
            self.tab.start_job("run oracle", lambda: self.tab.generate_new(task))

    def _compute_t_sat(self, task: Task) -> None:
        """The frozen-body t_sat of ``task`` on the job thread (an arms-only track, ~65 ms)."""
        tab, au = self.tab, self.tab.state.authoring
        au.busy = True

        def job() -> None:
            try:
                t_sat, _ = frozen_body_t_sat_s(tab.data.robot, task)
            except Exception as err:  # shown, not raised into the worker
                log.exception("t_sat of %s", task.task_id)
                t_sat, au.note = None, f"t_sat failed: {err}"
            with tab.lock:
                if tab.state.task is not task:
                    return  # edited again meanwhile: its own job follows
                au.t_sat_s, au.busy = (None if t_sat is None else float(t_sat)), False
                tab.gui.show_task(tab.state, None)
                self.show()

        tab.jobs.submit("t_sat", job)

    # -- showing the state ---------------------------------------------------------------------
    def show(self) -> None:
        """The panel's widgets and the gizmos from the state."""
        tab = self.tab
        st, au = tab.state, tab.state.authoring
        editing = au.editing and au.task is not None
        # the gizmos go to the painter before the panel's text leaves: once the page shows the
        # text, the tab's wait_idle covers the gizmos (a test that waited for the text and then
        # for the tab saw no gizmos yet, on a loaded machine)
        keys = waypoint_keys(au.task) if editing and au.task is not None else []
        positions = (
            waypoint_targets_world(st.task, self.T_world_hand0, keys) if st.task is not None else {}
        )
        self.gizmos.show(positions)
        with tab.gui.quiet():
            _set(self.edit_cb, au.editing)
            _text(self.status_md, au.markdown())
            _set(self.path_txt, au.path)
            self.duration_sl.visible = editing
            self.times_folder.visible = editing
            if au.task is not None:
                _set(self.duration_sl, round(float(au.task["duration_s"]), 2))
                self._show_times(au.task)

    def _show_times(self, task: dict[str, Any]) -> None:
        keys = waypoint_keys(task)
        if list(self.time_sliders) != keys:  # another task: new sliders
            for slider in self.time_sliders.values():
                slider.remove()
            self.time_sliders = {}
            hi = DURATION_RANGE_S[1]
            for key in keys:
                side, k = key
                label = f"{'both' if task.get('rigid') else side} waypoint {k}"
                with self.times_folder:
                    slider = self.tab.api.gui.add_slider(label, 0.0, hi, 0.01, 0.0)
                slider.on_update(self._retimed(key, slider))
                self.time_sliders[key] = slider
        for key, slider in self.time_sliders.items():
            _set(slider, round(waypoint_time_s(task, key), 2))

    def _retimed(
        self, key: WaypointKey, slider: viser.GuiSliderHandle[float]
    ) -> Callable[[Any], None]:
        def callback(_: Any) -> None:
            self.tab.gui.user(lambda: self.retime(key, float(slider.value)))

        return callback


__all__ = ["GIZMO_SCALE", "AuthorPanel", "WaypointGizmos"]
