"""Helpers shared by the CLI command groups: error exit, JSON output, consoles."""

from __future__ import annotations

import json
import math
import sys
from typing import Annotated, Any, NoReturn

import typer
from rich.console import Console

console = Console()
err_console = Console(stderr=True, soft_wrap=True)  # error lines stay whole (greppable)

JsonFlag = Annotated[bool, typer.Option("--json", help="Print JSON instead of a table.")]


def fail(err: Exception | str, code: int = 2) -> NoReturn:
    """Print an error on stderr and exit with ``code`` (2: bad input)."""
    err_console.print(f"[red]error:[/red] {err}")
    raise typer.Exit(code=code)


def _clean(x: Any) -> Any:
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_clean(v) for v in x]
    return x


def print_json(data: Any) -> None:
    """Print JSON on stdout (non-finite floats become null)."""
    sys.stdout.write(json.dumps(_clean(data), indent=2) + "\n")
