"""The workbench's configuration: how the scene is drawn, where the sampler comes from."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from ambit_lab.provenance import REPO
from ambit_lab.viz.mesh_lod import LOD_SCENE
from ambit_lab.viz.workbench.heap import CLOSED_TABS_MOST
from ambit_lab.viz.workbench.loop_process import WORKER_IDLE, WORKER_NICE

DEFAULT_CKPT = REPO / "data" / "models" / "r1_cvae.pt"  # the shipped R1 CVAE


@dataclass(frozen=True, kw_only=True)
class WorkbenchCfg:
    """How the workbench draws and samples.

    Attributes:
        face_ratio: fraction of the robot's triangles sent to the browser (1: full meshes).
        shadows: shadow casting by the default lights and the robot (costly without a GPU).
        material: the robot meshes' material (``toon3`` renders in about half the time of
            ``standard`` in software WebGL).
        scene_delay_s: scene updates go out this long after the GUI's answer [s] (see
            :class:`~ambit_lab.viz.workbench.worker.ScenePainter`).
        ckpt: the Sample panel's default checkpoint.
        k: the Sample panel's default sample count.
        cursor_period_s: during playback the plots' time cursors move at most this often [s]
            (each move re-sends a figure: in headless Chromium the coordinate plot's
            ``Plotly.react`` takes 90-150 ms, and a cursor at 4 Hz cut the playback's frame
            rate from about 4.5 to 3 frames/s); exact on pause and seek.
        select_after_draw_s: after "Sample", the selector's verification starts this long
            after the curves were sent [s]: started at once, its MuJoCo rollouts took the GIL
            and the second core while the curves were sent (200 ms instead of 10) and drawn.
            0.6 s, not 0.25: without a GPU the browser shows the curves two frames of about
            250 ms after they arrive, and a selection sent sooner (its restyle and the
            coordinate plot's ``Plotly.react``, 250-400 ms of script) landed inside those
            frames: "Sample" was answered in a median of 880 ms at 0.25 s, 580-600 at 0.6 s
            (session 7, curves drawn on the click; drawn ahead they show one frame after
            they arrive, and 0.6 s was not measured against shorter delays again).
        sample_ahead: the Sample panel draws the next click's samples as soon as the task or
            its fields change (and after each click) and sends them hidden; the click then
            swaps them in (:mod:`~ambit_lab.viz.sample_buffers`): without a GPU the curves
            show a frame sooner, and without the draw's server time. The samples are the
            same (the sampler is seeded).
        closed_loop_processes: closed loops run in worker processes
            (:mod:`~ambit_lab.viz.workbench.loop_process`), off the server's GIL, so one tab's
            run does not slow the other tabs' answers; False: on the tab's job thread.
        loop_nice: the closed-loop workers' niceness above the server's (``os.nice``
            increment; 0: the same priority).
        loop_idle: the closed-loop workers under ``SCHED_IDLE`` (Linux): a waking server
            thread takes a worker's core at once (:mod:`~ambit_lab.viz.workbench.loop_process`
            has the measurements); False: niced only.
        switch_interval_s: the interpreter's thread switch interval while serving [s]
            (``sys.setswitchinterval``; None: leave it). An answer passes through several
            threads (the websocket loop, the callback, the send); while other tabs' scene
            work holds the GIL, each hand-over waits up to one interval (5 ms by default).
            Measured by the load check: 1 ms made "Add keep-out box" under load slower
            (median 38-70 ms against 7-23 ms at 5 ms), so it is left alone by default.
        answers_first: while any tab answers its user (a GUI callback), the background work
            of every tab (scene painters, figures, the tail of a closed loop) waits
            (:mod:`~ambit_lab.viz.workbench.foreground`); False: it competes for the GIL.
        answer_sent_first: after flushing an answer, a callback waits until viser's event
            loop has sent it before it goes on to the scene's updates
            (:meth:`~ambit_lab.viz.workbench.foreground.Foreground.let_send`); False: that
            work competes with the send for the GIL.
        answers_on_loop: the quick answers (a constraint's edit, the tolerance) run on viser's
            event loop when their tab is free, and their scene work on the tab's thread after
            (:mod:`~ambit_lab.viz.workbench.foreground`); False: on viser's thread pool.
        gc_freeze: the objects alive once the data is loaded, and once each tab is made, are
            moved to the collector's permanent generation
            (:func:`~ambit_lab.viz.workbench.heap.freeze_heap`): full collections of them took
            40-230 ms of the GIL at random moments under load. A closed tab's are collected
            by a full collection of the heap (0.2 s of the GIL with the demo data) once no
            tab is open, or once ``gc_closed_tabs_most`` closed tabs wait for it
            (:class:`~ambit_lab.viz.workbench.heap.ClosedTabs`; each holds 20-35 MB).
        gc_closed_tabs_most: see ``gc_freeze``.
    """

    face_ratio: float = LOD_SCENE
    shadows: bool = False
    material: Literal["standard", "toon3", "toon5"] = "toon3"
    scene_delay_s: float = 0.06
    ckpt: Path = DEFAULT_CKPT
    k: int = 16
    cursor_period_s: float = 0.5
    select_after_draw_s: float = 0.6
    sample_ahead: bool = True
    closed_loop_processes: bool = True
    loop_nice: int = WORKER_NICE
    loop_idle: bool = WORKER_IDLE
    switch_interval_s: float | None = None
    answers_first: bool = True
    answer_sent_first: bool = True
    answers_on_loop: bool = True
    gc_freeze: bool = True
    gc_closed_tabs_most: int = CLOSED_TABS_MOST


__all__ = ["DEFAULT_CKPT", "WorkbenchCfg"]
