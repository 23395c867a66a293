"""A tab driven over the websocket as a browser drives it (:class:`WireClient`): the workbench's
buttons and fields answer with the library's counts, and two users' tabs keep their own state."""

from __future__ import annotations

import asyncio
import dataclasses
from typing import Any

import pytest

from ambit_lab.planner import ConstraintSet, PelvisKeepOutBox
from ambit_lab.planner.fan import default_keep_out_box
from ambit_lab.viz.wire_client import WireClient
from ambit_lab.viz.workbench import survivors


def _connect(workbench: Any) -> tuple[WireClient, Any]:
    before = set(workbench.sessions)
    client = WireClient(workbench.server.get_port())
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
