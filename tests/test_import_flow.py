"""Imports go one way: a subpackage imports only from subpackages above it in DESIGN.md's flow."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "ambit_lab"
#: The data flow of DESIGN.md, top to bottom; cli may import everything.
LAYERS = [
    "model",
    "tasks",
    "control",
    "oracle",
    "codec",
    "learn",
    "planner",
    "hardware",
    "experiments",
    "viz",
    "cli",
]


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            continue
        if (
            isinstance(node, ast.ImportFrom)
            and node.module
            and node.module.startswith("ambit_lab.")
        ):
            found.add(node.module.split(".")[1])
        elif isinstance(node, ast.Import):
            found |= {a.name.split(".")[1] for a in node.names if a.name.startswith("ambit_lab.")}
    return found


def test_no_upward_imports() -> None:
    """No module imports from a layer below its own (the rare upward edge goes under
    TYPE_CHECKING)."""
    bad = []
    for path in PACKAGE.rglob("*.py"):
        rel = path.relative_to(PACKAGE)
        if len(rel.parts) < 2:
            continue
        layer = rel.parts[0]
        assert layer in LAYERS, f"{layer} is not in the layer list: add it where it belongs"
        for imported in _imports(path):
            if imported in LAYERS and LAYERS.index(imported) > LAYERS.index(layer):
                bad.append(f"{rel} imports ambit_lab.{imported}")
    assert not bad, "\n".join(bad)
