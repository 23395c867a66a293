"""The front door (one port, each browser tab in a process of its own): the page is viser's, the
relay carries a tab's clicks and answers both ways, tabs are processes apart, a tab's process
ends with its client, and a page in headless Chromium works through the door as on a server of
its own."""

from __future__ import annotations

import gzip
import os
import re
import time
import urllib.request
from collections.abc import Iterator

import pytest

from ambit_lab.cli.app import DEFAULT_DATA
from ambit_lab.planner import ConstraintSet
from ambit_lab.planner.fan import default_keep_out_box
from ambit_lab.viz.browser import CHROMIUM, CHROMIUM_ARGS, wait_for_text_js
from ambit_lab.viz.wire_client import WireClient
from ambit_lab.viz.workbench import WorkbenchCfg, survivors
from ambit_lab.viz.workbench.front import CLIENT_PAGE, FrontDoor
from ambit_lab.viz.workbench.tab_processes import RemoteTab, TabProcesses

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def door() -> Iterator[FrontDoor]:
    cfg = WorkbenchCfg(closed_loop_processes=False)  # (no closed loops here: no workers to start)
    d = FrontDoor(TabProcesses("r1", DEFAULT_DATA, cfg, spare=1))
    try:
        yield d
    finally:
        d.close()


def _connect(door: FrontDoor) -> tuple[WireClient, RemoteTab]:
    n = len(door.processes.taken)
    client = WireClient(door.port)
    client.wait_for_text("no constraints: survive:", 180.0)
    return client, RemoteTab(door.processes.taken[n])


def test_the_door_serves_the_client_page(door: FrontDoor) -> None:
    url = f"http://127.0.0.1:{door.port}/"
    with urllib.request.urlopen(url, timeout=30) as r:
        assert r.status == 200 and r.read() == CLIENT_PAGE.read_bytes()
    req = urllib.request.Request(url, headers={"Accept-Encoding": "gzip"})
    with urllib.request.urlopen(req, timeout=30) as r:
        assert r.headers["Content-Encoding"] == "gzip"
        assert gzip.decompress(r.read()) == CLIENT_PAGE.read_bytes()


def test_tabs_are_processes_apart_and_answer_with_the_librarys_counts(door: FrontDoor) -> None:
    a, tab_a = _connect(door)
    b, tab_b = _connect(door)
    try:
        pids = {tab_a.process.pid, tab_b.process.pid}
        assert len(pids) == 2 and os.getpid() not in pids
        fan, tol = tab_a.get("fan"), tab_a.get("state.tolerance")
        n = survivors(fan, tol, ConstraintSet((default_keep_out_box(fan, tol),)))
        a.click("Add keep-out box")
        a.wait_for_text(f"constraints (1): survive: {n} valid", 60.0)
        assert tab_a.get("state.counts.surviving") == n
        assert len(tab_a.get("state.constraints")) == 1
        # the other tab, in its own process, saw none of it
        assert len(tab_b.get("state.constraints")) == 0
        assert "constraints (1)" not in b.text()
        # the tab processes run their calls and name what they cannot
        tab_b.call("load_episode", 7)
        b.wait_for_text("main-s0-000007", 60.0)
        assert tab_b.get("state.episode_index") == 7 and tab_a.get("state.episode_index") != 7
        with pytest.raises(RuntimeError, match="AttributeError"):
            tab_b.get("state.no_such_field")
        with pytest.raises(RuntimeError, match="unknown request 'nope'"):
            tab_b.process.ask("nope")
    finally:
        a.close()
    # the tab's process ends with its client; the other goes on
    deadline = time.monotonic() + 30.0
    while tab_a.process.proc.is_alive() and time.monotonic() < deadline:
        time.sleep(0.1)
    try:
        assert not tab_a.process.proc.is_alive()
        assert tab_a.process not in door.processes.taken
        assert tab_b.process.proc.is_alive() and tab_b.get("state.episode_index") == 7
    finally:
        b.close()


def test_spare_processes_must_be_at_least_one() -> None:
    with pytest.raises(ValueError, match="spare is the number of tab processes"):
        TabProcesses("r1", DEFAULT_DATA, WorkbenchCfg(), spare=0)


@pytest.mark.skipif(
    not CHROMIUM.exists(), reason="needs Debian's chromium: apt-get install chromium"
)
def test_a_page_in_chromium_through_the_door(door: FrontDoor) -> None:
    """The page loads through the door, shows its counts and answers "Add keep-out box" with
    the library's count; a second page is another process, without the box."""
    playwright = pytest.importorskip("playwright.sync_api", reason="pip install playwright")
    url = f"http://127.0.0.1:{door.port}"
    with playwright.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=list(CHROMIUM_ARGS))
        try:
            page = browser.new_page(viewport={"width": 1200, "height": 760})
            n_before = len(door.processes.taken)
            page.goto(url)
            page.wait_for_function(wait_for_text_js("no constraints: survive:"), timeout=180_000)
            tab = RemoteTab(door.processes.taken[n_before])
            fan, tol = tab.get("fan"), tab.get("state.tolerance")
            n = survivors(fan, tol, ConstraintSet((default_keep_out_box(fan, tol),)))
            page.get_by_role("button", name="Add keep-out box").click()
            page.wait_for_function(wait_for_text_js(f"survive: {n} valid"), timeout=60_000)
            other = browser.new_page(viewport={"width": 1200, "height": 760})
            other.goto(url)
            other.wait_for_function(wait_for_text_js("no constraints: survive:"), timeout=180_000)
            assert re.search(r"constraints \(1\)", other.inner_text("body")) is None
            assert len({p.pid for p in door.processes.taken}) >= 2
        finally:
            browser.close()
