"""The shift presets of one tab's Constraints folder (:class:`ShiftPanel`): a dropdown of
E3's test-time shifts and the payload sweep, and "Apply shift".

A strategy-space shift adds its constraints through the tab's constraint path (they appear in
the constraint list, editable, and refilter the fan and the samples at once). A payload sets
``WorkbenchState.payload_kg`` and is applied as the selector applies it (see
:mod:`ambit_lab.viz.workbench.shifts`): the fan's and the samples' CoM checks run on the tab's
job thread, then the counts and the selection follow.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ambit_lab.planner.verify import Verifier
from ambit_lab.tasks import Task
from ambit_lab.viz.workbench.gui import _text
from ambit_lab.viz.workbench.sampling import SampleResult
from ambit_lab.viz.workbench.shifts import (
    com_only_verifier,
    payload_fan_ok,
    payload_samples_ok,
    shift_presets,
)
from ambit_lab.viz.workbench.state import TabState

if TYPE_CHECKING:
    from ambit_lab.viz.workbench.tab import Tab


class ShiftPanel:
    """The shift presets of ``tab`` (widgets in ``tab.gui.constraints_folder``)."""

    def __init__(self, tab: Tab) -> None:
        self.tab = tab
        self.presets = shift_presets(tab.data.robot)
        sh = tab.state.shift
        sh.preset = next(iter(self.presets))
        g = tab.api.gui
        with tab.gui.constraints_folder:
            self.preset_dd = g.add_dropdown(
                "shift preset", tuple(self.presets), initial_value=sh.preset
            )
            self.apply_btn = g.add_button("Apply shift")
            self.md = g.add_markdown(payload_markdown(tab.state))
        self.preset_dd.on_update(lambda _: setattr(sh, "preset", str(self.preset_dd.value)))
        self.apply_btn.on_click(lambda _: tab.gui.user(lambda: self.apply()))
        self._verifiers: dict[float, Verifier] = {}  # the samples' CoM-only passes, by payload

    def __repr__(self) -> str:
        return f"ShiftPanel(preset={self.tab.state.shift.preset!r})"

    def apply(self, label: str | None = None) -> None:
        """Apply the preset ``label`` (default: the dropdown's): add its constraints, or set
        its payload."""
        tab = self.tab
        preset = self.presets[label or tab.state.shift.preset]
        with tab.lock:
            for c in preset.constraints:
                tab.add_constraint(c)
            if preset.payload_kg is not None:
                self.set_payload(preset.payload_kg)

    def set_payload(self, payload_kg: float) -> None:
        """``payload_kg`` on each wrist [kg] (0: none): the counts follow once checked."""
        tab = self.tab
        with tab.lock:
            st = tab.state
            if float(payload_kg) == st.payload_kg:
                return
            st.saved.payload_kg = float(payload_kg)
            tab._refilter()  # unchecked: nothing removed until the checks answer
            tab._answer_counts()
            if st.sample.result is not None:
                tab.jobs.submit("select", tab._reselect)  # its CoM check, then the selection
            self.fan_changed()
            self.show()

    def fan_changed(self) -> None:
        """The fan (or the payload) changed: check the fan under the payload (job thread)."""
        st = self.tab.state
        if st.payload_kg > 0 and not st.shift.fan_checked(st.episode, st.payload_kg):
            self.tab.jobs.submit("payload_fan", self._check_fan)
        self.show()

    def _check_fan(self) -> None:
        tab = self.tab
        with tab.lock:
            st = tab.state
            ep, kg = st.episode, st.payload_kg
        # the robot's pinocchio scratch is per thread: no need to wait for other tabs' rollouts
        ok = None if ep is None or kg <= 0 else payload_fan_ok(tab.data.robot, ep, kg)
        with tab.lock:
            if ok is not None and st.episode is ep and st.payload_kg == kg:
                st.shift.fan_ok, st.shift.fan_ok_of, st.shift.fan_ok_kg = ok, ep, kg
                tab._refilter()
                tab._answer_counts()
            self.show()

    def check_samples(self, result: SampleResult, task: Task, payload_kg: float) -> None:
        """The payload's CoM check of a draw's samples (on the job thread, before the
        selection); nothing to do without a payload or when already checked."""
        sh = self.tab.state.shift
        if sh.samples_checked(result.run, result.n_samples, payload_kg):
            return
        if payload_kg not in self._verifiers:
            self._verifiers[payload_kg] = com_only_verifier(self.tab.data.robot, payload_kg)
        hands = self.tab.sampling.hands(task)
        ok = payload_samples_ok(self._verifiers[payload_kg], result.candidates, task, hands)
        tab = self.tab
        with tab.lock:
            sh.samples_ok, sh.samples_ok_run, sh.samples_ok_kg = ok, result.run, payload_kg
            if tab.state.sample.result is not None and tab.state.sample.result.run == result.run:
                tab._refilter()
                tab._answer_counts()
            self.show()

    def show(self) -> None:
        _text(self.md, payload_markdown(self.tab.state))


def payload_markdown(st: TabState) -> str:
    """The payload line: what the CoM check removes from the fan and the samples."""
    kg = st.payload_kg
    if kg <= 0:
        return "no payload"
    sh = st.shift
    parts = [f"**payload {kg:g} kg per wrist** (quasi-static CoM check)"]
    if st.fan is not None and st.episode is not None:
        if sh.fan_checked(st.episode, kg) and sh.fan_ok is not None:
            parts.append(f"oracle: {int((~sh.fan_ok).sum())} / {len(sh.fan_ok)} removed")
        else:
            parts.append("oracle: checking ...")
    r = st.sample.result
    if r is not None:
        ok = sh.samples_ok
        if ok is not None and sh.samples_checked(r.run, r.n_samples, kg):
            parts.append(f"samples: {int(np.sum(~ok))} / {len(ok)} removed")
        else:
            parts.append("samples: checking ...")
    return "  \n".join(parts)


__all__ = ["ShiftPanel", "payload_markdown"]
