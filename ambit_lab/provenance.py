"""Provenance of a result: the command, git revision, time and machine that produced it."""

from __future__ import annotations

import datetime as dt
import os
import platform
import shlex
import subprocess
import sys
from pathlib import Path
from typing import Any

import ambit_lab

REPO = Path(__file__).resolve().parents[1]  # the checkout (editable install)
RESULTS = REPO / "results"  # where the project's own runs put what they produced


def git_revision() -> tuple[str | None, bool]:
    """(HEAD commit, whether the work tree has uncommitted changes); (None, False) outside git."""
    try:
        rev = subprocess.run(
            ["git", "-C", str(REPO), "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            check=True,
            timeout=10,
        ).stdout.strip()
        dirty = bool(
            subprocess.run(
                ["git", "-C", str(REPO), "status", "--porcelain", "--untracked-files=no"],
                capture_output=True,
                text=True,
                timeout=10,
            ).stdout.strip()
        )
        return rev, dirty
    except (OSError, subprocess.SubprocessError):
        return None, False


def provenance(**extra: Any) -> dict[str, Any]:
    """A JSON-ready provenance block; ``extra`` adds fields such as seed and config."""
    rev, dirty = git_revision()
    return {
        "command": shlex.join([Path(sys.argv[0]).name, *sys.argv[1:]]),
        "git_revision": rev,
        "git_dirty": dirty,
        "created_utc": dt.datetime.now(dt.UTC).isoformat(timespec="seconds"),
        "ambit_lab_version": ambit_lab.__version__,
        "python": platform.python_version(),
        "machine": f"{platform.machine()}, {os.cpu_count()} cores",
        **extra,
    }


def write_json_with_provenance(path: Path, data: dict[str, Any], **extra: Any) -> Path:
    """Write ``data`` plus a ``provenance`` block (``extra`` added to it) as indented JSON."""
    import json

    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({**data, "provenance": provenance(**extra)}, indent=2) + "\n")
    return path
