"""The Closed loop panel and heavy jobs, on real tabs (headless viser clients) with real physics:
ours and B1 finish and equal ``ambit rollout --mode ambit`` / ``--mode b1`` for the same task
file and seed; Cancel stops a job at a control step; one tab's closed loop leaves another
tab's edits prompt and its counts its own."""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from ambit_lab.cli.main import app as cli
from ambit_lab.control.record import RolloutRecord
from ambit_lab.tasks import save_task_file
from ambit_lab.viz.workbench import survivors
from ambit_lab.viz.workbench.closed_loop import OURS_SHARE

SHORT_EPISODE = 5  # transport_arc, T = 3.6 s: the shortest demo task
LONG_EPISODE = 0  # traversal, T = 5.8 s: the longest (a run long enough to cancel in)


def _click(button: Any) -> None:
    """A click on a GUI button, as the browser sends it (its callbacks run)."""
    button.value = True


def _wait_running(tab: Any, fraction: float, timeout_s: float = 60.0) -> None:
    """Wait until the tab's heavy job is past ``fraction`` of its work."""
    deadline = time.monotonic() + timeout_s
    while not (tab.state.job.running and tab.state.job.fraction > fraction):
        assert time.monotonic() < deadline, f"the job never got past {fraction}: {tab.state.job}"
        time.sleep(0.005)


def _cli_rollout(tmp: Path, task_file: Path, args: list[str]) -> tuple[dict[str, Any], Any]:
    """``ambit rollout --task-file F ARGS --record R --json``: its summary and record."""
    record = tmp / f"{args[1]}.npz"
    res = CliRunner().invoke(
        cli, ["rollout", "--task-file", str(task_file), *args, "--record", str(record), "--json"]
    )
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout), RolloutRecord.load(record)


@pytest.mark.parametrize("with_box", [False, True], ids=["no-constraints", "keep-out-box"])
def test_closed_loop_equals_ambit_rollout(
    open_tab: Callable[[], Any], tmp_path: Path, with_box: bool
) -> None:
    """ "Run closed loop" runs ours and B1 on the tab's job thread and shows both; saved as a
    task file (and the constraints as a constraint file), the same task run by ``ambit rollout
    --mode ambit`` (same checkpoint, K, seed) and ``--mode b1`` gives the same success per
    tolerance, switches, fallbacks, plans and anticipation margin, and the same executed
    trajectory; the main robot then plays ours with B1's ghost on the same clock."""
    s = open_tab()
    s.load_episode(SHORT_EPISODE)
    assert s.wait_idle()  # B1's ghost is in the scene from the start, hidden
    ghost_nodes = list(s.closed_loop.ghost.nodes)
    assert ghost_nodes and not s.closed_loop.ghost.shown
    s.gui.k_num.value = 8
    s.gui.sample_seed.value = 3
    if with_box:
        _click(s.gui.add_box_btn)
    _click(s.gui.closed_loop.run_btn)  # returns at once: the job runs on the tab's thread
    assert s.state.job.running and s.state.closed_loop.runs == 1
    assert s.gui.job.bar.visible and s.gui.job.cancel_btn.visible  # progress bar, Cancel
    assert s.wait_idle(180.0)
    cl = s.state.closed_loop
    assert cl.status == "done" and s.state.job.outcome == "done", (cl.status, s.state.job)
    assert cl.ours is not None and cl.b1 is not None
    assert (cl.k, cl.seed, cl.n_constraints) == (8, 3, int(with_box))
    table = s.gui.closed_loop.table_md.content
    for tol in ("mild", "strict"):
        row = f"| success {tol} | {'yes' if cl.ours.success[tol] else 'no'} | "
        assert row + f"{'yes' if cl.b1.success[tol] else 'no'} |" in table

    task_file = tmp_path / "task.json"
    save_task_file(s.state.task, task_file)
    shift: list[str] = []
    if with_box:
        s.state.constraints.save(tmp_path / "constraints.json")
        shift = ["--constraints", str(tmp_path / "constraints.json")]
    ours_args = ["--mode", "ambit", "--ckpt", s.state.sample.ckpt, "--k", "8", "--seed", "3"]
    ours, ours_rec = _cli_rollout(tmp_path, task_file, ours_args + shift)
    b1, b1_rec = _cli_rollout(tmp_path, task_file, ["--mode", "b1", *shift])
    for tol in ("strict", "mild", "loose"):
        assert cl.ours.success[tol] == ours[f"success_{tol}"]
        # without constraints, ambit rollout --mode b1 is the plain tracker (no success_ keys)
        assert cl.b1.success[tol] == b1.get(f"success_{tol}", b1["validity"][tol]["valid"])
    assert (cl.ours.plans, cl.ours.switches, cl.ours.fallbacks) == (
        ours["plans"],
        ours["switches"],
        ours["fallbacks"],
    )
    assert cl.ours.plans > 1 and cl.b1.switches is None and cl.b1.fallbacks is None
    assert cl.ours.anticipation_margin_s == pytest.approx(ours["anticipation_margin_s"])
    assert cl.b1.anticipation_margin_s == pytest.approx(b1["anticipation_margin_s"])
    np.testing.assert_array_equal(cl.ours.execution.q, ours_rec.q)
    np.testing.assert_array_equal(cl.b1.execution.q, b1_rec.q)

    # playback: ours on the main robot, B1's ghost at the same time, B1's hand errors plotted
    assert s.state.execution is cl.ours.execution and s.closed_loop.playing
    s.seek(1.5)
    assert s.wait_idle()
    assert s.closed_loop.ghost.shown  # posed, its geometry not sent again
    assert all(a is b for a, b in zip(s.closed_loop.ghost.nodes, ghost_nodes, strict=True))
    names = [tr.get("name") for tr in s.gui.exec_plot.figure["data"]]
    assert "B1 left [cm]" in names and "left hand [cm]" in names
    s.select(0)  # a dataset candidate: the closed loop's ghost goes
    assert s.wait_idle()
    assert not s.closed_loop.playing and not s.closed_loop.ghost.shown


def test_cancel_stops_a_closed_loop(open_tab: Callable[[], Any]) -> None:
    """Cancel during ours stops the job at a control step: it ends early (no results, state
    says cancelled, the tab keeps its execution), well before the run would have finished;
    the next run then completes."""
    s = open_tab()
    s.load_episode(LONG_EPISODE)
    assert s.wait_idle(60.0)
    shown = s.state.execution
    _click(s.gui.closed_loop.run_btn)
    _wait_running(s, 0.1)
    _click(s.gui.job.cancel_btn)
    t0 = time.perf_counter()
    assert s.wait_idle(60.0)
    stop_s = time.perf_counter() - t0
    job, cl = s.state.job, s.state.closed_loop
    assert job.outcome == "cancelled" and cl.status == "cancelled" and not job.running
    assert 0.1 < job.ended_at_fraction < OURS_SHARE  # stopped inside ours
    assert cl.ours is None and cl.b1 is None and s.state.execution is shown
    assert "closed loop: cancelled" in s.gui.job.line_md.content
    assert not s.gui.job.bar.visible and not s.gui.job.cancel_btn.visible
    t1 = time.perf_counter()
    _click(s.gui.closed_loop.run_btn)
    assert s.wait_idle(180.0)
    full_s = time.perf_counter() - t1
    assert s.state.closed_loop.status == "done" and s.state.closed_loop.runs == 2
    print(f"cancel took {stop_s:.2f} s; a whole closed loop {full_s:.2f} s")
    assert stop_s < 0.5 * full_s


@pytest.mark.parametrize("which", ["generate", "run B1"])
def test_cancel_stops_generation_and_run_anew(open_tab: Callable[[], Any], which: str) -> None:
    """Cancel pressed right after "Generate new task" (live oracle) or "Run B1 (reactive)"
    stops the job at its first control step: state says cancelled, the episode and execution
    shown stay as they were, and the panel's note says so."""
    s = open_tab()
    s.load_episode(SHORT_EPISODE)
    assert s.wait_idle(60.0)
    episode, execution = s.state.episode, s.state.execution
    button = s.gui.generate_btn if which == "generate" else s.gui.b1_btn
    _click(button)
    _click(s.gui.job.cancel_btn)  # before the job's first control step
    assert s.wait_idle(120.0)
    assert s.state.job.outcome == "cancelled" and s.state.job.ended_at_fraction <= 0.1
    assert s.state.episode is episode and s.state.execution is execution
    note = s.state.notes["task" if which == "generate" else "execution"]
    assert "cancelled" in note


def test_other_tab_edits_promptly_during_a_closed_loop(open_tab: Callable[[], Any]) -> None:
    """While tab 1 runs a closed loop, tab 2's "Add keep-out box" and "Clear constraints" are
    answered (state and "survive: N" line) in under 0.25 s each, and each count is the
    library's for tab 2's own constraints; tab 1's constraints and counts do not move."""
    a, b = open_tab(), open_tab()
    a.load_episode(LONG_EPISODE)
    b.load_episode(18)
    assert a.wait_idle(60.0) and b.wait_idle(60.0)
    a.gui.k_num.value = 32  # a longer run
    counts_a = a.state.counts
    _click(a.gui.closed_loop.run_btn)
    _wait_running(a, 0.02)
    times: list[float] = []
    overlapped = 0
    while len(times) < 6:
        t0 = time.perf_counter()
        _click(b.gui.add_box_btn if len(times) % 2 == 0 else b.gui.clear_btn)
        times.append(time.perf_counter() - t0)
        overlapped += a.state.job.running
        n = survivors(b.fan, b.state.tolerance, b.state.constraints)
        assert b.state.counts.surviving == n and f"survive: {n}" in b.gui.counts_md.content
        assert len(b.state.constraints) == (len(times) % 2)
    assert a.wait_idle(180.0) and a.state.closed_loop.status == "done"
    print(f"tab 2 edits during tab 1's closed loop: {[round(1e3 * t) for t in times]} ms")
    assert overlapped >= 3  # most edits happened while the closed loop ran
    assert max(times) < 0.25
    assert len(a.state.constraints) == 0 and a.state.counts == counts_a
    assert a.state.closed_loop.n_constraints == 0  # the run used tab 1's own (none)
    assert b.state.closed_loop.runs == 0 and not b.state.job.started
