"""The workbench app driven through real tabs (headless viser clients on 127.0.0.1) with the
shipped demo data: refiltering, per-tab state, the state file, responsiveness."""

from __future__ import annotations

import gc
import math
import re
import time
import weakref
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ambit_lab.planner import (
    ConstraintSet,
    ForbiddenLean,
    PelvisKeepOutBox,
    TorsoObstacle,
    WaistRange,
)
from ambit_lab.planner.fan import default_keep_out_box, tolerance_index
from ambit_lab.viz.headless_client import HeadlessClient
from ambit_lab.viz.workbench.heap import GC_AFTER_CLOSE_S
from ambit_lab.viz.workbench_state import StateError, WorkbenchState


def _survive(session: Any) -> int:
    """The surviving count from the tab's state (the data the GUI shows); the panel's line
    says the same number."""
    counts = session.state.counts
    assert counts is not None
    assert f"survive: {counts.surviving}" in session.gui.counts_md.content
    return int(counts.surviving)


def _library_survivors(session: Any, cs: ConstraintSet) -> int:
    """What the library says: valid at the tab's tolerance and passing ConstraintSet.filter."""
    fan = session.fan
    valid = fan.valid[:, tolerance_index(session.state.tolerance)]
    return int((valid & cs.filter(fan.strategies)).sum())


def test_state_round_trip(tmp_path: Path) -> None:
    """A state with every constraint kind, a selection and ghosts survives save and load
    unchanged; a bad field is refused with its name."""
    cs = ConstraintSet(
        (
            PelvisKeepOutBox(center_m=(0.3, 0.0, 0.7), size_m=(0.2, 0.6, 0.6), yaw_deg=15.0),
            TorsoObstacle(z_max_m=0.68),
            WaistRange(lo_rad=(-0.1, -0.2), hi_rad=(0.1, 0.2)),
            ForbiddenLean(max_deg=4.0, direction_xy=(0.0, 1.0)),
        )
    )
    st = WorkbenchState(
        episode=7, tolerance="strict", selected=3, ghosts=[1, 4], ghost_t_s=1.5, constraints=cs
    )
    back = WorkbenchState.load(st.save(tmp_path / "state.json"))
    assert back.to_dict() == st.to_dict()
    assert back.constraints.to_dict() == cs.to_dict()
    bad = st.to_dict() | {"tolerance": "tight"}
    with pytest.raises(StateError, match="tolerance"):
        WorkbenchState.from_dict(bad)


def test_refilter_count_equals_library(open_tab: Callable[[], Any]) -> None:
    """Adding each constraint kind through the GUI shows the surviving count that
    ConstraintSet.filter computes on the episode's strategies; clearing restores the valid
    count."""
    s = open_tab()
    s.load_episode(18)
    n_valid = int(s.fan.valid[:, tolerance_index("mild")].sum())
    assert _survive(s) == n_valid
    assert s.state.counts.valid == n_valid and s.state.counts.total == len(s.fan)
    assert f"{n_valid} valid / {len(s.fan)}" in s.gui.counts_md.content
    s.gui.add_box_btn.value = True  # a click
    box = default_keep_out_box(s.fan, "mild")
    expected = _library_survivors(s, ConstraintSet((box,)))
    assert 0 < expected < n_valid  # the default box cuts across the fan
    assert _survive(s) == expected
    for button in (s.gui.add_torso_btn, s.gui.add_waist_btn, s.gui.add_lean_btn):
        button.value = True
        assert _survive(s) == _library_survivors(s, s.state.constraints)
    assert len(s.state.constraints) == 4
    s.gui.clear_btn.value = True
    assert _survive(s) == n_valid


def test_two_tabs_keep_separate_state(open_tab: Callable[[], Any]) -> None:
    """Two tabs on one server: an episode, a selection and a box in one tab change nothing in
    the other."""
    a, b = open_tab(), open_tab()
    assert a is not b and a.state is not b.state
    a.load_episode(5)
    a.select(4)
    a.gui.add_box_btn.value = True
    assert b.state.episode_index == 0
    assert len(b.state.constraints) == 0 and "no constraints" in b.gui.counts_md.content
    b.load_episode(11)
    b.select(2)
    assert (a.state.episode_index, a.state.selected, len(a.state.constraints)) == (5, 4, 1)
    assert (b.state.episode_index, b.state.selected) == (11, 2)
    assert a.state.counts is not b.state.counts and a.state.counts != b.state.counts


def test_tabs_are_frozen_out_of_full_collections_and_collected_when_no_tab_waits(
    workbench: Any,
) -> None:
    """The served workbench's objects sit in the collector's permanent generation (full
    collections under load took 40-230 ms of the GIL); a tab that closes while another is open
    waits (its collection would hold the open tab's answers 0.2 s), and is collected when the
    last one closes."""
    before = set(workbench.sessions)
    client = HeadlessClient(workbench.server.get_port())
    tab = workbench.new_session(before)
    before = set(workbench.sessions)
    other = HeadlessClient(workbench.server.get_port())
    workbench.new_session(before)
    assert tab.wait_idle()
    assert gc.get_freeze_count() > 0
    gone = weakref.ref(tab)
    del tab
    waiting, collections = workbench.closed.waiting, workbench.closed.collections
    client.close()
    time.sleep(GC_AFTER_CLOSE_S + 1.0)
    assert gone() is not None and workbench.closed.waiting == waiting + 1
    assert workbench.closed.collections == collections  # no full collection meanwhile
    other.close()
    deadline = time.monotonic() + 30.0
    while (gone() is not None or not gc.get_freeze_count()) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert gone() is None, "a closed tab stayed in memory"
    assert workbench.closed.waiting == 0 and workbench.closed.collections > collections
    assert gc.get_freeze_count() > 0  # frozen again after the collection


def test_clicking_a_curve_selects_its_candidate(open_tab: Callable[[], Any]) -> None:
    """A click on candidate 7's tube (its scene callback) selects candidate 7: the state, the
    candidate dropdown and the execution shown."""
    s = open_tab()
    s.load_episode(18)
    assert s.wait_idle()
    tube = s.scene.fan_view.tubes[7]
    for entry in tube._impl.click_cb:  # what viser runs on a click on that node
        entry.callback(None)
    assert s.state.selected == 7
    assert s.gui.candidate_dd.value == s.fan.label(7)
    assert s.state.execution is not None and s.state.execution.label.startswith("candidate 07")


def test_save_and_load_restore_the_tab(open_tab: Callable[[], Any], tmp_path: Path) -> None:
    """Saving a tab's state and loading it in a fresh tab restores episode, tolerance,
    constraints, selection and the surviving count."""
    a = open_tab()
    a.load_episode(16)
    a.gui.tol_dd.value = "loose"
    a.gui.add_box_btn.value = True
    a.select(6)
    a.gui.state_txt.value = str(tmp_path / "state.json")
    a.gui.save_btn.value = True
    b = open_tab()
    b.load_state(tmp_path / "state.json")
    assert b.state.to_dict() | {"playback_t_s": 0} == a.state.to_dict() | {"playback_t_s": 0}
    assert _survive(b) == _survive(a)


def test_play_advances_time(open_tab: Callable[[], Any]) -> None:
    """Play advances the playback time and moves the robot; Pause stops it."""
    s = open_tab()
    s.load_episode(7)
    s.gui.time_slider.value = 0.0
    assert s.wait_idle()
    pelvis0 = np.array(s.scene.robot.body_nodes[0].position)
    s.gui.play_btn.value = True
    time.sleep(0.6)
    s.gui.pause_btn.value = True
    t = s.state.playback_t_s
    assert t > 0.2 and s.gui.time_slider.value == pytest.approx(t)
    assert re.search(r"t = (\d+\.\d+) s", s.gui.time_txt.value) is not None
    time.sleep(0.2)
    assert s.state.playback_t_s == t
    assert s.wait_idle()
    assert not np.allclose(np.array(s.scene.robot.body_nodes[0].position), pelvis0, atol=1e-6)


def test_refilter_and_redraw_under_100_ms(open_tab: Callable[[], Any]) -> None:
    """Moving the keep-out box back and forth across a 41-candidate fan (each edit strikes out
    or restores many curves) refilters, answers in the GUI and has sent the redrawn fan (the
    painter's batch, which waits 60 ms for the GUI's answer to go first) in a median of under
    40 ms past that wait."""
    s = open_tab()
    s.load_episode(0)
    assert len(s.fan) == 41
    label = s.add_constraint(default_keep_out_box(s.fan, "mild"))
    assert s.wait_idle()  # the fields follow the answer, with the scene
    editor = s.gui.editor(label)
    x0 = editor.center.value[0]
    times, answer_times, counts = [], [], set()
    for i in range(20):
        c = list(editor.center.value)
        c[0] = x0 + (0.03 if i % 2 == 0 else 0.0)
        t0 = time.perf_counter()
        editor.center.value = tuple(c)  # fires the refilter + redraw, as a drag does
        answer_times.append(time.perf_counter() - t0)
        assert s.scene.painter.wait_idle()
        times.append(time.perf_counter() - t0)
        counts.add(_survive(s))
    median_ms = 1e3 * float(np.median(times))
    answer_ms = 1e3 * float(np.median(answer_times))
    print(
        f"refilter + redraw, 41 candidates: median {median_ms:.2f} ms (GUI answer "
        f"{answer_ms:.2f} ms) over 20 edits"
    )
    assert len(counts) == 2  # the edits did change the fan
    # the painter's own work, past its fixed wait for the GUI's answer (60 ms): 10-11 ms here
    # alone since the restyle sends one message per curve (35-55 ms before; the redraw took
    # 200 ms and more before the painter)
    assert median_ms - 1e3 * s.cfg.scene_delay_s < 40.0
    assert math.isfinite(s.state.last_refilter_s)


def test_sample_draws_k_strategies_and_runs_the_selector(open_tab: Callable[[], Any]) -> None:
    """A click on "Sample" with K = 16 draws the 16 strategies the library draws for that seed
    (state, scene and panel agree), runs the selector's stages on them and highlights the
    chosen one; the heavy work runs on the tab's job thread."""
    s = open_tab()
    s.load_episode(18)
    s.gui.k_num.value = 16
    s.gui.sample_seed.value = 5
    assert s.wait_idle(60.0)  # the draw for seed 5 is made ahead and sent hidden
    buf = s.scene.samples
    assert not buf.shown and len(buf.views[buf.back].tubes) == 16
    assert not buf.roots[buf.back].visible
    s.gui.sample_btn.value = True  # a click: returns before the draw is done
    assert s.wait_idle(60.0)
    sp = s.state.sample
    assert sp.n_drawn == 16 and sp.drawn and sp.error == ""
    lib = s.sampling.selector(sp.ckpt, 16).candidates(s.state.task, 0.0, s.data.q_home, None, 5)
    np.testing.assert_allclose(sp.result.candidates.z_dev, lib.z_dev)
    assert len(s.scene.sample_view.tubes) == 16
    assert buf.shows == {"prepared": 1, "drawn": 0}  # shown by a swap, nothing drawn on the click
    assert buf.roots[buf.front].visible and not buf.roots[buf.back].visible
    assert len(buf.views[buf.back].tubes) == 16  # and the next click's draw is ready, hidden
    assert "drawn: 16 samples (run 1)" in s.gui.sample_md.content.replace("**", "")
    assert sp.result.sample_ms < 500.0  # a draw's own time, not the model's loading (1.7 s)
    sel = sp.result.selection
    assert sel is not None and sel.counts["candidates"] == 16
    if sel.index is not None:
        assert f"chosen: #{sel.index}" in s.gui.stages_md.content


def test_keep_out_box_refilters_the_samples_to_the_library_count(
    open_tab: Callable[[], Any],
) -> None:
    """With 16 samples drawn, adding the default keep-out box leaves exactly the samples that
    ConstraintSet.filter keeps (at once, as data), and the re-run selection agrees;
    clearing restores all 16."""
    s = open_tab()
    s.load_episode(18)
    s.sample()
    assert s.wait_idle(60.0)
    strategies = s.state.sample.result.candidates.strategies
    s.gui.add_box_btn.value = True
    expected = int(s.state.constraints.filter(strategies).sum())
    assert 0 < expected < 16
    assert s.state.sample.n_feasible == expected  # before any background work
    assert s.wait_idle(60.0)
    assert s.state.sample.result.selection.counts["survivors"] == expected
    assert f"{expected} pass the filters" in s.gui.sample_md.content.replace("**", "")
    # the next click's draw, hidden, is restyled under the box too (struck out: faint)
    buf, ahead = s.scene.samples, s.sampling.ahead
    assert ahead is not None and buf.holds(ahead.p_world_pelvis)
    keep = s.state.constraints.filter(ahead.candidates.strategies)
    shown = np.array([t.opacity for t in buf.views[buf.back].tubes])
    np.testing.assert_allclose(shown, np.where(keep, 0.9, 0.3))
    s.gui.clear_btn.value = True
    assert s.state.sample.n_feasible == 16


def test_magnification_scales_the_drawn_curves_not_the_data(open_tab: Callable[[], Any]) -> None:
    """The magnification slider redraws the fan's curves and the keep-out box about the home
    pelvis at that scale, with a scale bar of 1 cm times the scale; the counts (data) do not
    change, and a box dragged in the magnified view moves by the unmagnified amount."""
    s = open_tab()
    s.load_episode(18)
    label = s.add_constraint(s.default_box())
    assert s.wait_idle()
    counts = s.state.counts
    r = s.scene.fan_view.radius_m

    def extent(k: int) -> np.ndarray:
        v = np.asarray(s.scene.fan_view.tubes[k].vertices)
        return v.max(axis=0) - v.min(axis=0)

    k = int(np.argmax([np.ptp(p, axis=0).sum() for p in s.fan.p_world_pelvis]))
    e1 = extent(k)
    s.gui.magnify_sl.value = 5.0
    assert s.wait_idle()
    assert s.state.magnification == 5.0 and s.state.counts == counts
    # the tube's axis scales 5 times (its radius does not; a 5-sided ring is 1.8-2 r wide)
    np.testing.assert_allclose(extent(k) - 2 * r, 5.0 * (e1 - 2 * r), rtol=0.05, atol=2e-3)
    assert s.scene.scale_bar_length_m == pytest.approx(0.05)
    box = s.state.constraints.constraints[0]
    gizmo = s.scene.box_gizmo(label)
    assert gizmo is not None
    np.testing.assert_allclose(gizmo.position, s.scene.magnify(np.asarray(box.center_m)))
    # a drag of 5 cm on screen moves the box 1 cm
    s.move_box(label, tuple(s.scene.unmagnify(gizmo.position + np.array([0.05, 0.0, 0.0]))))
    moved = s.state.constraints.constraints[0]
    assert moved.center_m[0] == pytest.approx(box.center_m[0] + 0.01)


def test_a_jobs_execution_is_shown_unless_the_tab_moved_on(open_tab: Callable[[], Any]) -> None:
    """``Tab.play_from_job`` (a job's execution, its figure built off the tab's lock): shown,
    with its note and the clock at 0, while it is still the tab's execution; dropped when the
    user has selected another candidate meanwhile."""
    s = open_tab()
    s.load_episode(18)
    assert s.wait_idle()
    s.select(3)
    ex3 = s.state.execution
    s.seek(1.0)
    figures = s.gui.exec_plot.stats.figures
    s.play_from_job(ex3)
    assert s.state.playback_t_s == 0.0
    assert s.gui.exec_plot.stats.figures == figures + 1
    s.select(5)
    s.seek(1.0)
    figures = s.gui.exec_plot.stats.figures
    s.play_from_job(ex3)  # superseded: candidate 5 is shown now
    assert s.state.playback_t_s == 1.0
    assert s.gui.exec_plot.stats.figures == figures
    assert s.state.notes["execution"].startswith("candidate 05")
