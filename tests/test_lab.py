"""`make lab`: JupyterLab serves the jupytext percent scripts of notebooks/ as notebooks (the
contents API a browser tab opens them with), from a real Jupyter server."""

from __future__ import annotations

import json
import secrets
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
JUPYTER = str(Path(sys.executable).with_name("jupyter"))


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.mark.slow
def test_lab_opens_the_percent_scripts_as_notebooks(tmp_path: Path) -> None:
    port, token = _free_port(), secrets.token_hex(8)
    server = subprocess.Popen(
        [
            JUPYTER,
            "lab",
            "--no-browser",
            f"--port={port}",
            f"--IdentityProvider.token={token}",
            f"--notebook-dir={NOTEBOOKS}",
            "--ServerApp.open_browser=False",
            "--allow-root",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env={"JUPYTER_CONFIG_DIR": str(tmp_path), "PATH": str(Path(sys.executable).parent)},
    )
    url = f"http://127.0.0.1:{port}/api/contents/00_quickstart.py?type=notebook&content=1"
    try:
        model = None
        for _ in range(120):
            try:
                req = urllib.request.Request(url, headers={"Authorization": f"token {token}"})
                with urllib.request.urlopen(req, timeout=5) as r:
                    model = json.loads(r.read())
                break
            except OSError:
                time.sleep(0.5)
        assert model is not None, "jupyter lab did not answer"
        assert model["type"] == "notebook"
        cells = model["content"]["cells"]
        assert cells[0]["cell_type"] == "markdown" and any(c["cell_type"] == "code" for c in cells)
    finally:
        server.terminate()
        server.wait(timeout=30)
