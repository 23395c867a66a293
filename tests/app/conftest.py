"""Fixtures of the workbench tests: a real viser server on 127.0.0.1 (a free port) running the
workbench with the shipped demo data, and tabs opened as headless viser clients."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
import viser

from ambit_lab.cli.app import DEFAULT_DATA, load_workbench_module
from ambit_lab.model import Robot
from ambit_lab.viz.headless_client import HeadlessClient

DEMO: Path = DEFAULT_DATA


@pytest.fixture(scope="module")
def workbench(r1: Robot) -> Iterator[Any]:
    """The workbench on a real server (127.0.0.1, a free port), with the shipped data."""
    app = load_workbench_module()
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    wb = app.setup(server, r1, DEMO)
    try:
        yield wb
    finally:
        wb.close()
        server.stop()


@pytest.fixture
def open_tab(workbench: Any) -> Iterator[Callable[[], Any]]:
    """Open a tab (a headless client) and return its session; tabs close after the test."""
    tabs: list[HeadlessClient] = []

    def open_one() -> Any:
        before = set(workbench.sessions)
        tabs.append(HeadlessClient(workbench.server.get_port()))
        return workbench.new_session(before)

    yield open_one
    for tab in tabs:
        tab.close()
