"""The GUI of a tab's heavy jobs and of its Closed loop panel: a progress bar with a Cancel button
(:class:`JobGui`, under the title, for every heavy job) and the "Closed loop" folder
(:class:`ClosedLoopGui`: "Run closed loop" and a table of ours against B1)."""

from __future__ import annotations

from collections.abc import Callable

import viser

from ambit_lab.viz.workbench.closed_loop import ClosedLoopState, MethodOutcome
from ambit_lab.viz.workbench.jobs import JobState

Api = viser.ViserServer | viser.ClientHandle
SHOWN_TOLERANCES: tuple[str, ...] = ("mild", "strict")


class JobGui:
    """The running heavy job: its line (``closed loop: 42 %``), a progress bar and Cancel.

    Args:
        api: the tab's client handle (or a server, in tests).
        on_cancel: called on a click on Cancel.
    """

    def __init__(self, api: Api, on_cancel: Callable[[], None]) -> None:
        g = api.gui
        self.line_md = g.add_markdown("")
        self.bar = g.add_progress_bar(0.0, visible=False, animated=True)
        self.cancel_btn = g.add_button("Cancel", color="red", visible=False)
        self.cancel_btn.on_click(lambda _: on_cancel())

    def __repr__(self) -> str:
        return f"JobGui({self.line_md.content!r})"

    def show(self, job: JobState) -> None:
        line = job.line()
        if self.line_md.content != line:
            self.line_md.content = line
        self.bar.visible = self.cancel_btn.visible = job.running
        if job.running:
            self.bar.value = 100.0 * job.fraction  # type: ignore[misc]
        self.cancel_btn.disabled = job.cancel_requested


class ClosedLoopGui:
    """The "Closed loop" folder: the button, the run's line and the results table.

    Args:
        api: the tab's client handle (or a server, in tests).
        on_run: called on a click on "Run closed loop".
    """

    def __init__(self, api: Api, on_run: Callable[[], None]) -> None:
        self.api = api
        g = api.gui
        with g.add_folder("Closed loop"):
            self.run_btn = g.add_button("Run closed loop")
            self.status_md = g.add_markdown(
                "ours (runtime, Sample panel's checkpoint, K, seed, the constraints) and B1"
            )
            self.table_md = g.add_markdown("")
        self.run_btn.on_click(lambda _: on_run())

    def __repr__(self) -> str:
        return f"ClosedLoopGui({self.status_md.content!r})"

    def show(self, cl: ClosedLoopState) -> None:
        """The run's line and its table, in one window; the table first, so that a page never
        shows "done" above a table still waiting for a column (should a full window split)."""
        with self.api.atomic():
            for md, text in ((self.table_md, table(cl)), (self.status_md, status_markdown(cl))):
                if md.content != text:
                    md.content = text


def status_markdown(cl: ClosedLoopState) -> str:
    """``closed loop 2: done`` and what it ran (task, K, seed, constraints)."""
    if not cl.runs:
        return "ours (runtime, Sample panel's checkpoint, K, seed, the constraints) and B1"
    legend = "  \nplaying: ours on the robot, B1 as the orange ghost" if cl.done else ""
    return (
        f"**closed loop {cl.runs}: {cl.status}**  \n`{cl.task_id}`, K = {cl.k}, "
        f"seed {cl.seed}, {cl.n_constraints} constraint(s){legend}"
    )


def _cell(o: MethodOutcome | None, what: str) -> str:
    if o is None:
        return "..."
    if what.startswith("success "):
        return "yes" if o.success[what.removeprefix("success ")] else "no"
    if what == "anticipation margin":
        m = o.anticipation_margin_s
        return "-" if m is None else f"{m:+.2f} s"
    if what == "planning latency":
        med, p95 = o.plan_latency_ms_median, o.plan_latency_ms_p95
        return "-" if med is None else f"{med:.0f} ms (p95 {p95:.0f})"
    if what == "run time":
        return f"{o.wall_s:.1f} s"
    value = {"switches": o.switches, "fallbacks": o.fallbacks}[what]
    return "-" if value is None else str(value)


def table(cl: ClosedLoopState) -> str:
    """The results as a markdown table, one column per method ("..." until it has run)."""
    if cl.ours is None and cl.b1 is None and not cl.status.startswith("running"):
        return ""
    rows = [f"success {t}" for t in SHOWN_TOLERANCES]
    rows += ["anticipation margin", "switches", "fallbacks", "planning latency", "run time"]
    lines = ["| | ours | B1 |", "|---|---|---|"]
    lines += [f"| {r} | {_cell(cl.ours, r)} | {_cell(cl.b1, r)} |" for r in rows]
    return "\n".join(lines)


__all__ = ["SHOWN_TOLERANCES", "ClosedLoopGui", "JobGui", "status_markdown", "table"]
