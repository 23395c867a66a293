"""``ambit app``: start the workbench web app (``apps/workbench.py``) on a local port."""

from __future__ import annotations

import importlib.util
import ipaddress
import sys
from pathlib import Path
from types import ModuleType
from typing import Annotated, Literal

import typer

from ambit_lab.cli.common import console, err_console, fail

REPO_ROOT = Path(__file__).resolve().parents[2]
APP_FILE = REPO_ROOT / "apps" / "workbench.py"
DEFAULT_DATA = REPO_ROOT / "data" / "r1_demo"


def is_loopback(host: str) -> bool:
    """True if ``host`` only listens on this machine (``localhost``, 127.0.0.0/8, ``::1``)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def load_workbench_module() -> ModuleType:
    """Import ``apps/workbench.py`` (apps/ is not a package)."""
    spec = importlib.util.spec_from_file_location("ambit_workbench", APP_FILE)
    if spec is None or spec.loader is None:
        raise ImportError(f"cannot import {APP_FILE}")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses resolve annotations through sys.modules
    spec.loader.exec_module(module)
    return module


def app_cmd(
    robot: Annotated[Literal["r1", "g1"], typer.Option("--robot", help="Robot.")] = "r1",
    data: Annotated[
        Path | None,
        typer.Option("--data", help="Oracle dataset folder (default: the shipped R1 demo)."),
    ] = None,
    host: Annotated[
        str, typer.Option("--host", help="Interface to bind (no authentication: keep it local).")
    ] = "127.0.0.1",
    port: Annotated[int, typer.Option("--port", help="TCP port.")] = 8080,
) -> None:
    """Open the workbench: pick a task, browse the strategy fan, draw constraints, watch the
    execution. Binds to 127.0.0.1 unless --host says otherwise."""
    import viser

    from ambit_lab.model import load_robot

    if data is None:
        data = DEFAULT_DATA if robot == "r1" and DEFAULT_DATA.exists() else None
    elif not (data / "manifest.json").exists():
        fail(f"{data}: not an oracle dataset (no manifest.json)")
    if not is_loopback(host):
        err_console.print(
            f"[yellow]warning:[/yellow] binding to {host}: the workbench has no authentication; "
            "anyone who can reach this address can use it"
        )
    rob = load_robot(robot)
    workbench = load_workbench_module()
    server = viser.ViserServer(host=host, port=port, verbose=False)
    try:
        workbench.setup(server, rob, data)
    except (ValueError, OSError) as err:
        server.stop()
        fail(err)
    shown = "localhost" if host in ("127.0.0.1", "localhost") else host
    console.print(
        f"workbench: http://{shown}:{server.get_port()}  (robot {robot}, data {data or 'none'}); "
        "Ctrl-C stops it"
    )
    from ambit_lab.viz.viser_robot import serve_until_interrupted

    serve_until_interrupted(server)
