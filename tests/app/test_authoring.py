"""Authoring a task in the workbench (real tabs, headless viser clients, the shipped demo data):
a gizmo released on a waypoint edits the task, the frozen-body t_sat follows, "Save task"
writes a file `ambit rollout` runs, "Open task for editing" reloads it; an invalid edit is
refused with the task library's message; a rigid task's waypoint edit moves both hands."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import viser
from typer.testing import CliRunner

from ambit_lab.cli.main import app as ambit
from ambit_lab.control.track import frozen_body_t_sat_s
from ambit_lab.model import Robot
from ambit_lab.tasks import (
    TaskSuiteCfg,
    TaskValidationError,
    sample_task,
    task_from_dict,
    task_to_dict,
)
from ambit_lab.viz.workbench.authoring import (
    moved_waypoint,
    retimed_waypoint,
    validated,
    waypoint_keys,
    waypoint_targets_world,
)


def release_gizmo(gizmo: viser.TransformControlsHandle, position: np.ndarray) -> None:
    """What viser does when a user drags a gizmo to ``position`` and lets go: the handle's
    pose is the client's, then its callbacks run with the ``end`` phase."""
    gizmo.position = np.asarray(position, dtype=float)
    event = viser.TransformControlsEvent(client=None, client_id=None, target=gizmo, phase="end")
    for callback in gizmo._impl_aux.update_cb:
        callback(event)


def test_dragged_waypoint_edits_saves_and_reloads(
    open_tab: Callable[[], Any], r1: Robot, tmp_path: Path
) -> None:
    """Releasing the left hand's waypoint gizmo 5 cm forward and 3 cm up moves that waypoint by
    exactly that (the drawn target follows), the tab shows the edited task without an oracle
    fan, its t_sat equals frozen_body_t_sat_s of the edited task, the samples are drawn anew
    and selected for it; the duration slider shortens it; "Save task" writes a file that
    `ambit rollout --task-file F --json` runs (reporting the same t_sat), and "Open task for
    editing" in a fresh tab loads the same task."""
    s = open_tab()
    s.load_episode(8)  # lateral_asym, 3.70 s, one waypoint per hand at 1.95 s
    original = s.state.task
    s.sample()
    assert s.wait_idle(60.0)
    s.author.edit_cb.value = True  # tick "Edit waypoints"
    assert s.wait_idle()
    au = s.state.authoring
    assert au.editing and not au.active and au.task == task_to_dict(original)
    key = ("left", 1)
    gizmo = s.author.gizmos.handles[key]
    p0 = np.array(gizmo.position)
    delta = np.array([0.05, 0.0, 0.03])
    release_gizmo(gizmo, p0 + delta)
    task = s.state.task
    assert task is not original and au.active and au.dirty and au.error == ""
    np.testing.assert_allclose(task.left.p_rel_m[1], original.left.p_rel_m[1] + delta)
    np.testing.assert_array_equal(task.right.p_rel_m, original.right.p_rel_m)
    np.testing.assert_allclose(
        waypoint_targets_world(task, s.author.T_world_hand0, [key])[key], p0 + delta, atol=1e-9
    )
    assert s.state.fan is None and s.state.counts is None
    assert "no oracle fan" in s.gui.counts_md.content
    s.author.duration_sl.value = 3.0  # the waypoint arrives at 1.95 s: valid
    task = s.state.task
    assert task.duration_s == 3.0 and au.revision == 2
    assert s.wait_idle()
    t_sat, _ = frozen_body_t_sat_s(r1, task)
    assert au.t_sat_s == t_sat and not au.busy
    sp = s.state.sample
    assert sp.runs >= 2 and sp.result.task_id == task.task_id and sp.drawn  # drawn anew
    assert sp.result.selection is not None and sp.n_feasible == sp.n_drawn == 16
    assert f"t_sat: {t_sat:.2f} s" in s.author.status_md.content
    assert f"t_sat = {t_sat:.2f} s" in s.gui.task_md.content

    path = tmp_path / "authored.json"
    s.author.path_txt.value = str(path)
    s.author.save_btn.value = True
    assert not au.dirty and f"saved `{path}`" in s.author.status_md.content
    run = CliRunner().invoke(ambit, ["rollout", "--task-file", str(path), "--json"])
    assert run.exit_code == 0, run.output
    summary = json.loads(run.stdout)
    assert summary["t_sat_s"] == pytest.approx(t_sat)

    b = open_tab()
    b.author.path_txt.value = str(path)
    b.author.open_btn.value = True
    assert task_to_dict(b.state.task) == task_to_dict(task) == au.task
    assert b.state.fan is None and b.state.authoring.active and b.state.authoring.editing
    assert b.wait_idle()
    assert b.state.authoring.t_sat_s == t_sat


def test_invalid_edit_is_refused_and_the_task_kept(open_tab: Callable[[], Any]) -> None:
    """A waypoint time before the previous waypoint's hold ends, then one past the duration,
    are refused with the task library's message; the task, its fan and the slider stay."""
    s = open_tab()
    s.load_episode(18)  # traversal, 4.15 s: waypoints at 0.84 s (hold 0.44 s) and 2.99 s
    kept, fan = s.state.task, s.state.fan
    s.author.set_editing(True)
    au = s.state.authoring
    slider = s.author.time_sliders[("left", 2)]
    for t_s, why in ((1.0, "times must increase"), (4.5, "beyond the duration")):
        with pytest.raises(TaskValidationError, match=why) as err:
            task_from_dict(retimed_waypoint(au.task, ("left", 2), t_s) | {"task_id": "x-edit1"})
        slider.value = t_s
        assert au.error == str(err.value)
        assert f"edit refused:** {err.value}" in s.author.status_md.content
        assert s.state.task is kept and s.state.fan is fan and au.revision == 0
        assert slider.value == round(float(kept.left.t_s[2]), 2)


def test_rigid_task_waypoint_moves_both_hands(r1: Robot) -> None:
    """In a rigid task (transport arc) one gizmo per waypoint edits both hands' waypoint: both
    targets move by the same delta, their relative pose stays, the task stays valid and rigid."""
    task = sample_task(TaskSuiteCfg(), "transport_arc", np.random.default_rng(3))
    d = task_to_dict(task)
    keys = waypoint_keys(d)
    assert task.rigid and keys == [("left", k) for k in range(1, len(task.left.t_s))]
    T0 = np.stack([r1.T_world_frame(r1.q_home, f) for f in r1.cfg.hand_frames])
    delta = np.array([0.02, -0.03, 0.04])
    edited = validated(moved_waypoint(d, keys[0], delta))
    assert edited.rigid and edited.left.same_waypoints(edited.right)
    t = np.array([task.left.t_s[1]])
    for h in range(2):
        before = task.targets_world(T0[0], T0[1], t)[h][0, :3, 3]
        after = edited.targets_world(T0[0], T0[1], t)[h][0, :3, 3]
        np.testing.assert_allclose(after - before, delta, atol=1e-9)
