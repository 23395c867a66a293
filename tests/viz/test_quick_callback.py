"""A quick answer's callback on a real viser server: a browser's click (over the websocket) runs
it on viser's event loop, a value assigned in Python runs it at once on the assigning thread."""

from __future__ import annotations

import asyncio

import viser

from ambit_lab.viz.wire_client import WireClient
from ambit_lab.viz.workbench.quick import QuickCallback


def test_a_click_answers_on_the_loop_and_an_assignment_at_once(server: viser.ViserServer) -> None:
    md = server.gui.add_markdown("clicks: 0")
    button = server.gui.add_button("Ping")
    runs: list[tuple[str, bool]] = []  # (where, on the server's loop)
    loop = server.get_event_loop()

    def on_loop_now() -> bool:
        try:
            return asyncio.get_running_loop() is loop
        except RuntimeError:
            return False

    def answer(where: str) -> None:
        runs.append((where, on_loop_now()))
        md.content = f"clicks: {len(runs)}"

    async def on_loop() -> None:
        answer("loop")

    button.on_click(QuickCallback(on_loop, lambda: answer("now")))

    # assigned in Python (viser's stubs call a button's value read-only; its setter runs):
    # answered before the assignment returns
    button.value = True  # type: ignore[misc]
    assert runs == [("now", False)] and md.content == "clicks: 1"

    client = WireClient(server.get_port())
    try:
        client.wait_for_text("clicks: 1", 10.0)
        client.click("Ping")
        client.wait_for_text("clicks: 2", 10.0)
        assert runs == [("now", False), ("loop", True)]
    finally:
        client.close()
