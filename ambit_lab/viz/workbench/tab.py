"""One workbench tab (:class:`Tab`): its state, GUI, scene, playback clock and background jobs,
and the actions the GUI calls.

An action writes :attr:`Tab.state` (the source of truth), shows the changed parts in the GUI,
flushes those messages, then hands the scene its drawing (sent a moment later by the painter,
so the GUI's answer is not held back by a render frame). Heavy work (sampling and selection)
runs on the tab's job thread; viser runs callbacks on its thread pool (the quick answers, a
constraint's edit or the tolerance, on its event loop when the tab is free: their scene work
then follows on the tab's tail thread, :meth:`Tab.after_answer`), so every action holds
:attr:`Tab.lock`. The heaviest (a closed loop, a live generation, a run anew) run there as heavy
jobs (:mod:`~ambit_lab.viz.workbench.jobs`): one at a time, with a progress bar and a Cancel.
A user's action holds the server's answers-first gate while it answers, and the tab's painter,
plots and jobs wait at the gate while another tab answers
(:mod:`~ambit_lab.viz.workbench.foreground`).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import viser

from ambit_lab.oracle.episode import EpisodeResult
from ambit_lab.planner import (
    Constraint,
    ConstraintError,
    ConstraintSet,
    PelvisKeepOutBox,
    TorsoObstacle,
)
from ambit_lab.planner.fan import (
    Fan,
    default_keep_out_box,
    tolerance_index,
)
from ambit_lab.tasks import Task, load_task_file, read_shard, task_from_dict, task_to_dict
from ambit_lab.viz.fan import fan_styles, sample_styles
from ambit_lab.viz.playback import Execution, execution_figure
from ambit_lab.viz.plot_cursor import TimeCursor
from ambit_lab.viz.rerun_rollout import export_rollout_rrd
from ambit_lab.viz.workbench.author_panel import AuthorPanel
from ambit_lab.viz.workbench.clock import PlaybackClock
from ambit_lab.viz.workbench.closed_loop import ClosedLoopPanel, b1_overlay
from ambit_lab.viz.workbench.config import WorkbenchCfg
from ambit_lab.viz.workbench.coords import CoordsPanel, sample_verdicts
from ambit_lab.viz.workbench.foreground import Foreground
from ambit_lab.viz.workbench.gui import TabGui, empty_figure
from ambit_lab.viz.workbench.hwlog import HardwareLogPanel
from ambit_lab.viz.workbench.jobs import HeavyJobs, JobCancelledError
from ambit_lab.viz.workbench.loop_process import LoopProcesses
from ambit_lab.viz.workbench.sampling import SamplePlanner, SampleResult, feasible_samples
from ambit_lab.viz.workbench.scene import TabScene
from ambit_lab.viz.workbench.shift_panel import ShiftPanel
from ambit_lab.viz.workbench.state import SampleState, TabState
from ambit_lab.viz.workbench.worker import KeyedWorker
from ambit_lab.viz.workbench_data import WorkbenchData
from ambit_lab.viz.workbench_state import StateError, WorkbenchState

Api = viser.ViserServer | viser.ClientHandle


class Tab:
    """One browser tab of the workbench (``api``: its client handle; a server in tests)."""

    def __init__(
        self,
        api: Api,
        data: WorkbenchData,
        cfg: WorkbenchCfg | None = None,
        loops: LoopProcesses | None = None,
        foreground: Foreground | None = None,
    ) -> None:
        self.api = api
        self.data = data
        self.cfg = cfg or WorkbenchCfg()
        self.loops = loops  # the server's closed-loop worker processes (None: on the job thread)
        # the server's gate: any tab's answer first, then this tab's background work
        self.foreground = foreground or Foreground.from_cfg(
            self.cfg, api.get_event_loop() if isinstance(api, viser.ViserServer) else None
        )
        gate = self.wait_for_answers
        self.lock = threading.RLock()
        self.closed = False
        self.answering_on_loop = False  # the action running now runs on viser's event loop
        self.tails = KeyedWorker("tab-answer-tails")  # the scene's part of those answers
        self._tails_due = 0  # tails the loop has yet to hand to that thread
        rob = data.robot
        self.state = TabState(
            saved=WorkbenchState(
                robot=rob.name, data_dir=str(data.data_dir) if data.data_dir else None
            ),
            sample=SampleState(ckpt=str(self.cfg.ckpt), k=self.cfg.k),
        )
        indices = data.episode_indices
        labels = [data.episode_label(i) for i in indices]
        self._label_to_episode = dict(zip(labels, indices, strict=True))
        self.scene = TabScene(
            api, rob, data.support_polygon_xy, self.cfg, self.answering(self.move_box), gate
        )
        self.scene.fan_view.on_pick(self.answering(self.select))  # a click on a curve selects
        self.gui = TabGui(api, self, labels)
        self.jobs = KeyedWorker("tab-jobs", gate=gate)
        self.heavy = HeavyJobs(self.jobs, self.state.job, self.lock, self.gui.job.show)
        self.closed_loop = ClosedLoopPanel(self)
        self.sampling = SamplePlanner(rob, lambda ckpt: data.sampler(ckpt))
        self.clock = PlaybackClock(self._tick, lambda: self.state.playing)
        self.author = AuthorPanel(self)  # Author task: waypoint gizmos, times, save / open
        self.shifts = ShiftPanel(self)  # shift presets in the Constraints folder
        # -- the strategy-coordinate panel, the hardware-log viewer, the plots' time cursor
        self.plot_jobs = KeyedWorker("tab-plots", delay_s=0.15, gate=gate)  # after the scene
        waist = tuple(rob.index.joint_names[i] for i in rob.index.groups["waist"])
        self.coords = CoordsPanel(api, waist, self.select, self.plot_jobs.submit, gate)
        self.hwlog = HardwareLogPanel(self)
        self.cursor = TimeCursor(  # a cursor move is small: it does not wait for the delay
            [self.gui.exec_plot, self.coords.plot, self.hwlog.plot],
            lambda key, fn: self.plot_jobs.submit(key, fn, urgent=True),
            period_s=self.cfg.cursor_period_s,
        )
        self.scene.waist.on_pick(self.answering(self.select))  # a waist curve's click too
        if indices:
            self.load_episode(indices[0])  # its task's samples are drawn ahead (warming the model)

    def __repr__(self) -> str:
        st = self.state
        return (
            f"Tab(episode={st.episode_index}, tolerance={st.tolerance!r}, "
            f"constraints={len(st.constraints)}, samples={st.sample.n_drawn})"
        )

    def answering(self, action: Callable[..., None]) -> Callable[..., None]:
        """``action`` as a callback that answers a user: other tabs' background work waits."""

        def answer(*args: Any) -> None:
            with self.foreground.answering(self):
                action(*args)

        return answer

    def send(self) -> None:
        """Flush this tab's messages (an answer) and let viser's event loop send them before
        this thread goes on (:meth:`~ambit_lab.viz.workbench.foreground.Foreground.let_send`)."""
        self.api.flush()
        self.foreground.let_send()

    def after_answer(self, key: str, fn: Callable[[], None]) -> None:
        """The part of an answer that follows its flushed GUI (the scene's updates, the plots'
        restyle): now, or, when the answer runs on viser's event loop
        (:attr:`answering_on_loop`), on the tab's tail thread, under the tab's lock, as soon as
        the loop has sent the answer (``fn`` reads the state it then finds; a later answer's
        ``key`` replaces it)."""
        if not self.answering_on_loop:
            fn()
            return

        def tail() -> None:
            with self.foreground.answering(self), self.lock:
                if not self.closed:
                    fn()

        def hand_over() -> None:  # on the loop, once it has sent the answer
            self.tails.submit(key, tail)
            self._tails_due -= 1

        self._tails_due += 1  # (on the loop's thread alone)
        self.foreground.after_send(hand_over)

    def wait_for_answers(self) -> float:
        """A checkpoint of this tab's background work: wait while other tabs answer (see
        :mod:`~ambit_lab.viz.workbench.foreground`); the time waited [s]."""
        return self.foreground.wait(self)

    @property
    def fan(self) -> Fan | None:
        return self.state.fan

    def wait_idle(self, timeout_s: float = 30.0) -> bool:
        """Block until the tab's jobs and scene updates are done (tests, scripts)."""
        deadline = time.monotonic() + timeout_s
        with self.lock:  # an answer on a thread, answered, may still be handing out its work
            pass
        while self._tails_due and time.monotonic() < deadline:  # one on the loop, so may it
            time.sleep(0.001)
        ok = self.tails.wait_idle(max(0.0, deadline - time.monotonic()))
        ok = ok and self.jobs.wait_idle(max(0.0, deadline - time.monotonic()))
        ok = ok and self.plot_jobs.wait_idle(max(0.0, deadline - time.monotonic()))
        return ok and self.scene.painter.wait_idle(max(0.0, deadline - time.monotonic()))

    # -- task and episode ----------------------------------------------------------------------
    def load_episode_label(self, label: str) -> None:
        i = self._label_to_episode.get(label)
        if i is not None and i != self.state.episode_index:
            self.load_episode(i)

    def load_episode(self, i: int) -> None:
        """Show dataset episode ``i``: its task, its fan, the first surviving candidate."""
        ep = self.data.episode(i)
        with self.lock:
            self.state.saved.episode, self.state.saved.task = i, None
            label = next(k for k, v in self._label_to_episode.items() if v == i)
            self._show_episode(ep, self.data.fan(i), self.data.task_of(ep), label)

    def _show_episode(
        self, ep: EpisodeResult, fan: Fan, task: Task, episode_label: str | None = None
    ) -> None:
        """Show ``ep`` (its ``fan``, its ``task``), with ``episode_label`` chosen in the episode
        dropdown (None: a task that is not a dataset episode)."""
        st = self.state
        st.episode, st.fan, st.task = ep, fan, task
        st.saved.ghosts = []
        st.sample.result, st.sample.feasible = None, np.zeros(0, dtype=bool)
        self._refilter()
        valid = fan.valid[:, tolerance_index(st.tolerance)]
        ok = np.flatnonzero(valid & st.mask)
        with self.api.atomic():  # one window; the task line last, so that it never shows
            self.gui.show_counts(st)  # beside the old task's counts, should a full window split
            self.gui.show_samples(st)
            self.gui.show_task(st, episode_label)
        self.closed_loop.reset()  # its results were for the previous task
        self.scene.show_task(self.data.hand_targets(task))
        self.scene.show_fan(fan)
        self.scene.show_samples(None)
        self.scene.set_ghosts([])
        self.select(int(ok[0]) if len(ok) else 0)
        self._task_shown()
        self.jobs.submit("ahead", self._sample_ahead)

    def generate_new(self, task: Task | None = None) -> None:
        """Run the oracle live on a new task (the form's family and seed); as a heavy job (the
        GUI's buttons) with a progress bar and a Cancel that stops it at a control step."""
        st = self.state
        seed = int(st.forms.seed)
        task = task or self.data.new_task(st.forms.family, seed)
        st.notes["task"] = f"generating `{task.task_id}` ..."
        self.gui.show_note(st, "task")
        try:
            ep = self.data.generate(
                task,
                seed,
                quick=st.forms.quick,
                progress=self.heavy.progress,
                on_step=lambda k, n: self.heavy.check(),
            )
        except JobCancelledError:
            st.notes["task"] = f"generation of `{task.task_id}` cancelled"
            self.gui.show_note(st, "task")
            raise
        with self.lock:
            st.saved.episode, st.saved.task, st.saved.task_seed = None, task_to_dict(task), seed
            self._show_episode(ep, Fan.from_episode(ep), task)

    def load_source(self) -> None:
        """A task from a shard folder (the form's episode index) or a task file, generated live."""
        path = Path(self.state.forms.source)
        try:
            task = (
                read_shard(path).task(int(self.state.forms.source_index))
                if path.is_dir()
                else load_task_file(path)
            )
        except Exception as err:  # shown to the user, not raised into viser's thread pool
            self.state.notes["task"] = f"cannot load `{path}`: {err}"
            self.gui.show_note(self.state, "task")
            return
        self.generate_new(task)

    # -- fan, selection, ghosts ----------------------------------------------------------------
    def set_tolerance(self, tolerance: str) -> None:
        with self.lock:
            if tolerance == self.state.tolerance:
                return
            self.state.saved.tolerance = tolerance
            self._refilter()
            self._answer_counts()
            self.after_answer("execution", self._show_execution)

    def select(self, k: int) -> None:
        """Select candidate k: highlight its curve, show its stored execution."""
        with self.lock:
            st = self.state
            if st.fan is None or st.episode is None:
                return
            st.saved.selected = k
            st.execution = Execution.from_episode(st.episode, k)
            self.gui.show_selection(st)
            self._show_execution()
            self._style_fan()
            self.seek(st.playback_t_s)  # the time display, the robot at that time

    def set_magnification(self, m: float) -> None:
        """Draw the pelvis curves (oracle, samples) and the constraint shapes ``m`` times their
        true size about the home pelvis (1: true scale), with a scale bar."""
        with self.lock:
            m = float(min(max(m, 1.0), 50.0))
            if m == self.state.magnification:
                return
            self.state.magnification = m
            self.gui.show_magnification(self.state)
            self.scene.set_magnification(m)

    def set_waist_curves(self, visible: bool) -> None:
        """Show or hide the waist curves (the chest point's path of each candidate)."""
        with self.lock:
            self.state.waist_curves = bool(visible)
            self.scene.set_waist_visible(self.state.waist_curves)

    def add_ghost(self) -> None:
        st = self.state
        if st.selected is not None and st.selected not in st.ghosts:
            self.set_ghosts([*st.ghosts, st.selected])

    def ghost_representatives(self) -> None:
        fan = self.state.fan
        if fan is not None:
            i = tolerance_index(self.state.tolerance)
            self.set_ghosts([int(k) for k in np.flatnonzero(fan.representatives[i])])

    def set_ghosts(self, ks: list[int]) -> None:
        with self.lock:
            self.state.saved.ghosts = list(ks)
            self._draw_ghosts()

    def set_ghost_time(self, t_s: float) -> None:
        with self.lock:
            self.state.saved.ghost_t_s = float(t_s)
            self.gui.show_ghost_time(self.state)
            self._draw_ghosts()

    def _draw_ghosts(self) -> None:
        st, rob = self.state, self.data.robot
        if st.episode is None or not st.ghosts:
            self.scene.set_ghosts([])
            return
        ep, t = st.episode, st.saved.ghost_t_s
        self.scene.set_ghosts(
            [rob.qpos_from_q(Execution.from_episode(ep, k).q_at(t)) for k in st.ghosts]
        )

    # -- constraints ---------------------------------------------------------------------------
    def default_box(self) -> PelvisKeepOutBox:
        """The keep-out box "Add keep-out box" adds: across the fan (see the library)."""
        if self.state.fan is None:
            return PelvisKeepOutBox(center_m=(0.3, 0.0, 0.7), size_m=(0.3, 0.6, 0.6))
        return default_keep_out_box(self.state.fan, self.state.tolerance)

    def default_torso(self) -> TorsoObstacle:
        """A pelvis height cap 5 mm above home."""
        return TorsoObstacle(z_max_m=round(float(self.data.q_home[2]) + 0.005, 3))

    def add_constraint(self, c: Constraint) -> str:
        """Add ``c`` (fields, shape) and refilter; its label."""
        with self.lock:
            st = self.state
            st.n_added += 1
            label = f"{c.type_name} {st.n_added}"
            self._set_constraints(ConstraintSet((*st.constraints, c)), [*st.labels, label])
            return label

    def edit_constraint(self, label: str, build: Callable[[], Constraint]) -> None:
        """Replace the constraint ``label`` by what ``build()`` makes of its fields (an invalid
        field is reported, the constraint kept)."""
        with self.lock:
            st = self.state
            try:
                c = build()
            except ConstraintError as err:
                st.notes["constraints"] = f"invalid constraint: {err}"
                self.gui.show_counts(st)
                return
            i = st.constraint_label_index(label)
            if st.constraints.constraints[i] == c:
                return
            cs = list(st.constraints)
            cs[i] = c
            self._set_constraints(ConstraintSet(tuple(cs)), st.labels)

    def move_box(self, label: str, center_m: tuple[float, float, float]) -> None:
        """A keep-out box's gizmo was dragged to ``center_m`` [m]."""
        with self.lock:
            st = self.state
            if label not in st.labels:
                return
            c = st.constraints.constraints[st.constraint_label_index(label)]
            if isinstance(c, PelvisKeepOutBox) and not np.allclose(c.center_m, center_m):
                moved = PelvisKeepOutBox(center_m=center_m, size_m=c.size_m, yaw_deg=c.yaw_deg)
                self.edit_constraint(label, lambda: moved)

    def remove_constraint(self, label: str) -> None:
        with self.lock:
            st = self.state
            if label not in st.labels:
                return
            i = st.constraint_label_index(label)
            keep = [j for j in range(len(st.labels)) if j != i]
            self._set_constraints(
                ConstraintSet(tuple(st.constraints.constraints[j] for j in keep)),
                [st.labels[j] for j in keep],
            )

    def clear_constraints(self) -> None:
        self.set_constraints(ConstraintSet())

    def set_constraints(self, cs: ConstraintSet) -> None:
        """Replace every constraint by those of ``cs`` (new labels)."""
        with self.lock:
            st = self.state
            labels = []
            for c in cs:
                st.n_added += 1
                labels.append(f"{c.type_name} {st.n_added}")
            self._set_constraints(cs, labels)

    def _set_constraints(self, cs: ConstraintSet, labels: list[str]) -> None:
        """The common path of every constraint edit: state, counts, GUI (flushed), scene."""
        st = self.state
        st.with_constraints(cs, labels)
        st.notes.pop("constraints", None)
        self._refilter()
        new_fields = not set(st.labels) <= set(self.gui.editors)
        if new_fields:  # a constraint was added: its fields follow the answer, with the scene
            # (mounting a new box's folder and four fields took the browser 45-70 ms of script,
            # which delayed the count's paint when sent with it)
            self.gui.show_counts(st)
            self.scene.painter.submit("editors", self._show_editors)
        else:
            self.gui.show_constraints(st)  # values of the fields (a dragged box's centre), counts
        self.gui.show_samples(st)
        self.send()  # the answer ("survive: N") leaves before the scene work
        self.after_answer("constraints", self._show_constraints)

    def _show_constraints(self) -> None:
        """The constraints' shapes, the fan's and samples' styles, and a new selection."""
        st = self.state
        self.scene.show_constraints(
            list(zip(st.labels, st.constraints, strict=True)), self.data.q_home[:3]
        )
        self._style_fan()
        if st.sample.result is not None:
            self.jobs.submit("select", self._reselect)

    def _show_editors(self) -> None:
        """The constraints' fields, as the state has them (on the painter thread)."""
        with self.lock:
            if not self.closed:
                self.gui.show_constraints(self.state)

    def _refilter(self) -> None:
        """Mask, counts and violating samples of the fan, and the samples' filter, under the
        current constraints and tolerance."""
        st = self.state
        t0 = time.perf_counter()
        cs = st.constraints
        st.sample.feasible = self._feasible(st.sample.result, cs)
        if st.fan is None:  # an authored task: samples only
            st.mask, st.counts, st.violating = np.zeros(0, dtype=bool), None, None
            return
        st.mask = st.fan.constraint_mask(cs) & st.shift.fan_mask(
            st.episode, len(st.fan), st.payload_kg
        )
        st.counts = st.fan.counts(st.tolerance, st.mask)
        st.violating = st.fan.violating_samples(cs) if len(cs) else None
        st.last_refilter_s = time.perf_counter() - t0

    def _answer_counts(self) -> None:
        self.gui.show_counts(self.state)
        self.gui.show_samples(self.state)
        self.send()
        self.after_answer("style", self._style_fan)

    def _style_fan(self) -> None:
        st = self.state
        if st.fan is not None:
            valid = st.fan.valid[:, tolerance_index(st.tolerance)]
            rgb, opacity = fan_styles(valid, st.mask, st.selected)
            self.scene.style_fan(rgb, opacity, st.violating)
        self._style_samples()
        self.coords.refresh(st)

    def _style_samples(self) -> None:
        sp = self.state.sample
        ahead = self.sampling.ahead if self.cfg.sample_ahead else None
        if ahead is not None:  # the hidden next draw too: the click then sends no restyle
            ok = feasible_samples(ahead, self.state.constraints)
            self.scene.style_prepared(ahead.p_world_pelvis, sample_styles(ok))
        if sp.result is None:
            return
        failed, chosen = sample_verdicts(sp.result)
        self.scene.style_samples(*sample_styles(sp.feasible, failed, chosen))

    # -- samples -------------------------------------------------------------------------------
    def set_sample_params(
        self, *, ckpt: str | None = None, k: int | None = None, seed: int | None = None
    ) -> None:
        sp = self.state.sample
        if ckpt is not None:
            sp.ckpt = ckpt
        if k is not None:
            sp.k = max(1, int(k))
        if seed is not None:
            sp.seed = int(seed)
        self.jobs.submit("ahead", self._sample_ahead)

    def _sample_ahead(self) -> None:
        """Draw the next click's samples now and send them hidden (``WorkbenchCfg.sample_ahead``;
        the job thread): "Sample" then only shows them. The first call also loads the
        checkpoint and builds the selector (about 0.3 s: the model, the verifier's simulation,
        torch's first call); failures are left for the click to report."""
        st = self.state
        task, sp = st.task, st.sample
        if task is None or self.closed:
            return
        try:
            if not self.sampling.ready(sp.ckpt):
                # warm up: the first draw's time is the model's loading, not a draw's
                self.sampling.draw(task, sp.ckpt, sp.k, sp.seed, run=0)
            if not self.cfg.sample_ahead:
                return
            result = self.sampling.draw_ahead(task, sp.ckpt, sp.k, sp.seed)
        except Exception:  # a missing checkpoint: "Sample" says so
            return
        with self.lock:
            if st.task is not task:
                return
            ok = feasible_samples(result, st.constraints)
        self.scene.prepare_samples(result.p_world_pelvis, sample_styles(ok))

    def sample(self) -> None:
        """Draw K strategies for the current task (on the job thread), draw them, then run the
        selector's stages on them."""
        with self.lock:
            sp = self.state.sample
            sp.busy, sp.error = True, ""
            self.gui.show_samples(self.state)
        self.jobs.submit("sample", self._draw_samples)

    def _draw_samples(self) -> None:
        st = self.state
        task = st.task
        if task is None or self.closed:
            return
        sp = st.sample
        try:
            result = self.sampling.draw(task, sp.ckpt, sp.k, sp.seed, run=sp.runs + 1)
        except Exception as err:  # a bad checkpoint path: shown, not raised
            with self.lock:
                sp.busy, sp.error = False, str(err)
                self.gui.show_samples(st)
            return
        with self.lock:
            if st.task is not task:
                return  # the task changed meanwhile
            sp.runs += 1
            sp.result = result
            sp.feasible = self._feasible(result, st.constraints)
            self.gui.show_samples(st)
            style = sample_styles(sp.feasible)

            def drawn() -> None:  # on the painter thread, in the batch of the curves
                with self.lock:
                    sp.drawn_run = result.run
                    if sp.result is not None and sp.result.run == result.run:
                        self.gui.show_samples(st)
                # the coordinate plot follows the selection (_reselect): its Plotly.react takes the
                # browser 100-300 ms of script, which kept "drawn" from being painted when the
                # figure was sent 150 ms after the curves

            self.scene.show_samples(result.p_world_pelvis, style, after=drawn)
        # verification (MuJoCo rollouts) waits until the curves are sent and the browser has had
        # a moment to draw them (see WorkbenchCfg.select_after_draw_s)
        if self.scene.painter.wait_idle(5.0):
            time.sleep(self.cfg.select_after_draw_s)
        self._sample_ahead()  # the next click's draw, sent hidden before the selection's work
        self._reselect()

    def _reselect(self) -> None:
        """Run filter, cost and verification on the current draw under the current
        constraints (the job thread)."""
        st = self.state
        with self.lock:
            result, task, cs, kg = st.sample.result, st.task, st.constraints, st.payload_kg
            if result is None or task is None:
                st.sample.busy = False
                return
            st.sample.busy = True
        self.shifts.check_samples(result, task, kg)  # the payload's CoM check, if any
        selected = self.sampling.select(result, task, cs, kg)
        with self.lock:
            if self.closed:
                return
            sp = st.sample
            if sp.result is not result or st.constraints is not cs or st.payload_kg != kg:
                if sp.result is result:
                    self.jobs.submit("select", self._reselect)  # constraints moved on
                return
            sp.result = selected
            sp.busy = self.jobs.pending("select")
            sp.feasible = self._feasible(selected, cs)
            self.gui.show_samples(st)
            self.send()
            self._style_samples()
            self.coords.refresh(st)

    # -- execution and playback ----------------------------------------------------------------
    def _show_execution(self) -> None:
        """Show the execution's figure and note (with the lock held)."""
        if (what := self._execution_shown()) is not None:
            self._show_execution_parts(self._execution_parts(*what))

    def _execution_shown(
        self,
    ) -> tuple[Execution, Task, str, float | None, Execution | None] | None:
        """What the execution panel shows (read under the lock): the execution, its task, the
        tolerance, t_sat [s] and B1's execution beside it (None: none); None: no execution."""
        st = self.state
        ex, task = st.execution, st.task
        if ex is None or task is None or st.episode is None:
            return None
        t_sat = st.episode.meta.get("t_sat_s")
        return ex, task, st.tolerance, t_sat, self.closed_loop.beside()

    def _execution_parts(
        self, ex: Execution, task: Task, tol: str, t_sat: float | None, b1: Execution | None
    ) -> tuple[dict[str, Any], str]:
        """The execution's figure (plotly JSON) and note (any thread: no state read)."""
        fig = execution_figure(self.data.series(task, ex), tol, t_sat, ex.t_rec_s)
        if b1 is not None:
            fig = b1_overlay(fig, b1)  # B1's hand errors beside ours after a closed loop
        note = f", stopped at {ex.t_end_s:.2f} s" if ex.stopped_early else ""
        return fig, f"{ex.label}{note}"

    def _show_execution_parts(self, parts: tuple[dict[str, Any], str]) -> None:
        self.state.notes["execution"] = parts[1]
        self.gui.show_execution(parts[1], parts[0])

    def play_from_job(self, ex: Execution) -> None:
        """Show the execution ``ex`` (set in the state by a job) and put the clock at 0, from
        the job's thread: its figure (a few ms of pure Python) is built without the tab's
        lock, after the gate (other tabs' answers first); nothing is shown when the tab has
        moved on to another execution meanwhile."""
        self.wait_for_answers()
        with self.lock:
            what = self._execution_shown()
        if what is None or what[0] is not ex:
            return
        parts = self._execution_parts(*what)
        self.wait_for_answers()
        with self.lock:
            now = self._execution_shown()
            same = now is not None and all(a is b for a, b in zip(now, what, strict=True))
            if same and not self.closed:  # (the same execution, tolerance and B1)
                self._show_execution_parts(parts)
                self.seek(0.0)

    def seek(self, t_s: float) -> None:
        """Show the execution at time ``t_s`` [s] (clamped to the task)."""
        with self.lock:
            st = self.state
            st.saved.playback_t_s = float(min(max(t_s, 0.0), st.duration_s))
            self.gui.show_time(st)
            self._pose_robot()
            self.cursor.update(st.playback_t_s, st.playing)

    def _pose_robot(self) -> None:
        st = self.state
        if st.hwlog.active:  # the open hardware log: measured joints, the plan as a ghost
            self.hwlog.pose(st.playback_t_s)
        elif st.execution is not None:
            q = st.execution.q_at(st.playback_t_s)
            self.scene.pose_robot(self.data.robot.qpos_from_q(q))
        self.closed_loop.pose(st.playback_t_s)  # B1's ghost on the same clock

    def play(self) -> None:
        with self.lock:
            st = self.state
            if st.task is not None and st.playback_t_s >= st.duration_s - 1e-6:
                self.seek(0.0)
            st.playing = True
        self.clock.wake()

    def pause(self) -> None:
        with self.lock:
            self.state.playing = False
            self.cursor.update(self.state.playback_t_s, playing=False)  # exactly where it stopped

    def set_speed(self, speed: float) -> None:
        self.state.speed = float(speed)

    def _tick(self, dt_s: float) -> None:
        with self.lock:
            st = self.state
            if st.task is None:
                st.playing = False
                return
            t = st.playback_t_s + dt_s * st.speed
            if t >= st.duration_s:
                t, st.playing = st.duration_s, False
            self.seek(round(t, 2))

    def run_anew(self, b1: bool) -> None:
        """Execute B1 or the selected candidate anew in full dynamics and play it."""
        st = self.state
        if st.task is None or st.fan is None or (not b1 and st.selected is None):
            return
        st.notes["execution"] = "running ..."
        self.gui.show_note(st, "execution")
        k = st.selected
        strategy = None if b1 or k is None else st.fan.strategies[k]
        label = "B1 (run here)" if b1 else f"candidate {k:02d} (run here)"
        try:
            ex = self.data.run(st.task, strategy, label, on_step=self.heavy.stage(0.0, 1.0))
        except JobCancelledError:
            st.notes["execution"] = f"{label}: cancelled"
            self.gui.show_note(st, "execution")
            raise
        with self.lock:
            st.execution = ex
            self._show_execution()
            self.seek(0.0)

    def export_rrd(self) -> Path | None:
        """Write the current execution as a rerun ``.rrd`` (run anew if it has no record)."""
        st = self.state
        if st.execution is None or st.task is None:
            return None
        if st.execution.record is None:
            self.run_anew(b1=False)
        assert st.execution.record is not None
        path = Path(st.forms.rrd_file)
        with self.data.lock:
            export_rollout_rrd(st.execution.record, self.data.robot, path, task=st.task)
        st.notes["execution"] = f"{st.execution.label}: exported `{path}`"
        self.gui.show_note(st, "execution")
        if isinstance(self.api, viser.ClientHandle):
            self.api.send_file_download(path.name, path.read_bytes())
        return path

    # -- state file ----------------------------------------------------------------------------
    def save_state(self) -> Path:
        """Write this tab's saved state to the form's state-file path."""
        with self.lock:
            path = self.state.saved.save(self.state.forms.state_file)
            self.state.notes["state"] = f"saved `{path}`"
            self.gui.show_note(self.state, "state")
        return path

    def load_state(self, path: str | Path | None = None) -> None:
        """Restore a saved state: episode (or generated task), tolerance, constraints,
        selection, ghosts, times."""
        st = self.state
        try:
            saved = WorkbenchState.load(path or st.forms.state_file)
        except (StateError, OSError) as err:
            st.notes["state"] = f"cannot load: {err}"
            self.gui.show_note(st, "state")
            return
        if saved.robot != self.data.robot.name:
            st.notes["state"] = f"the state is for robot {saved.robot!r}"
            self.gui.show_note(st, "state")
            return
        with self.lock:
            st.saved.tolerance = saved.tolerance
            if saved.episode is not None:
                self.load_episode(saved.episode)
            elif saved.task is not None:
                st.forms.seed = saved.task_seed
                self.generate_new(task_from_dict(saved.task))
            self.set_constraints(saved.constraints)
            self.shifts.set_payload(saved.payload_kg)
            if saved.selected is not None:
                self.select(saved.selected)
            self.set_ghost_time(saved.ghost_t_s)
            self.set_ghosts(saved.ghosts)
            self.seek(saved.playback_t_s)
            self.gui.show_selection(st)
            st.notes["state"] = "state loaded"
            self.gui.show_note(st, "state")

    # -- authoring and shifts (hooks of author_panel.py and shift_panel.py) ----------------------
    def _feasible(self, result: SampleResult | None, cs: ConstraintSet) -> np.ndarray:
        """(K,) samples of ``result`` passing ``cs`` and the payload's CoM check."""
        ok = feasible_samples(result, cs)
        if result is None:
            return ok
        return ok & self.state.shift.samples_mask(result.run, len(ok), self.state.payload_kg)

    def _task_shown(self) -> None:
        """A task with its oracle fan is shown: authoring follows it, the payload rechecks."""
        self.author.task_shown()
        self.shifts.fan_changed()

    def show_authored(self, task: Task) -> None:
        """Show an edited task: no oracle fan, no execution, the robot at home; the target
        paths redrawn; the samples drawn anew for it (and selected) when there were some."""
        with self.lock:
            st = self.state
            resample = st.sample.result is not None or st.sample.busy  # drawn, or drawing
            shown = st.execution is not None
            st.task, st.episode, st.fan, st.execution = task, None, None, None
            st.saved.episode, st.saved.task = None, task_to_dict(task)
            st.saved.selected, st.saved.ghosts = None, []
            st.sample.result, st.sample.feasible = None, np.zeros(0, dtype=bool)
            self._refilter()
            self.gui.show_task(st, None)
            self.gui.show_counts(st)
            self.gui.show_samples(st)
            self.gui.show_execution(
                "authored task: no oracle fan, no execution", empty_figure() if shown else None
            )
            self.send()
            self.scene.show_task(self.data.hand_targets(task))
            self.scene.clear_fan()
            self.scene.show_samples(None)
            self.scene.set_ghosts([])
            self.scene.pose_robot(self.data.robot.qpos_from_q(self.data.q_home))
            self.seek(st.playback_t_s)
            if resample:
                self.sample()
            else:
                self.jobs.submit("ahead", self._sample_ahead)

    # -- heavy jobs and the closed loop (jobs.py, closed_loop.py) -----------------------------
    def start_job(self, name: str, work: Callable[[], object]) -> bool:
        """Run ``work`` as the heavy job ``name`` on the job thread (progress bar, Cancel);
        refused, with a note, while another runs."""
        if self.heavy.start(name, work):
            return True
        self.state.notes["execution"] = f"busy: {self.state.job.name} is running"
        self.gui.show_note(self.state, "execution")
        return False

    def cancel_job(self) -> None:
        """Stop the running heavy job at its next control step."""
        self.heavy.cancel()

    def run_closed_loop(self) -> bool:
        """Ours and B1 on the current task, in full dynamics, as a heavy job (see
        :class:`~ambit_lab.viz.workbench.closed_loop.ClosedLoopPanel`)."""
        return self.closed_loop.start()

    def close(self) -> None:
        """Stop the clock, the jobs and the painter (the client's nodes go with the client)."""
        self.closed = True
        self.heavy.cancel()
        self.clock.close()
        self.jobs.close()
        self.tails.close()
        self.plot_jobs.close()
        self.scene.close()


def survivors(fan: Fan, tolerance: str, constraints: ConstraintSet) -> int:
    """What the library says survives: candidates valid at ``tolerance`` that pass
    ``constraints.filter``."""
    keep = constraints.filter(fan.strategies) if len(constraints) else np.ones(len(fan), bool)
    return int((fan.valid[:, tolerance_index(tolerance)] & keep).sum())


__all__ = ["Tab", "survivors"]
