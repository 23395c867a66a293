"""The shift presets of the Constraints folder (real tabs, the shipped demo data): each of E3's
four strategy-space shifts adds its constraints to the list and leaves the library's survivors
of the fan and the samples; a wrist payload removes what the planner's quasi-static CoM check
removes, and is kept in the state file."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ambit_lab.experiments.e3 import SHIFT_LABELS, e3_shifts
from ambit_lab.model import Robot
from ambit_lab.planner.verify import PayloadComCheck, Verifier, VerifyCfg
from ambit_lab.viz.workbench.tab import survivors
from ambit_lab.viz.workbench_state import WorkbenchState


def _apply(tab: Any, label: str) -> None:
    """Choose ``label`` in the preset dropdown and click "Apply shift"."""
    tab.shifts.preset_dd.value = label
    tab.shifts.apply_btn.value = True


def test_geometric_presets_leave_the_library_survivors(
    open_tab: Callable[[], Any], r1: Robot
) -> None:
    """Each E3 strategy-space preset adds exactly E3's constraints (listed, with fields); the
    surviving fan candidates and samples are those ConstraintSet.filter keeps."""
    s = open_tab()
    s.load_episode(18)
    s.sample()
    assert s.wait_idle(60.0)
    strategies = s.state.sample.result.candidates.strategies
    n_valid = s.state.counts.valid
    left = []
    for key, cs in e3_shifts(r1).items():
        s.gui.clear_btn.value = True
        _apply(s, f"E3: {SHIFT_LABELS[key]}")
        assert s.state.constraints.to_dict() == cs.to_dict()
        assert s.wait_idle()  # the fields follow the answer, with the scene
        assert set(s.gui.editors) == set(s.state.labels) and len(s.state.labels) == len(cs)
        assert s.state.counts.surviving == survivors(s.fan, s.state.tolerance, cs)
        assert s.state.sample.n_feasible == int(cs.filter(strategies).sum())
        left.append(s.state.counts.surviving)
    assert min(left) < n_valid  # some shift binds on this episode
    assert s.wait_idle(60.0)
    assert s.state.sample.result.selection.counts["survivors"] == s.state.sample.n_feasible


def test_payload_preset_removes_what_the_com_check_removes(
    open_tab: Callable[[], Any], r1: Robot, tmp_path: Path
) -> None:
    """1 kg per wrist strikes out exactly the oracle candidates whose executed motion fails
    PayloadComCheck, and keeps the samples whose verification pass with that payload keeps its
    CoM inside; the payload is in the state file (and an old file without it loads with none);
    "no payload" restores the counts."""
    s = open_tab()
    s.load_episode(1)  # forward reach: 22 of 41 executed motions fail the check at 1 kg
    s.gui.tol_dd.value = "loose"
    s.sample()
    assert s.wait_idle(60.0)
    before = s.state.counts
    _apply(s, "payload 1 kg per wrist")
    assert s.wait_idle(60.0)
    assert s.state.payload_kg == 1.0 and len(s.state.constraints) == 0
    check = PayloadComCheck(r1, (1.0, 1.0), VerifyCfg().payload_com_margin_m)
    ep = s.state.episode
    lib = np.array([check.ok_trajectory(q[np.isfinite(q[:, 0])]) for q in ep.exec_q])
    assert 0 < int((~lib).sum()) < len(lib)
    np.testing.assert_array_equal(s.state.mask, lib)
    assert s.state.counts.struck_out == int((~lib).sum())
    assert s.state.counts.surviving == int((s.fan.valid[:, 2] & lib).sum())
    assert f"oracle: {int((~lib).sum())} / 41 removed" in s.shifts.md.content

    verifier = Verifier(r1, VerifyCfg(pos_tol_m=math.inf), (1.0, 1.0))
    hands = s.sampling.hands(s.state.task)
    cands = s.state.sample.result.candidates
    lib_samples = [
        verifier.verify(x, s.state.task, hands, 0.0, r1.q_home).passed for x in cands.strategies
    ]
    assert s.state.sample.n_feasible == sum(lib_samples)

    s.gui.state_txt.value = str(tmp_path / "state.json")
    s.gui.save_btn.value = True
    saved = WorkbenchState.load(tmp_path / "state.json")
    assert saved.payload_kg == 1.0
    old = saved.to_dict()
    del old["payload_kg"]
    assert WorkbenchState.from_dict(old).payload_kg == 0.0
    _apply(s, "no payload (0 kg)")
    assert s.wait_idle(60.0)
    assert s.state.counts == before and s.shifts.md.content == "no payload"
