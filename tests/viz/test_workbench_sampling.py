"""The Sample panel's computation equals the planner's: the same samples as the selector's
first replan, the same stages, the live filter equal to ConstraintSet.filter."""

from __future__ import annotations

import numpy as np

from ambit_lab.cli.app import DEFAULT_DATA
from ambit_lab.learn.sampler import Sampler
from ambit_lab.model import Robot
from ambit_lab.planner import ConstraintSet, Selector, SelectorCfg
from ambit_lab.planner.fan import default_keep_out_box
from ambit_lab.viz.workbench.config import DEFAULT_CKPT
from ambit_lab.viz.workbench.sampling import SamplePlanner, feasible_samples
from ambit_lab.viz.workbench_data import WorkbenchData


def test_draw_and_select_match_the_selector(r1: Robot) -> None:
    """Sixteen samples drawn for a demo task are the selector's own candidates for that seed at
    t0 = 0 from home; selection under a keep-out box strikes out exactly the samples that
    ConstraintSet.filter rejects, verifies survivors in cost order and chooses one that
    passed; the stages report those counts."""
    data = WorkbenchData(r1, DEFAULT_DATA)
    task = data.task_of(data.episode(0))
    planner = SamplePlanner(r1, data.sampler)
    result = planner.draw(task, str(DEFAULT_CKPT), 16, seed=3, run=1)
    assert result.n_samples == 16 and result.p_world_pelvis.shape[0] == 16
    lib = Selector(r1, Sampler.from_path(DEFAULT_CKPT, robot="r1"), SelectorCfg(k=16))
    cands = lib.candidates(task, 0.0, r1.q_home, None, 3)
    np.testing.assert_allclose(result.candidates.z_dev, cands.z_dev)

    box = default_keep_out_box(data.fan(0), "mild")
    cs = ConstraintSet((box,))
    keep = cs.filter(cands.strategies)
    assert 0 < keep.sum() < 16  # the box cuts across the samples
    np.testing.assert_array_equal(feasible_samples(result, cs), keep)
    selected = planner.select(result, task, cs)
    sel = selected.selection
    assert sel is not None
    np.testing.assert_array_equal(sel.feasible, keep)
    stages = selected.stages()
    assert stages["counts"]["survivors"] == int(keep.sum())
    assert stages["counts"]["struck_out"] == 16 - int(keep.sum())
    tried = [i for i, _, _ in stages["verdicts"]]
    assert all(keep[i] for i in tried)
    costs = [stages["costs"][i] for i in tried]
    assert costs == sorted(costs)  # verified in cost order
    if sel.index is not None:
        assert (sel.index, True, "") in stages["verdicts"]
    assert set(stages["timings_ms"]) >= {"sample", "filter", "cost", "verify", "total"}


def test_a_draw_made_ahead_is_the_draw_a_click_would_make(r1: Robot) -> None:
    """``draw_ahead`` then ``draw`` with the same task, checkpoint, K and seed returns the draw
    made ahead (its arrays, the click's run number), equal to a draw made on the click; it is
    taken once; other arguments or another task object draw anew."""
    data = WorkbenchData(r1, DEFAULT_DATA)
    task = data.task_of(data.episode(0))
    ckpt = str(DEFAULT_CKPT)
    planner = SamplePlanner(r1, data.sampler)
    ahead = planner.draw_ahead(task, ckpt, 8, seed=4)
    shown = planner.draw(task, ckpt, 8, seed=4, run=3)
    assert shown.run == 3 and shown.p_world_pelvis is ahead.p_world_pelvis
    fresh = planner.draw(task, ckpt, 8, seed=4, run=4)  # taken once: drawn anew, same samples
    assert fresh.p_world_pelvis is not ahead.p_world_pelvis
    np.testing.assert_array_equal(fresh.p_world_pelvis, shown.p_world_pelvis)
    np.testing.assert_array_equal(fresh.candidates.z_dev, shown.candidates.z_dev)
    planner.draw_ahead(task, ckpt, 8, seed=4)
    other_seed = planner.draw(task, ckpt, 8, seed=5, run=5)
    assert not np.allclose(other_seed.candidates.z_dev, shown.candidates.z_dev)
    again = planner.draw_ahead(task, ckpt, 8, seed=4)
    edited = data.task_of(data.episode(0))  # an equal task, another object (an edit)
    assert edited is not task
    assert planner.draw(edited, ckpt, 8, seed=4, run=6).p_world_pelvis is not again.p_world_pelvis
