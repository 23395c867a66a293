"""The hardware-log viewer of a tab (:class:`HardwareLogPanel`): open an encoder log with the
sealed command file it executed; the robot replays the measured joints and a ghost the planned
motion, on the tab's playback clock and time slider, beside the analysis' plots on the same
time cursor.

Opening runs on the tab's job worker and goes through the library only: the command file's seal
and schema (:func:`~ambit_lab.hardware.load_command_file`), the log's schema (its reader), and
the pair (:func:`~ambit_lab.hardware.analyze`: the log executed this file, same robot and joint
order). A refusal shows the library's reason. Both replays use the feet as the fixed frame
(:class:`~ambit_lab.hardware.FeetFixedKinematics`), as the analysis does: the supported robot
hung in its harness, but the poses are those the motion implies standing.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from ambit_lab.hardware import (
    CommandFile,
    EncoderLog,
    FeetFixedKinematics,
    HardwareAnalysis,
    HardwareError,
    LogImportError,
    analyze,
    import_csv,
    import_mcap,
    load_command_file,
    read_log,
)
from ambit_lab.hardware.analysis import ARM_GROUPS
from ambit_lab.model import ModelError, Robot
from ambit_lab.viz.hwlog_figure import hardware_log_figure
from ambit_lab.viz.playback import Execution
from ambit_lab.viz.plot_cursor import CursorPlot
from ambit_lab.viz.task_draw import GhostRobots
from ambit_lab.viz.workbench.gui import _set, empty_figure
from ambit_lab.viz.workbench.panel_state import HardwareLogState

if TYPE_CHECKING:
    from ambit_lab.viz.workbench.tab import Tab

PLAN_RGB = (255, 150, 30)  # the planned motion's ghost


def read_encoder_log(path: str | Path) -> EncoderLog:
    """An encoder log by its format: ``.parquet`` (native), ``.csv`` or ``.mcap`` / a ros2 bag
    folder (:mod:`ambit_lab.hardware.importers`).

    Raises:
        LogImportError: another suffix, or a file the importer cannot read.
        LogSchemaError: a log off the schema.
    """
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix == ".parquet":
        return read_log(p)
    if suffix == ".csv":
        return import_csv(p)
    if suffix == ".mcap" or p.is_dir():
        return import_mcap(p)
    raise LogImportError(f"{p}: not an encoder log (.parquet, .csv, .mcap or a ros2 bag folder)")


def replays(robot: Robot, log: EncoderLog, cmd: CommandFile) -> tuple[Execution, Execution]:
    """The measured and the planned motion at the log's times, each pose with the feet as the
    fixed frame (pinocchio layout): the encoders, and the command file interpolated as the
    executor does (uses ``robot.pin_data``: hold the data lock)."""
    feet = FeetFixedKinematics(robot)
    q_meas, _ = feet.trajectory(log.q_rad)
    q_plan, _ = feet.trajectory(cmd.interpolate(log.t_s)[0])
    kind = "simulated" if log.header.simulated else "robot"
    return (
        Execution(t_s=log.t_s, q=q_meas, label=f"measured ({kind} encoders)", t_rec_s=math.inf),
        Execution(t_s=log.t_s, q=q_plan, label="planned (command file)", t_rec_s=math.inf),
    )


def summary_markdown(a: HardwareAnalysis, n_samples: int, duration_s: float) -> str:
    """The open log in two lines: what it is, then its headline figures."""
    kind = "SIMULATED log" if a.simulated else "robot log"
    return (
        f"**open**: {kind}, ep `{a.source_episode}` / `{a.source_strategy}`"
        f"{' +ff' if a.feedforward else ''}, {n_samples} samples, {duration_s:.2f} s, "
        f"seal `{a.command_sha256[:12]}` matches  \n"
        f"pelvis peak {100 * a.pelvis_cmd_peak_m:.2f} cmd / {100 * a.pelvis_meas_peak_m:.2f} cm "
        f"meas; hand error mean {1e3 * a.hand_err_mean_m:.1f} mm "
        f"(max {1e3 * a.hand_err_max_m:.1f}); "
        f"joint error median {1e3 * a.joint_err_median_rad:.1f} mrad; gravity offset "
        f"{1e3 * a.gravity_offset_pred_median_rad:.1f} pred / "
        f"{1e3 * a.gravity_offset_obs_median_rad:.1f} mrad obs (slope {a.gravity_offset_slope:.2f})"
    )


class HardwareLogPanel:
    """The "Hardware log" folder of a tab, and the replay it drives.

    Args:
        tab: the tab (its state, lock, job worker, scene, clock and time slider).
    """

    def __init__(self, tab: Tab) -> None:
        self.tab = tab
        self.robot = tab.data.robot
        idx = self.robot.index
        self.arm_joints = [i for g in ARM_GROUPS for i in idx.groups[g]]
        hs = self.state
        g = tab.api.gui
        with g.add_folder("Hardware log", expand_by_default=False):
            self.log_txt = g.add_text("encoder log", hs.log_path)
            self.cmd_txt = g.add_text("command file", hs.command_path)
            self.open_btn = g.add_button("Open log")
            self.close_btn = g.add_button("Close log", disabled=True)
            self.note_md = g.add_markdown("no log open")
            self.handle = g.add_plotly(empty_figure(), aspect=1.3, visible=False)
        self.plot = CursorPlot(self.handle)
        self._followed: list[CursorPlot] = []  # the cursors the tab moved before a log opened
        self._ghost: GhostRobots | None = None  # built on the painter thread at first use
        self._ghost_mj: mujoco.MjData | None = None
        self.log_txt.on_update(lambda _: setattr(self.state, "log_path", self.log_txt.value))
        self.cmd_txt.on_update(lambda _: setattr(self.state, "command_path", self.cmd_txt.value))
        self.open_btn.on_click(lambda _: self.open())
        self.close_btn.on_click(lambda _: self.close())

    def __repr__(self) -> str:
        return f"HardwareLogPanel(status={self.state.status!r})"

    @property
    def state(self) -> HardwareLogState:
        return self.tab.state.hwlog

    # -- actions -------------------------------------------------------------------------------
    def open(self, log_path: str | None = None, command_path: str | None = None) -> None:
        """Open a log and its command file (the fields' paths unless given), on the job
        worker: refused with the library's reason, or replayed from t = 0."""
        with self.tab.lock:
            hs = self.state
            hs.log_path = log_path or hs.log_path
            hs.command_path = command_path or hs.command_path
            _set(self.log_txt, hs.log_path)
            _set(self.cmd_txt, hs.command_path)
            hs.status, hs.reason = "opening", ""
            self._show()
        self.tab.jobs.submit("hwlog", self._open)

    def _open(self) -> None:
        hs, data = self.state, self.tab.data
        log_path, command_path = hs.log_path, hs.command_path
        try:
            cmd = load_command_file(command_path)  # the seal, then the file's schema
            log = read_encoder_log(log_path)  # the log's schema
            with data.lock:  # analyze and the replays use the robot's pinocchio data
                analysis = analyze(self.robot, log, cmd)  # the pair: seal, robot, joints
                measured, planned = replays(self.robot, log, cmd)
        except (HardwareError, ModelError, OSError) as err:
            reason = str(err)
            if isinstance(err, FileNotFoundError) and not Path(log_path).exists():
                reason += (
                    f" (a simulated log of the file: `ambit hw simulate {command_path} "
                    f"--out {log_path}`)"
                )
            with self.tab.lock:
                self._refuse(reason)
            return
        figure = hardware_log_figure(analysis, self.arm_joints)
        with self.tab.lock:
            if (hs.log_path, hs.command_path) != (log_path, command_path):
                return  # another pair was asked for meanwhile
            st = self.tab.state
            st.playing = False
            if not hs.active:  # the log's clock moves this plot's cursor only
                self._followed = self.tab.cursor.follow([self.plot])
            hs.status, hs.analysis = "open", analysis
            hs.measured, hs.planned = measured, planned
            hs.reason = summary_markdown(analysis, len(log), measured.t_end_s)
            hs.opened += 1
            self.plot.show(figure)
            self.handle.visible = True
            self.tab.gui.time_slider.max = round(measured.t_end_s, 2)
            self._show()
            self.tab.seek(0.0)

    def _refuse(self, reason: str) -> None:
        hs = self.state
        was_open = hs.active
        hs.status, hs.reason = "refused", reason
        hs.analysis = hs.measured = hs.planned = None
        if was_open:
            self._leave()
        self._show()

    def close(self) -> None:
        """Close the log: the tab shows the selected candidate's execution again."""
        with self.tab.lock:
            hs = self.state
            if hs.status == "closed":
                return
            hs.status, hs.reason = "closed", ""
            hs.analysis = hs.measured = hs.planned = None
            self._leave()
            self._show()

    def _leave(self) -> None:
        st = self.tab.state
        st.playing = False
        self.tab.cursor.follow(self._followed)
        self.handle.visible = False
        self.tab.gui.time_slider.max = round(st.duration_s, 2) if st.duration_s > 0 else 6.0
        self.tab.scene.painter.submit("hw_ghost", self._clear_ghost)
        self.tab.seek(st.playback_t_s)

    # -- showing -------------------------------------------------------------------------------
    def _show(self) -> None:
        hs = self.state
        note = {
            "closed": "no log open",
            "opening": "opening (checking the seal, the schema and the pair) ...",
            "open": hs.reason,
            "refused": f"**refused**: {hs.reason}",
        }[hs.status]
        if self.note_md.content != note:
            self.note_md.content = note
        self.close_btn.disabled = hs.status != "open"

    def pose(self, t_s: float) -> None:
        """The robot at the measured joints at ``t_s`` [s], the ghost at the planned ones."""
        hs = self.state
        if hs.measured is None or hs.planned is None:
            return
        q_plan = self.robot.qpos_from_q(hs.planned.q_at(t_s))
        self.tab.scene.pose_robot(self.robot.qpos_from_q(hs.measured.q_at(t_s)))
        self.tab.scene.painter.submit("hw_ghost", lambda: self._paint_ghost(q_plan))

    def _paint_ghost(self, qpos: np.ndarray) -> None:
        model = self.robot.mj_model
        if self._ghost is None or self._ghost_mj is None:
            self._ghost = GhostRobots(self.tab.api, model, prefix="/hw_plan", opacity=0.3)
            self._ghost_mj = mujoco.MjData(model)
        self._ghost_mj.qpos[:] = qpos
        mujoco.mj_kinematics(model, self._ghost_mj)
        self._ghost.set_poses([self._ghost_mj], np.array([PLAN_RGB], dtype=np.uint8))

    def _clear_ghost(self) -> None:
        if self._ghost is not None:
            self._ghost.clear()

    @property
    def ghost_qpos(self) -> np.ndarray | None:
        """The MuJoCo configuration the plan's ghost was last drawn at (None: not drawn)."""
        if self._ghost is None or self._ghost_mj is None or not self._ghost.nodes:
            return None
        return self._ghost_mj.qpos.copy()


__all__ = ["PLAN_RGB", "HardwareLogPanel", "read_encoder_log", "replays", "summary_markdown"]
