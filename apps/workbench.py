"""ambit-lab workbench

Pick a task, browse the fan of valid strategies, draw test-time constraints live and watch the
selected strategy execute in full MuJoCo dynamics, in a browser tab and without writing code.
Every tab has its own state and scene (``server.on_client_connect``): tabs on one server do not
see each other's selection, constraints or playback. The app only wires the GUI; every
computation is a library call (``ambit_lab.planner.fan`` for the fan's data,
``ambit_lab.viz.fan`` for its drawing, ``playback``, ``workbench_data``, ``ambit_lab.planner``
constraints).

Features:
- the robot drawn from the MuJoCo model (``ViserRobot``: meshes merged per body, pose-only
  updates), the floor, the support polygon, the hand target splines with their initial and
  final frames;
- the fan: one clickable tube per candidate pelvis curve, coloured by validity at a chosen
  tolerance, counts valid / total and modes; ghost robots of chosen candidates at a chosen time;
- execution: play, pause, scrub the stored execution, or run B1 / the candidate anew; plotly
  plots of hand errors, CoM margin and pelvis speed with t_sat and t_rec markers;
- constraints: keep-out box (transform gizmo + size fields), torso cap, waist range, forbidden
  lean; each edit refilters the fan (struck-out curves grey, violating samples red);
- save / load the tab's state as JSON, export the execution as a rerun ``.rrd``.

Run: ``ambit app`` or ``.venv/bin/python apps/workbench.py --robot r1 --port 8080``.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import mujoco
import numpy as np
import tyro
import viser

from ambit_lab.model import Robot, load_robot
from ambit_lab.oracle.episode import EpisodeResult
from ambit_lab.planner import (
    Constraint,
    ConstraintError,
    ConstraintSet,
    ForbiddenLean,
    PelvisKeepOutBox,
    TorsoObstacle,
    WaistRange,
)
from ambit_lab.planner.fan import (
    TOLERANCE_NAMES,
    Fan,
    default_keep_out_box,
    tolerance_index,
    violation_segments,
)
from ambit_lab.tasks import FAMILY_NAMES, Task, load_task_file, read_shard, task_to_dict
from ambit_lab.viz import ViserRobot
from ambit_lab.viz.fan import FanView, fan_styles
from ambit_lab.viz.mesh_lod import LOD_SCENE
from ambit_lab.viz.playback import Execution, execution_figure
from ambit_lab.viz.rerun_rollout import export_rollout_rrd
from ambit_lab.viz.task_draw import GhostRobots, TaskView, support_polygon_segments
from ambit_lab.viz.viser_robot import serve_until_interrupted
from ambit_lab.viz.workbench_data import WorkbenchData
from ambit_lab.viz.workbench_state import StateError, WorkbenchState

DEMO_DATA = Path(__file__).resolve().parents[1] / "data" / "r1_demo"  # the shipped R1 data
RANDOM_NEW = "random new"
NO_CANDIDATE = "(none)"
PLAYBACK_DT_S = 0.05  # playback tick [s]
Api = viser.ViserServer | viser.ClientHandle


def _set(handle: Any, value: Any) -> None:
    """Assign a GUI input's value, which fires its ``on_update`` as a user edit does (and
    ``True`` clicks a button); mypy sees the property as read-only."""
    handle.value = value


def _do(fn: Callable[[], object]) -> Callable[[Any], None]:
    """A GUI callback that calls ``fn()`` and drops its result."""

    def callback(_: Any) -> None:
        fn()

    return callback


def _wxyz_yaw(yaw_deg: float) -> tuple[float, float, float, float]:
    h = 0.5 * math.radians(yaw_deg)
    return (math.cos(h), 0.0, 0.0, math.sin(h))


class ConstraintEditor:
    """GUI fields (and scene nodes) of one constraint; :meth:`build` makes the library object."""

    def __init__(self, session: Session, name: str) -> None:
        self.session = session
        self.name = name
        self.folder = session.api.gui.add_folder(name)
        self.nodes: list[viser.SceneNodeHandle] = []

    def build(self) -> Constraint:
        raise NotImplementedError

    def _remove_button(self) -> None:
        with self.folder:
            button = self.session.api.gui.add_button("Remove", color="red")
        button.on_click(_do(lambda: self.session.remove_constraint(self)))

    def changed(self, _: Any = None) -> None:
        self.session.apply_constraints()

    def remove(self) -> None:
        for node in self.nodes:
            node.remove()
        self.folder.remove()


class BoxEditor(ConstraintEditor):
    """Pelvis keep-out box: a translation gizmo moves it, number fields size and yaw it."""

    def __init__(self, session: Session, name: str, box: PelvisKeepOutBox) -> None:
        super().__init__(session, name)
        gui, scene = session.api.gui, session.api.scene
        with self.folder:
            self.center = gui.add_vector3("center [m]", box.center_m, step=0.001)  # type: ignore[arg-type]
            self.size = gui.add_vector3("size [m]", box.size_m, min=(0.001,) * 3, step=0.001)  # type: ignore[arg-type]
            self.yaw = gui.add_number("yaw [deg]", box.yaw_deg, step=1.0)
        self._remove_button()
        root = f"/constraints/{name.replace(' ', '_')}"
        self.gizmo = scene.add_transform_controls(
            f"{root}/gizmo", scale=0.25, disable_rotations=True, position=np.asarray(box.center_m)
        )
        self.box = scene.add_box(
            f"{root}/gizmo/box",
            color=(220, 40, 40),
            dimensions=box.size_m,  # type: ignore[arg-type]
            opacity=0.25,
            wxyz=_wxyz_yaw(box.yaw_deg),
        )
        self.nodes = [self.box, self.gizmo]

        @self.gizmo.on_update
        def _(_: Any) -> None:
            _set(self.center, tuple(float(x) for x in self.gizmo.position))

        self.center.on_update(self._center_changed)
        self.size.on_update(self.changed)
        self.yaw.on_update(self.changed)

    def _center_changed(self, _: Any) -> None:
        if not np.allclose(self.gizmo.position, self.center.value, atol=1e-9):
            self.gizmo.position = np.asarray(self.center.value)
        self.changed()

    def build(self) -> PelvisKeepOutBox:
        box = PelvisKeepOutBox(
            center_m=self.center.value, size_m=self.size.value, yaw_deg=self.yaw.value
        )
        self.box.dimensions = (box.size_m[0], box.size_m[1], box.size_m[2])
        self.box.wxyz = _wxyz_yaw(box.yaw_deg)
        return box


class TorsoEditor(ConstraintEditor):
    """Torso obstacle: a pelvis height cap, drawn as a translucent plate."""

    def __init__(self, session: Session, name: str, c: TorsoObstacle) -> None:
        super().__init__(session, name)
        with self.folder:
            self.z = session.api.gui.add_number("z max [m]", c.z_max_m, step=0.001)
        self._remove_button()
        p = session.data.q_home[:3]
        self.plate = session.api.scene.add_box(
            f"/constraints/{name.replace(' ', '_')}/plate",
            color=(200, 60, 200),
            dimensions=(0.8, 0.8, 0.004),
            opacity=0.3,
            position=(float(p[0]), float(p[1]), c.z_max_m + 0.002),
        )
        self.nodes = [self.plate]
        self.z.on_update(self.changed)

    def build(self) -> TorsoObstacle:
        c = TorsoObstacle(z_max_m=self.z.value)
        p = self.plate.position
        self.plate.position = (float(p[0]), float(p[1]), c.z_max_m + 0.002)
        return c


class WaistEditor(ConstraintEditor):
    """Waist range, per joint in degrees (the library object holds radians)."""

    def __init__(self, session: Session, name: str, c: WaistRange) -> None:
        super().__init__(session, name)
        gui = session.api.gui
        with self.folder:
            lo = tuple(math.degrees(x) for x in c.lo_rad)
            hi = tuple(math.degrees(x) for x in c.hi_rad)
            self.lo = gui.add_vector2("lo [deg]", lo, step=0.5)  # type: ignore[arg-type]
            self.hi = gui.add_vector2("hi [deg]", hi, step=0.5)  # type: ignore[arg-type]
        self._remove_button()
        self.lo.on_update(self.changed)
        self.hi.on_update(self.changed)

    def build(self) -> WaistRange:
        return WaistRange(
            lo_rad=tuple(math.radians(x) for x in self.lo.value),
            hi_rad=tuple(math.radians(x) for x in self.hi.value),
        )


class LeanEditor(ConstraintEditor):
    """Forbidden lean: no more than ``max`` degrees toward a horizontal direction."""

    def __init__(self, session: Session, name: str, c: ForbiddenLean) -> None:
        super().__init__(session, name)
        gui = session.api.gui
        with self.folder:
            self.max_deg = gui.add_number(
                "max lean [deg]", c.max_deg, min=-89.0, max=89.0, step=0.5
            )
            self.direction = gui.add_vector2("direction xy", c.direction_xy, step=0.1)  # type: ignore[arg-type]
        self._remove_button()
        self.max_deg.on_update(self.changed)
        self.direction.on_update(self.changed)

    def build(self) -> ForbiddenLean:
        return ForbiddenLean(max_deg=self.max_deg.value, direction_xy=self.direction.value)


EDITORS: dict[type[Constraint], type[ConstraintEditor]] = {
    PelvisKeepOutBox: BoxEditor,
    TorsoObstacle: TorsoEditor,
    WaistRange: WaistEditor,
    ForbiddenLean: LeanEditor,
}


@dataclass(frozen=True, kw_only=True)
class WorkbenchCfg:
    """How the scene is drawn.

    Attributes:
        face_ratio: fraction of the robot's triangles sent to the browser (1: full meshes).
        shadows: shadow casting by the default lights and the robot (costly without a GPU).
        material: the robot meshes' material (``toon3`` renders in about half the time of
            ``standard`` in software WebGL).
    """

    face_ratio: float = LOD_SCENE
    shadows: bool = False
    material: Literal["standard", "toon3", "toon5"] = "toon3"


class Session:
    """One tab: its state, scene and GUI. ``api`` is a client handle (or, in tests, a server)."""

    def __init__(self, api: Api, data: WorkbenchData, cfg: WorkbenchCfg | None = None) -> None:
        self.api = api
        self.data = data
        self.cfg = cfg or WorkbenchCfg()
        rob = data.robot
        self.state = WorkbenchState(
            robot=rob.name, data_dir=str(data.data_dir) if data.data_dir else None
        )
        self.lock = threading.RLock()  # this tab's callbacks run on viser's thread pool
        self.mj = rob.mj_data()
        self.ghost_mj: list[mujoco.MjData] = []
        self.episode: EpisodeResult | None = None
        self.fan: Fan | None = None
        self.task: Task | None = None
        self.mask = np.zeros(0, dtype=bool)
        self.execution: Execution | None = None
        self.editors: list[ConstraintEditor] = []
        self.n_added = 0
        self.playing = False
        self.last_refilter_s = math.nan  # wall time of the last refilter + redraw [s]
        self._stop = threading.Event()
        self._build_scene(rob)
        self._build_gui()
        self._thread = threading.Thread(target=self._playback_loop, daemon=True)
        self._thread.start()
        indices = data.episode_indices
        if indices:
            self.load_episode(indices[0])

    # -- scene ---------------------------------------------------------------------------------
    def _build_scene(self, rob: Robot) -> None:
        scene = self.api.scene
        scene.configure_default_lights(cast_shadow=self.cfg.shadows)
        scene.add_grid("/floor", width=3.0, height=3.0, cell_size=0.1)
        scene.add_line_segments(
            "/support_polygon",
            support_polygon_segments(self.data.support_polygon_xy),
            (20, 20, 20),
            thickness=0.004,
        )
        # translucent, so the pelvis curves inside the body stay visible
        # by default a tenth of the triangles, no shadows: a browser without a GPU stays responsive
        self.robot = ViserRobot(
            self.api,
            rob.mj_model,
            self.mj,
            frames=rob.cfg.hand_frames,
            opacity=0.45,
            face_ratio=self.cfg.face_ratio,
            cast_shadow=self.cfg.shadows,
            material=self.cfg.material,
            frame_style="lines",
        )
        self.task_view = TaskView(self.api)
        self.fan_view = FanView(self.api)
        self.fan_view.on_pick(self.select)
        self.ghosts = GhostRobots(self.api, rob.mj_model)
        if isinstance(self.api, viser.ClientHandle):
            self.api.camera.position = (1.0, -0.9, 1.05)
            self.api.camera.look_at = (0.05, 0.0, 0.62)

    # -- GUI -----------------------------------------------------------------------------------
    def _build_gui(self) -> None:
        gui = self.api.gui
        gui.add_markdown("**ambit-lab workbench**")
        with gui.add_folder("Task"):
            gui.add_dropdown("robot", (self.data.robot.name,), disabled=True)
            labels = [self.data.episode_label(i) for i in self.data.episode_indices]
            self._label_to_episode = dict(zip(labels, self.data.episode_indices, strict=True))
            self.episode_dd = gui.add_dropdown("episode", (*labels, RANDOM_NEW))
            self.episode_dd.on_update(self._episode_chosen)
            self.family_dd = gui.add_dropdown("family", FAMILY_NAMES)
            self.seed_num = gui.add_number("seed", 0, step=1)
            self.quick_cb = gui.add_checkbox("quick (5 candidates)", True)
            self.generate_btn = gui.add_button("Generate new task")
            self.generate_btn.on_click(_do(lambda: self.generate_new()))
            self.source_txt = gui.add_text("shard dir or task file", "")
            self.source_idx = gui.add_number("shard episode", 0, step=1, min=0)
            self.source_btn = gui.add_button("Load from shard / task file")
            self.source_btn.on_click(_do(lambda: self.load_source()))
            self.progress = gui.add_progress_bar(0.0, visible=False, animated=True)
            self.task_md = gui.add_markdown("")
        with gui.add_folder("Strategy fan"):
            self.tol_dd = gui.add_dropdown("tolerance", TOLERANCE_NAMES, initial_value="mild")
            self.tol_dd.on_update(lambda _: self._tolerance_changed())
            self.counts_md = gui.add_markdown("")
            self.candidate_dd = gui.add_dropdown("candidate", (NO_CANDIDATE,))
            self.candidate_dd.on_update(self._candidate_chosen)
            self.ghost_btn = gui.add_button("Add ghost of selected")
            self.ghost_btn.on_click(_do(lambda: self.add_ghost()))
            self.reps_btn = gui.add_button("Ghosts: mode representatives")
            self.reps_btn.on_click(_do(lambda: self.ghost_representatives()))
            self.clear_ghosts_btn = gui.add_button("Clear ghosts")
            self.clear_ghosts_btn.on_click(_do(lambda: self.set_ghosts([])))
            self.ghost_t = gui.add_slider("ghost t [s]", 0.0, 6.0, 0.05, 0.0)
            self.ghost_t.on_update(lambda _: self._draw_ghosts())
        with gui.add_folder("Execution"):
            self.time_slider = gui.add_slider("t [s]", 0.0, 6.0, 0.01, 0.0)
            self.time_slider.on_update(lambda _: self._time_changed())
            # a read-only text field: it re-renders at once (markdown re-renders lag at 20 Hz)
            self.time_txt = gui.add_text("time", "t = 0.00 s", disabled=True)
            self.play_btn = gui.add_button("Play", icon=viser.Icon.PLAYER_PLAY)
            self.play_btn.on_click(_do(lambda: self.play()))
            self.pause_btn = gui.add_button("Pause", icon=viser.Icon.PLAYER_PAUSE)
            self.pause_btn.on_click(_do(lambda: self.pause()))
            self.speed_dd = gui.add_dropdown("speed", ("0.25", "0.5", "1", "2"), initial_value="1")
            self.run_btn = gui.add_button("Run selected anew")
            self.run_btn.on_click(_do(lambda: self.run_anew(b1=False)))
            self.b1_btn = gui.add_button("Run B1 (reactive)")
            self.b1_btn.on_click(_do(lambda: self.run_anew(b1=True)))
            self.exec_md = gui.add_markdown("")
            self.plot = gui.add_plotly(execution_figure_empty(), aspect=0.9)
            self.rrd_txt = gui.add_text("rrd path", "workbench_execution.rrd")
            self.rrd_btn = gui.add_button("Export execution (.rrd)")
            self.rrd_btn.on_click(_do(lambda: self.export_rrd()))
        with gui.add_folder("Constraints"):
            self.add_box_btn = gui.add_button("Add keep-out box")
            self.add_box_btn.on_click(_do(lambda: self.add_constraint(self._default_box())))
            self.add_torso_btn = gui.add_button("Add torso obstacle")
            self.add_torso_btn.on_click(
                _do(
                    lambda: self.add_constraint(
                        TorsoObstacle(z_max_m=round(float(self.data.q_home[2]) + 0.005, 3))
                    )
                )
            )
            self.add_waist_btn = gui.add_button("Add waist range")
            self.add_waist_btn.on_click(
                _do(
                    lambda: self.add_constraint(
                        WaistRange(lo_rad=(-math.radians(5),) * 2, hi_rad=(math.radians(5),) * 2)
                    )
                )
            )
            self.add_lean_btn = gui.add_button("Add forbidden lean")
            self.add_lean_btn.on_click(_do(lambda: self.add_constraint(ForbiddenLean(max_deg=3.0))))
            self.clear_btn = gui.add_button("Clear constraints")
            self.clear_btn.on_click(_do(lambda: self.set_constraints(ConstraintSet())))
            self.constraint_md = gui.add_markdown("")
        self._constraint_gui_anchor = gui.add_folder("Constraint list")
        with gui.add_folder("State"):
            self.state_txt = gui.add_text("state file", "workbench_state.json")
            self.save_btn = gui.add_button("Save state")
            self.save_btn.on_click(_do(lambda: self.save_state()))
            self.load_btn = gui.add_button("Load state")
            self.load_btn.on_click(_do(lambda: self.load_state()))
            self.state_md = gui.add_markdown("")

    # -- task and episode ----------------------------------------------------------------------
    def _episode_chosen(self, _: Any) -> None:
        label = self.episode_dd.value
        if label == RANDOM_NEW:
            self.generate_new()
        elif (
            label in self._label_to_episode and self._label_to_episode[label] != self.state.episode
        ):
            self.load_episode(self._label_to_episode[label])

    def load_episode(self, i: int) -> None:
        """Show dataset episode ``i``: its task, its fan, the first surviving candidate."""
        ep = self.data.episode(i)
        with self.lock:
            self.state.episode, self.state.task = i, None
            self._show_episode(ep, self.data.fan(i), self.data.task_of(ep))
        label = next(k for k, v in self._label_to_episode.items() if v == i)
        _set(self.episode_dd, label)

    def _show_episode(self, ep: EpisodeResult, fan: Fan, task: Task) -> None:
        self.episode, self.fan, self.task = ep, fan, task
        self.task_view.show(self.data.hand_targets(task))
        self.fan_view.show(fan)
        t_sat = ep.meta.get("t_sat_s")
        self.task_md.content = (
            f"`{task.task_id}` {task.family}, T = {task.duration_s:.2f} s, "
            f"t_sat = {'-' if t_sat is None else f'{t_sat:.2f} s'}, {len(fan)} candidates"
        )
        self.time_slider.max = round(task.duration_s, 2)
        self.ghost_t.max = round(task.duration_s, 2)
        self.candidate_dd.options = tuple(fan.label(k) for k in range(len(fan)))
        self.state.ghosts = []
        self.ghosts.clear()
        self.apply_constraints()
        i = tolerance_index(self.state.tolerance)
        ok = np.flatnonzero(fan.valid[:, i] & self.mask)
        self.select(int(ok[0]) if len(ok) else 0)

    def generate_new(self, task: Task | None = None) -> None:
        """Run the oracle live on a new task (the chosen family and seed), with a progress bar."""
        seed = int(self.seed_num.value)
        task = task or self.data.new_task(self.family_dd.value, seed)
        self.progress.visible = True
        _set(self.progress, 0.0)
        self.task_md.content = f"generating `{task.task_id}` ..."

        def progress(x: float) -> None:
            _set(self.progress, 100.0 * x)

        try:
            ep = self.data.generate(task, seed, quick=self.quick_cb.value, progress=progress)
        finally:
            self.progress.visible = False
        with self.lock:
            self.state.episode, self.state.task, self.state.task_seed = (
                None,
                task_to_dict(task),
                seed,
            )
            self._show_episode(ep, Fan.from_episode(ep), task)

    def load_source(self) -> None:
        """A task from a shard folder (episode index) or a task file, generated live."""
        path = Path(self.source_txt.value)
        try:
            task = (
                read_shard(path).task(int(self.source_idx.value))
                if path.is_dir()
                else load_task_file(path)
            )
        except Exception as err:  # shown to the user, not raised into viser's thread pool
            self.task_md.content = f"cannot load `{path}`: {err}"
            return
        self.generate_new(task)

    # -- fan, selection, ghosts ----------------------------------------------------------------
    def _tolerance_changed(self) -> None:
        with self.lock:
            self.state.tolerance = self.tol_dd.value
            self.apply_constraints()
            self._draw_plot()

    def _candidate_chosen(self, _: Any) -> None:
        if self.fan is None or self.candidate_dd.value == NO_CANDIDATE:
            return
        k = int(self.candidate_dd.value.split()[0])
        if k != self.state.selected:
            self.select(k)

    def select(self, k: int) -> None:
        """Select candidate k: highlight its curve, load its stored execution."""
        with self.lock:
            if self.fan is None or self.episode is None:
                return
            self.state.selected = k
            self.execution = Execution.from_episode(self.episode, k)
            self._restyle()
            _set(self.candidate_dd, self.fan.label(k))
            self._draw_plot()
            self._time_changed()

    def add_ghost(self) -> None:
        if self.state.selected is not None and self.state.selected not in self.state.ghosts:
            self.set_ghosts([*self.state.ghosts, self.state.selected])

    def ghost_representatives(self) -> None:
        if self.fan is not None:
            i = tolerance_index(self.state.tolerance)
            self.set_ghosts([int(k) for k in np.flatnonzero(self.fan.representatives[i])])

    def set_ghosts(self, ks: list[int]) -> None:
        with self.lock:
            self.state.ghosts = list(ks)
            self._draw_ghosts()

    def _draw_ghosts(self) -> None:
        with self.lock:
            if self.episode is None or not self.state.ghosts:
                self.ghosts.clear()
                return
            self.state.ghost_t_s = float(self.ghost_t.value)
            model, rob = self.data.robot.mj_model, self.data.robot
            while len(self.ghost_mj) < len(self.state.ghosts):
                self.ghost_mj.append(mujoco.MjData(model))
            for d, k in zip(self.ghost_mj, self.state.ghosts, strict=False):
                d.qpos[:] = rob.qpos_from_q(
                    Execution.from_episode(self.episode, k).q_at(self.state.ghost_t_s)
                )
                mujoco.mj_kinematics(model, d)
            self.ghosts.set_poses(self.ghost_mj[: len(self.state.ghosts)])

    # -- constraints ---------------------------------------------------------------------------
    def _default_box(self) -> PelvisKeepOutBox:
        if self.fan is None:
            return PelvisKeepOutBox(center_m=(0.3, 0.0, 0.7), size_m=(0.3, 0.6, 0.6))
        return default_keep_out_box(self.fan, self.state.tolerance)

    def add_constraint(self, c: Constraint) -> ConstraintEditor:
        """Add an editor for ``c`` (its fields and scene nodes) and refilter."""
        with self.lock:
            self.n_added += 1
            editor_cls = EDITORS[type(c)]
            with self._constraint_gui_anchor:
                editor = editor_cls(self, f"{c.type_name} {self.n_added}", c)  # type: ignore[call-arg]
            self.editors.append(editor)
            self.apply_constraints()
            return editor

    def remove_constraint(self, editor: ConstraintEditor) -> None:
        with self.lock:
            if editor in self.editors:
                self.editors.remove(editor)
                editor.remove()
            self.apply_constraints()

    def set_constraints(self, cs: ConstraintSet) -> None:
        """Replace every constraint by those of ``cs``."""
        with self.lock:
            for editor in self.editors:
                editor.remove()
            self.editors = []
            for c in cs:
                if type(c) in EDITORS:
                    self.n_added += 1
                    with self._constraint_gui_anchor:
                        self.editors.append(
                            EDITORS[type(c)](self, f"{c.type_name} {self.n_added}", c)  # type: ignore[call-arg]
                        )
            self.apply_constraints()

    def apply_constraints(self) -> None:
        """Rebuild the constraint set from the editors, refilter the fan and redraw it."""
        with self.lock:
            t0 = time.perf_counter()
            try:
                cs = ConstraintSet(tuple(e.build() for e in self.editors))
            except ConstraintError as err:
                self.constraint_md.content = f"invalid constraint: {err}"
                return
            self.state.constraints = cs
            self.constraint_md.content = f"{len(cs)} constraint(s)"
            if self.fan is None:
                return
            self.mask = self.fan.constraint_mask(cs)
            self._restyle(self.fan.violating_samples(cs) if len(cs) else None)
            self.last_refilter_s = time.perf_counter() - t0

    def _restyle(self, violating: np.ndarray | None = None) -> None:
        assert self.fan is not None
        fan, tol = self.fan, self.state.tolerance
        if len(self.mask) != len(fan):
            self.mask = fan.constraint_mask(self.state.constraints)
        valid = fan.valid[:, tolerance_index(tol)]
        rgb, opacity = fan_styles(valid, self.mask, self.state.selected)
        if violating is None and len(self.state.constraints):
            violating = fan.violating_samples(self.state.constraints)
        segs = None if violating is None else violation_segments(fan.p_world_pelvis, violating)
        self.fan_view.restyle(rgb, opacity, segs)
        self.counts_md.content = fan.counts(tol, self.mask).markdown(
            tol, len(self.state.constraints)
        )

    # -- execution -----------------------------------------------------------------------------
    def _draw_plot(self) -> None:
        if self.execution is None or self.task is None or self.episode is None:
            return
        series = self.data.series(self.task, self.execution)
        self.plot.figure = execution_figure(
            series, self.state.tolerance, self.episode.meta.get("t_sat_s"), self.execution.t_rec_s
        )
        ex = self.execution
        note = f", stopped at {ex.t_end_s:.2f} s" if ex.stopped_early else ""
        self.exec_md.content = f"{ex.label}{note}"

    def _time_changed(self) -> None:
        with self.lock:
            t = float(self.time_slider.value)
            self.state.playback_t_s = t
            total = self.task.duration_s if self.task is not None else 0.0
            _set(self.time_txt, f"t = {t:.2f} s / {total:.2f} s")
            if self.execution is not None:
                rob = self.data.robot
                self.mj.qpos[:] = rob.qpos_from_q(self.execution.q_at(t))
                mujoco.mj_kinematics(rob.mj_model, self.mj)
                self.robot.update(self.mj)

    def play(self) -> None:
        if self.task is not None and self.time_slider.value >= self.time_slider.max - 1e-6:
            _set(self.time_slider, 0.0)
        self.playing = True

    def pause(self) -> None:
        self.playing = False

    def _playback_loop(self) -> None:
        while not self._stop.wait(PLAYBACK_DT_S):
            if not self.playing or self.task is None:
                continue
            t = self.time_slider.value + PLAYBACK_DT_S * float(self.speed_dd.value)
            if t >= self.time_slider.max:
                t, self.playing = self.time_slider.max, False
            _set(self.time_slider, round(t, 2))

    def run_anew(self, b1: bool) -> None:
        """Execute B1 or the selected candidate anew in full dynamics and play it."""
        if self.task is None or self.fan is None or (not b1 and self.state.selected is None):
            return
        self.exec_md.content = "running ..."
        k = self.state.selected
        strategy = None if b1 or k is None else self.fan.strategies[k]
        label = "B1 (run here)" if b1 else f"candidate {k:02d} (run here)"
        ex = self.data.run(self.task, strategy, label)
        with self.lock:
            self.execution = ex
            self._draw_plot()
            _set(self.time_slider, 0.0)
            self._time_changed()

    def export_rrd(self) -> Path | None:
        """Write the current execution as a rerun ``.rrd`` (run anew if it has no record)."""
        if self.execution is None or self.task is None:
            return None
        if self.execution.record is None:
            self.run_anew(b1=False)
        assert self.execution.record is not None
        path = Path(self.rrd_txt.value)
        with self.data.lock:
            export_rollout_rrd(self.execution.record, self.data.robot, path, task=self.task)
        self.exec_md.content = f"{self.execution.label}: exported `{path}`"
        if isinstance(self.api, viser.ClientHandle):
            self.api.send_file_download(path.name, path.read_bytes())
        return path

    # -- state file ----------------------------------------------------------------------------
    def save_state(self) -> Path:
        """Write this tab's state to the state-file path."""
        with self.lock:
            path = self.state.save(self.state_txt.value)
        self.state_md.content = f"saved `{path}`"
        return path

    def load_state(self, path: str | Path | None = None) -> None:
        """Restore a state: episode (or generated task), tolerance, constraints, selection,
        ghosts, times."""
        try:
            st = WorkbenchState.load(path or self.state_txt.value)
        except (StateError, OSError) as err:
            self.state_md.content = f"cannot load: {err}"
            return
        if st.robot != self.data.robot.name:
            self.state_md.content = f"the state is for robot {st.robot!r}"
            return
        with self.lock:
            _set(self.tol_dd, st.tolerance)
            self.state.tolerance = st.tolerance
            if st.episode is not None:
                self.load_episode(st.episode)
            elif st.task is not None:
                from ambit_lab.tasks import task_from_dict

                _set(self.seed_num, st.task_seed)
                self.generate_new(task_from_dict(st.task))
            self.set_constraints(st.constraints)
            if st.selected is not None:
                self.select(st.selected)
            _set(self.ghost_t, st.ghost_t_s)
            self.set_ghosts(st.ghosts)
            _set(self.time_slider, st.playback_t_s)
        self.state_md.content = "state loaded"

    def close(self) -> None:
        """Stop the playback thread (the client's nodes go with the client)."""
        self._stop.set()


def execution_figure_empty() -> Any:
    import plotly.graph_objects as go

    fig = go.Figure()
    fig.update_layout(height=120, margin={"l": 10, "r": 10, "t": 10, "b": 10})
    return fig


@dataclass
class Workbench:
    """What :func:`setup` built: the shared data and one :class:`Session` per connected tab."""

    server: viser.ViserServer
    data: WorkbenchData
    sessions: dict[int, Session] = field(default_factory=dict)
    on_session: list[Callable[[Session], None]] = field(default_factory=list)


def setup(
    server: viser.ViserServer,
    robot: Robot,
    data: str | Path | None,
    cfg: WorkbenchCfg | None = None,
) -> Workbench:
    """Serve the workbench on ``server``: each connecting tab gets its own :class:`Session`."""
    wb = Workbench(server, WorkbenchData(robot, data))
    cfg = cfg or WorkbenchCfg()
    server.gui.configure_theme(control_width="large")

    @server.on_client_connect
    def _(client: viser.ClientHandle) -> None:
        session = Session(client, wb.data, cfg)
        wb.sessions[client.client_id] = session
        for cb in wb.on_session:
            cb(session)

    @server.on_client_disconnect
    def _(client: viser.ClientHandle) -> None:
        session = wb.sessions.pop(client.client_id, None)
        if session is not None:
            session.close()

    return wb


def main(
    robot: Literal["r1", "g1"] = "r1",
    data: Path | None = DEMO_DATA,
    host: str = "127.0.0.1",
    port: int = 8080,
) -> None:
    """Serve the workbench at http://HOST:PORT until interrupted (Ctrl-C)."""
    if host not in ("127.0.0.1", "localhost", "::1"):
        print(f"warning: binding to {host}: the workbench has no authentication")
    rob = load_robot(robot)
    server = viser.ViserServer(host=host, port=port)
    if data == DEMO_DATA and robot != "r1":
        data = None  # the shipped data is the R1's
    setup(server, rob, data if data is not None and data.exists() else None)
    serve_until_interrupted(server)


if __name__ == "__main__":
    tyro.cli(main)
