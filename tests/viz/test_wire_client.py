"""The wire client reads a real viser server's GUI off the websocket and acts on it as a browser
does (a click, a typed value); the server's callbacks run and their answers arrive."""

from __future__ import annotations

import threading
import time
from typing import Any

import pytest
import viser

from ambit_lab.viz.wire_client import STAMPS_KEPT, WireClient, decode_window


def test_click_and_value_reach_the_server_and_the_answer_arrives(server: viser.ViserServer) -> None:
    md = server.gui.add_markdown("clicks: 0")
    button = server.gui.add_button("Ping")
    size = server.gui.add_vector3("size [m]", initial_value=(0.1, 0.2, 0.3))
    clicks = [0]

    @button.on_click
    def _(_: Any) -> None:
        clicks[0] += 1
        md.content = f"clicks: {clicks[0]}"

    @size.on_update
    def _(_: Any) -> None:
        md.content = f"x = {size.value[0]:.3f}"

    client = WireClient(server.get_port())
    try:
        client.wait_for_text("clicks: 0", 30.0)
        assert client.find("size [m]", "GuiVector3Message")
        ms = client.time_answer(lambda: client.click("Ping"), "clicks: 1", 30.0)
        assert clicks[0] == 1 and 0.0 < ms < 30e3
        uuid = client.find("size [m]", "GuiVector3Message")
        client.send_update(uuid, value=(0.25, 0.2, 0.3))
        client.wait_for_text("x = 0.250", 30.0)
        assert size.value == pytest.approx((0.25, 0.2, 0.3))
        assert client.value(uuid) == pytest.approx((0.25, 0.2, 0.3))  # shown as typed
        button.visible = False
        with pytest.raises(TimeoutError, match="never showed"):
            client.wait_for_text("clicks: 2", 0.5)
    finally:
        client.close()


def test_each_window_is_stamped_when_sent_and_when_it_arrived(server: viser.ViserServer) -> None:
    """The window holding an answer carries the server's encode time, after the callback had
    started and before the client decoded it (one clock across threads and processes)."""
    md = server.gui.add_markdown("clicks: 0")
    button = server.gui.add_button("Ping")
    started: list[float] = []

    @button.on_click
    def _(_: Any) -> None:
        started.append(time.perf_counter())
        md.content = "clicks: 1"

    client = WireClient(server.get_port())
    try:
        client.wait_for_text("clicks: 0", 30.0)
        t0 = time.perf_counter()
        client.click("Ping")
        shown = client.wait_for_text("clicks: 1", 30.0)
        sent, on_socket, arrived = client.stamps[-1]
        assert on_socket is not None  # (Linux stamps what a socket receives)
        assert t0 < started[0] < sent < on_socket < arrived <= shown
        assert len(client.stamps) == min(client.windows, STAMPS_KEPT)
    finally:
        client.close()


def test_an_answer_is_timed_to_the_socket_apart_from_this_process_reading_it(
    server: viser.ViserServer,
) -> None:
    """The kernel's stamp times the answer's arrival on the socket: a client whose threads are
    held up 150 ms after its click shows the answer only then, and its socket time stays what
    the server took."""
    md = server.gui.add_markdown("clicks: 0")
    button = server.gui.add_button("Ping")
    clicks = [0]

    @button.on_click
    def _(_: Any) -> None:
        clicks[0] += 1
        md.content = f"clicks: {clicks[0]}"

    client = WireClient(server.get_port())
    try:
        client.wait_for_text("clicks: 0", 30.0)
        quick = client.answer(lambda: client.click("Ping"), "clicks: 1", 30.0)
        assert quick.on_socket_ms is not None
        assert 0.0 < quick.on_socket_ms <= quick.shown_ms < 1e3

        def click_then_hold() -> None:  # the client's reader cannot apply a window meanwhile
            client.click("Ping")
            threading.Thread(target=hold, daemon=True).start()
            held.wait(5.0)

        def hold() -> None:
            with client._cv:
                held.set()
                time.sleep(0.15)

        held = threading.Event()
        slow = client.answer(click_then_hold, "clicks: 2", 30.0)
        assert slow.on_socket_ms is not None
        assert slow.shown_ms >= 150.0  # (viser's own answer takes about 20 ms)
        assert slow.on_socket_ms < 100.0 < slow.shown_ms - slow.on_socket_ms
        with pytest.raises(ValueError, match="already"):
            client.answer(lambda: None, "clicks: 2", 1.0)

        def click_then_look_away() -> None:  # the answer arrives while the script is busy
            client.click("Ping")
            time.sleep(0.15)

        late = client.answer(click_then_look_away, "clicks: 3", 30.0)
        assert late.on_socket_ms is not None
        assert late.on_socket_ms <= late.shown_ms < 100.0  # shown when read, not when looked at
    finally:
        client.close()


def test_a_hidden_folder_hides_what_it_holds(server: viser.ViserServer) -> None:
    folder = server.gui.add_folder("box 1")
    with folder:
        server.gui.add_button("Remove")
        server.gui.add_markdown("inside")
    server.gui.add_markdown("outside")
    client = WireClient(server.get_port())
    try:
        client.wait_for_text("inside", 30.0)
        assert client.find("Remove", timeout_s=30.0)
        folder.visible = False
        server.flush()
        deadline = time.monotonic() + 30.0
        while "inside" in client.text() and time.monotonic() < deadline:
            time.sleep(0.02)
        assert "inside" not in client.text() and "outside" in client.text()
        with pytest.raises(KeyError):
            client.find("Remove")
        folder.visible = True
        client.wait_for_text("inside", 30.0)
        assert client.find("Remove")
    finally:
        client.close()


def test_find_names_the_labels_there_are(server: viser.ViserServer) -> None:
    server.gui.add_button("Ping")
    client = WireClient(server.get_port())
    try:
        client.wait_for_text("", 30.0)
        server.flush()
        deadline = time.monotonic() + 30.0
        while not client.components and time.monotonic() < deadline:
            time.sleep(0.02)
        with pytest.raises(KeyError, match="'Ping'"):
            client.find("Pong")
    finally:
        client.close()


def test_a_short_window_is_refused() -> None:
    with pytest.raises(ValueError, match="16-byte header"):
        decode_window(b"\x00" * 5)


def test_plain_reads_markdown_as_the_page_shows_it() -> None:
    from ambit_lab.viz.wire_client import plain

    md = "41 valid  \nconstraints (1): **survive: 12** valid, `main-s0-000018`"
    assert plain(md) == "41 valid\nconstraints (1): survive: 12 valid, main-s0-000018"
