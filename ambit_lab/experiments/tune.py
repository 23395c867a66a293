"""The protocol's tuning step (paper Sec. V): the runtime's two hyperparameters, the
verification tolerance and the soft tracker's reference weight, chosen on the held-out *tuning*
episodes (from the validation split, disjoint from the test episodes) under a rule fixed here,
before any test run:

    RULE: the grid point with the highest success at mild over the tuning episodes; ties go to
    the higher success at strict, then to the paper's defaults (2 cm, weight 5), then to the
    first in grid order.

``ambit exp tune --robot r1 --scale small --out DIR`` writes ``DIR/tuned.json`` (the choice,
the rule, every grid point's figures); ``ambit exp run e4|e3 --tuned DIR/tuned.json`` applies
the choice to every row of the planner (method ``ambit``).
"""

from __future__ import annotations

import json
import os
from dataclasses import replace
from pathlib import Path
from typing import Any

from ambit_lab.experiments.closed_loop import PLANNER_SPEC, Row
from ambit_lab.experiments.closed_loop_run import ClosedLoopCfg, run_closed_loop
from ambit_lab.experiments.exceptions import ExperimentInputError
from ambit_lab.experiments.heldout import default_heldout, load_heldout
from ambit_lab.tasks.atomic import atomic_write

RULE = (
    "the grid point with the highest success at mild over the tuning episodes; ties go to the "
    "higher success at strict, then to the paper's defaults (2 cm, weight 5), then to the first in "
    "grid order"
)
DEFAULT = {"verify_pos_tol_m": 0.02, "w_strategy": 5.0}
GRID = tuple(
    {"verify_pos_tol_m": tol, "w_strategy": w} for tol in (0.02, 0.03) for w in (2.0, 5.0, 10.0)
)
TUNED_JSON = "tuned.json"


def tuning_rows() -> list[Row]:
    """One row of the planner (soft + fallback, K = 16, replan 0.5 s) per grid point."""
    rows = []
    for g in GRID:
        name = f"tol{100 * g['verify_pos_tol_m']:g}cm_w{g['w_strategy']:g}"
        rows.append(Row(name=name, label=name, spec=PLANNER_SPEC | g, group="tuning grid"))
    return rows


def choose(table: dict[str, Any]) -> dict[str, Any]:
    """The grid point the rule picks from a tuning table."""

    def key(r: dict[str, Any]) -> tuple[float, float, int]:
        m = r["success_mild"]["mean"] or 0.0
        s = r["success_strict"]["mean"] or 0.0
        g = {k: r["spec"][k] for k in DEFAULT}
        return (m, s, int(g == DEFAULT))

    best = max(table["rows"], key=key)
    return {k: best["spec"][k] for k in DEFAULT} | {"row": best["name"]}


def run(
    out: str | os.PathLike[str], cfg: ClosedLoopCfg, *, progress: bool = True
) -> dict[str, Any]:
    """Run the grid on the tuning episodes (resumable) and write ``tuned.json``."""
    root = Path(out)
    h = load_heldout(cfg.heldout or default_heldout(cfg.robot), cfg.robot)
    if not h.tuning:
        raise ExperimentInputError("the held-out file has no tuning episodes")
    n = cfg.episodes if cfg.episodes is not None else len(h.tuning)
    tuning = replace(h, test=h.tuning[:n], tuning=())  # stands in for the test list
    result = run_closed_loop("tune", root, tuning_rows(), cfg, progress=progress, heldout=tuning)
    chosen = choose(result["table"])
    result["rule"] = RULE
    result["chosen"] = chosen
    text = json.dumps(result, indent=2) + "\n"
    atomic_write(root / TUNED_JSON, lambda tmp: tmp.write_text(text))
    return result


def load_tuned(path: str | os.PathLike[str]) -> dict[str, float]:
    """The chosen hyperparameters of a ``tuned.json``."""
    p = Path(path)
    if not p.is_file():
        raise ExperimentInputError(f"{p}: no tuned file (make it with `ambit exp tune`)")
    d = json.loads(p.read_text())
    return {k: float(d["chosen"][k]) for k in DEFAULT}


__all__ = ["DEFAULT", "GRID", "RULE", "TUNED_JSON", "choose", "load_tuned", "run", "tuning_rows"]
