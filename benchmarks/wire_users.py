"""Users of the load check's wire mode (``bench_app_load.py --mode wire``): each a process of its
own holding one :class:`~ambit_lab.viz.wire_client.WireClient` tab, as six users on six machines
hold one browser each. A user connects, reports ``"connected"``, waits for its plan on its pipe,
acts it out and sends back its times [ms], plan after plan until ``"bye"``.

Plans (dicts, sent by the benchmark, which knows each tab's fan and so the counts to expect):
- ``{"kind": "edit", "episode": label, "add_text": ..., "sizes": [(x [m], text), ...],
  "rounds": R, "reps": N}``: R rounds of: N times "Add keep-out box" until ``add_text``, then
  "Clear constraints"; one box; N edits of its x size alternating over ``sizes`` until the
  text. Returns ``{"add_box": [...], "edit_box": [...], "text": the tab's final text}`` (each
  edit's time until its answer shows, [ms]), with ``"<edit>_on_socket"`` (until it was on the
  user's socket [ms], :meth:`~ambit_lab.viz.wire_client.WireClient.answer`) and ``"<edit>_at"``
  (when it left [s]).
- ``{"kind": "closed_loop", "first_run": n}``: "Run closed loop" until "closed loop n: done",
  again and again until the benchmark sends ``"stop"``. Returns ``{"closed_loop": [...],
  "text": ...}``.
- ``{"kind": "idle"}``: nothing until ``"stop"``; returns ``{"closed_loop": [], "text": ...}``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from ambit_lab.viz.wire_client import WireClient

THINK_S = 0.3  # a user's default pause between two actions [s] (plans may set "think_s")
CLEARED = "no constraints: survive:"


def _edits(c: WireClient, plan: dict[str, Any], timeout_s: float) -> dict[str, Any]:
    think = plan.get("think_s", THINK_S)
    c.wait_for_text(plan["episode"], timeout_s)
    time.sleep(plan.get("start_delay_s", 0.0))  # users do not all click at the same instant
    # times [ms]: until shown here (e), until on this user's socket (e + "_on_socket", or None
    # without the kernel's stamps); when each edit left (e + "_at") [s, perf_counter: the
    # server's clock too]
    out: dict[str, list[Any]] = {
        e + k: [] for e in ("add_box", "edit_box") for k in ("", "_on_socket", "_at")
    }

    def timed(e: str, act: Callable[[], None], text: str) -> None:
        out[e + "_at"].append(time.perf_counter())
        a = c.answer(act, text, timeout_s)
        out[e].append(a.shown_ms)
        out[e + "_on_socket"].append(a.on_socket_ms)

    for _ in range(plan["rounds"]):
        if CLEARED not in c.text():
            c.click("Clear constraints")
            c.wait_for_text(CLEARED, timeout_s)
        for _ in range(plan["reps"]):
            time.sleep(think)
            timed("add_box", lambda: c.click("Add keep-out box"), plan["add_text"])
            time.sleep(think)
            c.click("Clear constraints")
            c.wait_for_text(CLEARED, timeout_s)
        time.sleep(think)
        c.click("Add keep-out box")
        c.wait_for_text(plan["add_text"], timeout_s)
        field = c.find("size [m]", "GuiVector3Message", timeout_s)  # (they follow the count)
        for i in range(plan["reps"]):
            size, text = plan["sizes"][(i + 1) % len(plan["sizes"])]
            _, y, z = c.value(field)
            time.sleep(think)
            timed(
                "edit_box",
                lambda f=field, s=size, y=y, z=z: c.send_update(f, value=(s, y, z)),  # type: ignore[misc]
                text,
            )
    time.sleep(think)  # the last answer's scene work done: the text is the tab's final one
    return {**out, "text": c.text()}


def _closed_loops(
    c: WireClient, plan: dict[str, Any], conn: Any, timeout_s: float
) -> dict[str, Any]:
    n, times, think = plan["first_run"], [], plan.get("think_s", THINK_S)
    while not conn.poll():
        times.append(
            c.time_answer(lambda: c.click("Run closed loop"), f"closed loop {n}: done", timeout_s)
        )
        c.wait_for_text("closed loop: done", timeout_s)  # the job ends just after the panel's done
        n += 1
        time.sleep(think)
    conn.recv()  # the benchmark's "stop"
    return {"closed_loop": times, "text": c.text()}


def user(port: int, conn: Any, timeout_s: float) -> None:
    """One user's process: connect to the server on ``port``, then act out the plan received on
    ``conn`` (a multiprocessing pipe end) and send back its times, or the error."""
    c = WireClient(port)
    try:
        conn.send("connected")
        while (plan := conn.recv()) != "bye":
            if plan["kind"] == "edit":
                conn.send(_edits(c, plan, timeout_s))
            elif plan["kind"] == "idle":  # the tab stays open, its user does nothing
                conn.recv()  # the benchmark's "stop"
                conn.send({"closed_loop": [], "text": c.text()})
            else:
                conn.send(_closed_loops(c, plan, conn, timeout_s))
    except Exception as err:  # handed to the benchmark
        conn.send(RuntimeError(f"{type(err).__name__}: {err}"))
    finally:
        c.close()
