"""The Closed loop panel: ours (the receding-horizon runtime, paper Sec. IV-D) and B1 (the
reactive whole-body QP) executed in full dynamics on the tab's task, side by side.

The runs are :func:`~ambit_lab.planner.methods.run_method` with the configuration that ``ambit
rollout --mode ambit`` / ``--mode b1`` builds (:func:`method_cfg`): ours draws from the Sample
panel's checkpoint, K and seed and filters by the tab's constraints; B1 gets those constraints
as QP bounds. Their figures (success per tolerance, anticipation margin, switches, fallbacks,
planning latency) are data in :class:`ClosedLoopState`. Playback puts both on the tab's clock:
the main robot plays ours, an orange ghost plays B1, and the execution plot adds B1's hand
errors beside ours.

:class:`ClosedLoopPanel` is the tab's side: it runs the pair as one heavy job
(:mod:`~ambit_lab.viz.workbench.jobs`, cancellable at any control step) and poses the ghost.
"""

from __future__ import annotations

import time
from contextlib import nullcontext
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import mujoco
import numpy as np

from ambit_lab.control.simulation import StepHook
from ambit_lab.control.tolerance import TOLERANCE_NAMES
from ambit_lab.model import Robot
from ambit_lab.planner import ConstraintSet
from ambit_lab.planner.latency import LatencyCfg
from ambit_lab.planner.methods import MethodCfg
from ambit_lab.tasks import Task
from ambit_lab.viz.playback import Execution, line_trace
from ambit_lab.viz.task_draw import GhostRobots
from ambit_lab.viz.workbench.jobs import JobCancelledError
from ambit_lab.viz.workbench.loop_process import InThread, Runner

if TYPE_CHECKING:
    from ambit_lab.viz.workbench.tab import Tab

ClosedLoopMethod = Literal["ambit", "b1"]
LABELS: dict[str, str] = {"ambit": "ours", "b1": "B1"}
B1_RGB = (240, 100, 0)  # the B1 ghost, orange beside the blue dataset ghosts
#: Shares of the job's progress bar: ours replans (K samples verified every 0.5 s), B1 does not.
OURS_SHARE = 0.8


def method_cfg(
    method: ClosedLoopMethod,
    *,
    ckpt: str | Path,
    k: int,
    seed: int,
    constraints: ConstraintSet,
) -> MethodCfg:
    """The method as ``ambit rollout --mode <method> [--ckpt C --k K] --seed S --constraints``
    configures it (the CLI's defaults for the rest: replan every 0.5 s, zero latency, soft
    execution, fallback to home); B1 takes no checkpoint."""
    return MethodCfg(
        method=method,
        ckpt=Path(ckpt) if method == "ambit" else None,
        k=k,
        replan_s=0.5,
        latency=LatencyCfg.parse("zero"),
        execution="soft",
        fallback=True,
        constraints=constraints,
        seed=seed,
    )


@dataclass(frozen=True, kw_only=True, eq=False)
class MethodOutcome:
    """One method's closed-loop run: the figures the panel shows and the execution it plays.

    Attributes:
        method: ``ambit`` or ``b1``; label: ``ours`` or ``B1``.
        success: per tolerance (strict, mild, loose): valid and the constraints satisfied.
        anticipation_margin_s: t_sat - t_rec [s] (None: no recruitment).
        plans, switches, fallbacks: the runtime's counts (None for B1, which does not plan).
        plan_latency_ms_median, plan_latency_ms_p95: wall time of a replan [ms] (None: B1).
        wall_s: the run's wall time [s].
        summary: :func:`~ambit_lab.planner.methods.run_method`'s JSON-ready summary.
        execution: the executed trajectory (with its record).
    """

    method: str
    label: str
    success: dict[str, bool]
    anticipation_margin_s: float | None
    plans: int | None
    switches: int | None
    fallbacks: int | None
    plan_latency_ms_median: float | None
    plan_latency_ms_p95: float | None
    wall_s: float
    summary: dict[str, Any]
    execution: Execution


def run_outcome(
    robot: Robot,
    task: Task,
    cfg: MethodCfg,
    t_sat_s: float,
    on_step: StepHook | None = None,
    runner: Runner | None = None,
) -> MethodOutcome:
    """Run one method on ``task`` (full dynamics; through ``runner``, e.g. a worker process,
    default: on the calling thread) and collect its figures."""
    t0 = time.perf_counter()
    rec, s = (runner or InThread(robot)).run(task, cfg, t_sat_s, on_step)
    label = LABELS.get(cfg.method, cfg.method)
    return MethodOutcome(
        method=cfg.method,
        label=label,
        success={tol: bool(s[f"success_{tol}"]) for tol in TOLERANCE_NAMES},
        anticipation_margin_s=s.get("anticipation_margin_s"),
        plans=s.get("plans"),
        switches=s.get("switches"),
        fallbacks=s.get("fallbacks"),
        plan_latency_ms_median=s.get("plan_latency_ms_median"),
        plan_latency_ms_p95=s.get("plan_latency_ms_p95"),
        wall_s=time.perf_counter() - t0,
        summary=s,
        execution=Execution.from_record(rec, robot, f"{label} (closed loop)"),
    )


@dataclass(kw_only=True)
class ClosedLoopState:
    """The Closed loop panel.

    Attributes:
        runs: closed loops started in this tab.
        status: ``""`` (none yet), ``running ours``, ``running B1``, ``done``, ``cancelled``
            or ``failed: <reason>``.
        task_id, ckpt, k, seed, n_constraints: what the latest run was asked for.
        ours, b1: their outcomes (None until each has finished).
    """

    runs: int = 0
    status: str = ""
    task_id: str = ""
    ckpt: str = ""
    k: int = 0
    seed: int = 0
    n_constraints: int = 0
    ours: MethodOutcome | None = None
    b1: MethodOutcome | None = None

    @property
    def done(self) -> bool:
        """Both methods finished (the latest run)."""
        return self.status == "done"

    def outcomes(self) -> list[MethodOutcome]:
        return [o for o in (self.ours, self.b1) if o is not None]


def b1_overlay(fig: dict[str, Any], b1: Execution) -> dict[str, Any]:
    """An execution figure (plotly JSON) with B1's hand errors (dotted, [cm]) added to its
    hand-error plot (the first subplot, axes x and y)."""
    assert b1.record is not None
    t = np.asarray(b1.record.t_s, dtype=float).tolist()
    err = b1.record.err_pos_m  # (N, 2) [m]
    traces = [
        line_trace(t, 100 * err[:, h], f"B1 {name} [cm]", 0, color=color, dash="dot")
        for h, (name, color) in enumerate((("left", "#7fb2d9"), ("right", "#eb8f8f")))
    ]
    return {**fig, "data": [*fig["data"], *traces]}


class ClosedLoopPanel:
    """The tab's closed-loop runs and the B1 ghost (``tab``: the tab whose state, lock, job
    runner and painter it uses)."""

    def __init__(self, tab: Tab) -> None:
        self.tab = tab
        model = tab.data.robot.mj_model
        self.ghost = GhostRobots(tab.api, model, prefix="/closed_loop_b1", opacity=0.6)
        self._mj = mujoco.MjData(model)  # the painter's kinematics scratch for the ghost
        self._ghost_shown = False
        tab.scene.painter.submit("closed_loop_b1", self._send_ghost)

    def _send_ghost(self) -> None:
        """Send the ghost's geometry hidden, with the tab's first scene (on the painter): its
        first showing, at the end of the tab's first closed loop, then sends poses only (the
        geometry then held the painter 48 ms and the event loop 11 ms under load, and delayed
        another tab's answer 4x)."""
        mujoco.mj_kinematics(self.tab.data.robot.mj_model, self._mj)
        self.ghost.set_poses([self._mj], np.array([B1_RGB], dtype=np.uint8))
        self.ghost.hide()

    def __repr__(self) -> str:
        return f"ClosedLoopPanel(status={self.tab.state.closed_loop.status!r})"

    @property
    def state(self) -> ClosedLoopState:
        return self.tab.state.closed_loop

    def start(self) -> bool:
        """ "Run closed loop": ours and B1 on the current task as one heavy job; False when
        there is no task or another heavy job runs."""
        tab = self.tab
        with tab.lock:
            st = tab.state
            task, sp, cs = st.task, st.sample, st.constraints
            if task is None:
                return False
            args = (task, sp.ckpt, sp.k, sp.seed, cs)
            if not tab.start_job("closed loop", lambda: self._run(*args)):
                return False
            cl = st.closed_loop
            cl.runs += 1
            cl.status, cl.ours, cl.b1 = "queued", None, None
            cl.task_id, cl.ckpt, cl.k, cl.seed = task.task_id, sp.ckpt, sp.k, sp.seed
            cl.n_constraints = len(cs)
            tab.gui.closed_loop.show(cl)
        return True

    def _run(self, task: Task, ckpt: str, k: int, seed: int, cs: ConstraintSet) -> None:
        """The job: t_sat once, ours, then B1 (each cancellable at every control step), in a
        worker process of the server's when it has them (``Tab.loops``)."""
        loops = self.tab.loops
        local = nullcontext(InThread(self.tab.data.robot))
        with loops.worker() if loops is not None else local as runner:
            self._run_in(runner, task, ckpt, k, seed, cs)

    def _run_in(
        self, w: Runner, task: Task, ckpt: str, k: int, seed: int, cs: ConstraintSet
    ) -> None:
        tab, cl, heavy = self.tab, self.state, self.tab.heavy
        robot = tab.data.robot

        def status(s: str) -> None:
            with tab.lock:
                cl.status = s
                tab.gui.closed_loop.show(cl)

        try:
            status("running ours")
            t_sat = w.t_sat_s(task)
            heavy.check()
            cfg = method_cfg("ambit", ckpt=ckpt, k=k, seed=seed, constraints=cs)
            ours = run_outcome(robot, task, cfg, t_sat, heavy.stage(0.0, OURS_SHARE), w)
            with tab.lock:
                if not self._still_shown(task):
                    return
                cl.ours = ours
            status("running B1")
            cfg = method_cfg("b1", ckpt=ckpt, k=k, seed=seed, constraints=cs)
            b1 = run_outcome(robot, task, cfg, t_sat, heavy.stage(OURS_SHARE, 1.0), w)
        except JobCancelledError:
            status("cancelled")
            raise
        except Exception as err:
            status(f"failed: {err}")
            raise
        with tab.lock:
            if not self._still_shown(task):
                return
            cl.b1, cl.status = b1, "done"
            tab.gui.closed_loop.show(cl)
            tab.state.execution = ours.execution  # the main robot plays ours
        tab.play_from_job(ours.execution)  # its figure built off the lock, answers first

    def _still_shown(self, task: Task) -> bool:
        """The tab still shows ``task`` (else the run's results are dropped: "task changed")."""
        if self.tab.state.task is task:
            return True
        self.state.status = "task changed"
        self.tab.gui.closed_loop.show(self.state)
        return False

    def reset(self) -> None:
        """A new task: the previous results no longer apply (the ghost goes)."""
        cl = self.state
        cl.status, cl.ours, cl.b1 = "", None, None
        self.tab.gui.closed_loop.show(cl)
        self.pose(0.0)

    @property
    def playing(self) -> bool:
        """The execution shown is this panel's ours, with B1 beside it."""
        cl, ex = self.state, self.tab.state.execution
        return cl.ours is not None and cl.b1 is not None and ex is cl.ours.execution

    def pose(self, t_s: float) -> None:
        """Pose the B1 ghost at playback time ``t_s`` [s] (hidden when not :attr:`playing`)."""
        cl = self.state
        if not self.playing:
            if self._ghost_shown:
                self._ghost_shown = False
                self.tab.scene.painter.submit("closed_loop_b1", self.ghost.hide)
            return
        assert cl.b1 is not None
        qpos = self.tab.data.robot.qpos_from_q(cl.b1.execution.q_at(t_s))
        model, d = self.tab.data.robot.mj_model, self._mj
        rgb = np.array([B1_RGB], dtype=np.uint8)

        def paint() -> None:
            d.qpos[:] = qpos
            mujoco.mj_kinematics(model, d)
            self.ghost.set_poses([d], rgb)

        self._ghost_shown = True
        self.tab.scene.painter.submit("closed_loop_b1", paint)

    def beside(self) -> Execution | None:
        """B1's execution, shown beside ours while :attr:`playing` (else None)."""
        b1 = self.state.b1
        return b1.execution if self.playing and b1 is not None else None


__all__ = [
    "B1_RGB",
    "LABELS",
    "ClosedLoopMethod",
    "ClosedLoopPanel",
    "ClosedLoopState",
    "MethodOutcome",
    "b1_overlay",
    "method_cfg",
    "run_outcome",
]
