"""Driving a real browser at the workbench: Debian's Chromium, headless, through Playwright
(a dev dependency, imported by the callers). Shared by the browser tests and benchmarks."""

from __future__ import annotations

import json
from pathlib import Path

CHROMIUM = Path("/usr/bin/chromium")  # Debian's chromium (apt-get install chromium)
#: Headless, software WebGL (no GPU), nothing fetched in the background.
CHROMIUM_ARGS: tuple[str, ...] = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
)


def wait_for_text_js(text: str) -> str:
    """A JavaScript predicate for ``page.wait_for_function``: the page's visible text holds
    ``text``."""
    return f"() => document.body.innerText.includes({json.dumps(text)})"


__all__ = ["CHROMIUM", "CHROMIUM_ARGS", "wait_for_text_js"]
