"""Fixtures of the drawing tests: a real viser server on 127.0.0.1 (a free port)."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
import viser


@pytest.fixture
def server() -> Iterator[viser.ViserServer]:
    """A viser server of the test's own, stopped after it."""
    srv = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        yield srv
    finally:
        srv.stop()
