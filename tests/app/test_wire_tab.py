"""A tab driven over the websocket as a browser drives it (:class:`WireClient`): the workbench's
buttons and fields answer with the library's counts, two users' tabs keep their own state, and a
chosen episode's task and counts reach the page in one window."""

from __future__ import annotations

import asyncio
import dataclasses
import time
from typing import Any

import pytest

from ambit_lab.planner import ConstraintSet, PelvisKeepOutBox
from ambit_lab.planner.fan import default_keep_out_box, tolerance_index
from ambit_lab.viz.wire_client import WireClient
from ambit_lab.viz.workbench import survivors


class _Frames(WireClient):
    """A :class:`WireClient` that keeps the text the page shows after each window."""

    def __init__(self, port: int) -> None:
        self.frames: list[str] = []
        super().__init__(port)

    def _answered(self, on_socket: float | None) -> None:
        super()._answered(on_socket)
        self.frames.append(self._text())


def _connect(workbench: Any, kind: type[WireClient] = WireClient) -> tuple[Any, Any]:
    before = set(workbench.sessions)
    client = kind(workbench.server.get_port())
    tab = workbench.new_session(before)
    client.wait_for_text("no constraints: survive:", 60.0)
    return client, tab


def test_add_and_resize_a_box_over_the_wire(workbench: Any) -> None:
    a, tab_a = _connect(workbench)
    b, tab_b = _connect(workbench)
    try:
        fan, tol = tab_a.fan, tab_a.state.tolerance
        box = default_keep_out_box(fan, tol)
        n = survivors(fan, tol, ConstraintSet((box,)))
        a.click("Add keep-out box")
        a.wait_for_text(f"constraints (1): survive: {n} valid", 30.0)
        assert tab_a.state.counts.surviving == n
        field = a.find("size [m]", "GuiVector3Message", 30.0)  # the fields follow the count
        bigger = (box.size_m[0] + 0.16, *box.size_m[1:])
        m = survivors(fan, tol, ConstraintSet((dataclasses.replace(box, size_m=bigger),)))
        a.send_update(field, value=bigger)
        a.wait_for_text(f"constraints (1): survive: {m} valid", 30.0)
        assert m != n and tab_a.state.constraints.constraints[0].size_m == pytest.approx(bigger)
        # the other user's tab saw none of it
        assert len(tab_b.state.constraints) == 0
        assert "no constraints: survive:" in b.text() and "constraints (1)" not in b.text()
    finally:
        a.close()
        b.close()


def test_a_removed_boxs_fields_are_hidden_and_shown_again_for_the_next(workbench: Any) -> None:
    a, tab = _connect(workbench)
    try:
        fan, tol = tab.fan, tab.state.tolerance
        box = default_keep_out_box(fan, tol)
        n = survivors(fan, tol, ConstraintSet((box,)))
        for k in range(3):  # add, clear, add again: the first box's folder comes back
            a.click("Add keep-out box")
            a.wait_for_text(f"constraints (1): survive: {n} valid", 30.0)
            field = a.find("size [m]", "GuiVector3Message", 30.0)
            label = tab.state.labels[0]
            folders = [
                c
                for c in a.components.values()
                if c["type"] == "GuiFolderMessage"
                and str(c["props"].get("label", "")).startswith(PelvisKeepOutBox.type_name)
            ]
            assert len(folders) == 1 and folders[0]["props"]["label"] == label, k
            if k < 2:
                a.click("Clear constraints")
                a.wait_for_text("no constraints: survive:", 30.0)
                with pytest.raises(KeyError):  # hidden with its folder
                    a.find("size [m]", "GuiVector3Message")
        # the kept fields edit the new box, under its new label
        bigger = (box.size_m[0] + 0.16, *box.size_m[1:])
        m = survivors(fan, tol, ConstraintSet((dataclasses.replace(box, size_m=bigger),)))
        a.send_update(field, value=bigger)
        a.wait_for_text(f"constraints (1): survive: {m} valid", 30.0)
        assert tab.state.labels == [label] and label.endswith("3")
        assert tab.state.constraints.constraints[0].size_m == pytest.approx(bigger)
        assert tab.wait_idle()  # the scene's work sent before the tab closes
    finally:
        a.close()


def test_a_quick_answer_runs_on_the_loop_when_the_tab_is_free(workbench: Any) -> None:
    """ "Add keep-out box" is answered on viser's event loop (the thread that received the
    click), and the box's shape follows on the tab's tail thread; while the tab's lock is held
    the click waits for it on a thread, and with ``on_loop`` off it runs on a thread too."""
    a, tab = _connect(workbench)
    where: list[bool] = []  # each add ran on the server's event loop
    add = tab.add_constraint

    def recorded(c: Any) -> str:
        try:
            where.append(asyncio.get_running_loop() is workbench.server.get_event_loop())
        except RuntimeError:
            where.append(False)
        return add(c)

    tab.add_constraint = recorded
    try:
        fan, tol = tab.fan, tab.state.tolerance
        n = survivors(fan, tol, ConstraintSet((default_keep_out_box(fan, tol),)))

        def add_and_clear() -> None:
            a.click("Add keep-out box")
            a.wait_for_text(f"constraints (1): survive: {n} valid", 30.0)
            assert tab.wait_idle()
            label = tab.state.labels[0]
            assert tab.scene.box_gizmo(label) is not None  # the tail drew the box
            a.click("Clear constraints")
            a.wait_for_text("no constraints: survive:", 30.0)
            assert tab.wait_idle() and tab.scene.box_gizmo(label) is None

        add_and_clear()
        assert where == [True]

        with tab.lock:  # the tab busy (its painter, a job): the click waits on a thread
            a.click("Add keep-out box")
            with pytest.raises(TimeoutError):
                a.wait_for_text("constraints (1)", 0.3)
        a.wait_for_text(f"constraints (1): survive: {n} valid", 30.0)
        assert where == [True, False] and tab.wait_idle()
        a.click("Clear constraints")
        a.wait_for_text("no constraints: survive:", 30.0)

        tab.foreground.on_loop = False
        add_and_clear()
        assert where == [True, False, False]
    finally:
        tab.foreground.on_loop = True
        a.close()


def test_a_chosen_episodes_task_and_its_counts_show_together(workbench: Any) -> None:
    """Choosing an episode shows its task line and its counts in the same window, even when
    the tab's thread is held between the two (as a loaded machine preempts it): the page never
    shows the new task beside the old task's counts (a browser test once read them so)."""
    a, tab = _connect(workbench, _Frames)
    episode = 18
    fan = workbench.data.fan(episode)
    n_valid = int(fan.valid[:, tolerance_index(tab.state.tolerance)].sum())
    counts, task_id = f"{n_valid} valid / {len(fan)}", f"main-s0-{episode:06d}"
    assert counts not in a.text() and task_id not in a.text()
    assert tab.wait_idle()  # the first episode's scene sent (its windows would split this one)
    show_counts = tab.gui.show_counts

    def held(st: Any) -> None:
        time.sleep(0.2)  # viser's event loop sends a window on its own meanwhile
        show_counts(st)

    tab.gui.show_counts = held
    try:
        first = len(a.frames)
        dropdown = a.find("episode", "GuiDropdownMessage", 30.0)
        a.send_update(dropdown, value=workbench.data.episode_label(episode))
        a.wait_for_text(counts, 30.0)
        shown = [f for f in a.frames[first:] if task_id in f]
        assert shown and all(counts in f for f in shown), shown[0]
        assert tab.wait_idle()
    finally:
        tab.gui.show_counts = show_counts
        a.close()
