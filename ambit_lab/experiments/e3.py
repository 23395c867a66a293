"""E3 (paper Sec. V-E, Table V): zero-shot constraint shift. Five shifts known only at test
time, for ours (CVAE), ours (flow), B1 with the shift as QP bounds where expressible (the torso
obstacle's height cap too; the payload runs unchanged and is only checked) and B4; success
counts only if the executed trajectory satisfies the shift. Then the payload sweep 0.5 / 0.75 /
1.0 kg per wrist for ours, B1 and B4.

The shifts (:func:`e3_shifts`; the paper gives no sizes, these are ours, relative to the
robot's home pose so that the home posture itself satisfies every one):

- **torso obstacle**: the pelvis may not rise more than 5 mm above its home height.
- **pelvis keep-out in front**: a box whose back face is 4 cm in front of the home pelvis
  (10 cm deep, 1 m wide and tall): the pelvis may not move forward by 4 cm or more.
- **reduced waist range**: each waist joint within +-10 deg of home.
- **no forward lean**: the pelvis may not pitch forward more than 5 deg beyond its home lean.

How binding each is (:func:`shift_binding`, on the first 40 held-out R1 episodes): it removes
33% (torso), 67% (keep-out), 27% (waist) and 62% (lean) of the oracle's valid strategies, and
leaves 32, 37, 40 and 26 of the 40 episodes with at least one valid strategy that satisfies
it; the lean is the hardest shift, as in the paper. (Tried first: +-15 deg of waist removed
12%, a 1 deg lean 83% leaving 13 episodes.)
- **payload**: 0.75 kg on each wrist (the executed model changes; verification adds the
  quasi-static CoM check).

Beyond the paper, a fifth column: ours with the shift's QP bounds also in the tracker and in
its B1 fallback (``bounds_in_tracker``): the paper's planner enforces a shift by selection
alone, so its soft executor and its reactive fallback can still carry the executed body across
it.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ambit_lab.experiments.closed_loop import PLANNER_SPEC, Row
from ambit_lab.experiments.closed_loop_run import ClosedLoopCfg, run_closed_loop, select_rows
from ambit_lab.experiments.closed_loop_stats import fmt_est
from ambit_lab.experiments.closed_loop_table import table_markdown
from ambit_lab.model import Robot, load_robot
from ambit_lab.planner.constraints import (
    ConstraintSet,
    ForbiddenLean,
    PelvisKeepOutBox,
    TorsoObstacle,
    WaistRange,
)
from ambit_lab.planner.runtime import trajectory_violation

TABLE_JSON = "table_e3.json"
TABLE_MD = "table_e3.md"
FIGURE = "fig_e3.html"
PAYLOAD = "payload"
PAYLOAD_KG = 0.75  # the payload shift, on each wrist [kg]
PAYLOAD_SWEEP_KG = (0.5, PAYLOAD_KG, 1.0)
SHIFT_LABELS = {
    "torso": "torso obstacle",
    "keepout": "pelvis keep-out",
    "waist": "waist range reduced",
    "lean": "no forward lean",
    PAYLOAD: f"payload {PAYLOAD_KG:g} kg",
}
METHOD_LABELS = {
    "ours": "ours (CVAE)",
    "flow": "ours (flow)",
    "b1": "B1 with bounds",
    "b4": "B4 re-opt.",
    "ours_bounds": "ours (CVAE) + bounds in tracker",
}
#: The paper's Table V, mild (strict).
PAPER = {
    "torso": {"ours": (0.86, 0.74), "flow": (0.81, 0.72), "b1": (0.74, 0.51), "b4": (0.78, 0.58)},
    "keepout": {
        "ours": (0.87, 0.75),
        "flow": (0.82, 0.72),
        "b1": (0.74, 0.51),
        "b4": (0.78, 0.58),
    },
    "waist": {"ours": (0.87, 0.75), "flow": (0.82, 0.72), "b1": (0.74, 0.51), "b4": (0.78, 0.58)},
    "lean": {"ours": (0.67, 0.58), "flow": (0.66, 0.59), "b1": (0.61, 0.46), "b4": (0.67, 0.52)},
    PAYLOAD: {
        "ours": (0.61, 0.55),
        "flow": (0.60, 0.55),
        "b1": (0.43, 0.36),
        "b4": (0.58, 0.46),
    },
}
#: The paper's payload sweep at mild (0.5 / 0.75 / 1.0 kg).
PAPER_SWEEP = {"ours": (0.83, 0.61, 0.46), "b1": (0.72, 0.43, 0.33), "b4": (0.74, 0.58, 0.47)}


def e3_shifts(robot: Robot) -> dict[str, ConstraintSet]:
    """The four strategy-space shifts of the module docstring (the payload is a model change)."""
    q = robot.q_home
    p = np.asarray(q[:3], dtype=float)
    R = pin.Quaternion(np.asarray(q[3:7], dtype=float)).toRotationMatrix()
    w = np.asarray(q[robot.index.waist_q], dtype=float)
    lean_home = math.degrees(math.atan2(R[0, 2], R[2, 2]))
    half = math.radians(10.0)
    keepout = PelvisKeepOutBox(
        center_m=(float(p[0] + 0.04 + 0.05), float(p[1]), float(p[2])), size_m=(0.10, 1.0, 1.0)
    )
    waist = WaistRange(
        lo_rad=tuple(float(x - half) for x in w), hi_rad=tuple(float(x + half) for x in w)
    )
    return {
        "torso": ConstraintSet(constraints=(TorsoObstacle(z_max_m=float(p[2] + 0.005)),)),
        "keepout": ConstraintSet(constraints=(keepout,)),
        "waist": ConstraintSet(constraints=(waist,)),
        "lean": ConstraintSet(constraints=(ForbiddenLean(max_deg=lean_home + 5.0),)),
    }


def shift_binding(
    robot: Robot, data: str | os.PathLike[str], episodes: list[int], tolerance: str = "mild"
) -> dict[str, Any]:
    """Per shift: the mean share of an episode's valid oracle strategies (their executed
    motion, at 50 ms) that violate it, and the episodes left with at least one that does not."""
    from ambit_lab.control.tolerance import tolerance_column
    from ambit_lab.oracle.dataset import done_episodes, read_episode

    files = done_episodes(Path(data))
    col = tolerance_column(tolerance)
    shifts = e3_shifts(robot)
    removed: dict[str, list[float]] = {k: [] for k in shifts}
    solvable = dict.fromkeys(shifts, 0)
    for e in episodes:
        ep = read_episode(files[e])
        valid = np.flatnonzero(ep.valid[:, col])
        for name, cs in shifts.items():
            ok = 0
            for c in valid:
                q = ep.exec_q[c]
                ok += trajectory_violation(q[np.isfinite(q[:, 0])], robot, cs) <= 0.0
            removed[name].append(1.0 - ok / max(len(valid), 1))
            solvable[name] += int(ok > 0)
    return {
        name: {
            "removed_share_mean": float(np.mean(removed[name])),
            "episodes_still_solvable": solvable[name],
            "episodes": len(episodes),
        }
        for name in shifts
    }


def _spec(method: str, constraints: ConstraintSet | None, payload_kg: float) -> dict[str, Any]:
    c = (constraints or ConstraintSet()).to_dict()
    base: dict[str, Any] = {"constraints": c, "payload_kg": payload_kg}
    if method in ("ours", "flow"):
        return base | PLANNER_SPEC | {"model": "cvae" if method == "ours" else "flow"}
    if method == "ours_bounds":
        return base | PLANNER_SPEC | {"bounds_in_tracker": True}
    return base | {"method": method}


def e3_rows(robot: Robot) -> list[Row]:
    """Shifts x methods, then the payload sweep (0.5 and 1.0 kg; 0.75 is the shift's row)."""
    shifts = e3_shifts(robot)
    rows = []
    for shift, label in SHIFT_LABELS.items():
        for m, mlabel in METHOD_LABELS.items():
            payload = PAYLOAD_KG if shift == PAYLOAD else 0.0
            paper = (
                dict(zip(("mild", "strict"), PAPER[shift][m], strict=True))
                if m in PAPER[shift]
                else {}
            )
            rows.append(
                Row(
                    name=f"{shift}__{m}",
                    label=f"{label}: {mlabel}",
                    spec=_spec(m, shifts.get(shift), payload),
                    paper=paper,
                    group=label,
                )
            )
    for kg in PAYLOAD_SWEEP_KG:
        if kg == PAYLOAD_KG:
            continue
        for m in ("ours", "b1", "b4"):
            rows.append(
                Row(
                    name=f"payload{kg:g}__{m}",
                    label=f"payload {kg:g} kg: {METHOD_LABELS[m]}",
                    spec=_spec(m, None, kg),
                    paper={"mild": PAPER_SWEEP[m][PAYLOAD_SWEEP_KG.index(kg)]},
                    group="payload sweep",
                )
            )
    return rows


def shift_matrix_markdown(result: dict[str, Any]) -> str:
    """Table V's layout: one line per shift, one column per method, mild (strict), ours beside
    the paper's; then the payload sweep and the plan wall time per column."""
    by = {r["name"]: r for r in result["table"]["rows"]}
    methods = [m for m in METHOD_LABELS if any(n.endswith(f"__{m}") for n in by)]
    head = " | ".join(METHOD_LABELS[m] for m in methods)
    lines = [
        "## Table V layout: success at mild [CI] (strict), paper's in brackets",
        "",
        f"| shift | {head} |",
        "|---" * (len(methods) + 1) + "|",
    ]
    for shift, label in SHIFT_LABELS.items():
        cells = []
        for m in methods:
            r = by.get(f"{shift}__{m}")
            if r is None:
                cells.append("--")
                continue
            s = r["success_strict"]["mean"]
            paper = PAPER[shift].get(m)
            cells.append(
                f"{fmt_est(r['success_mild'])} ({'--' if s is None else f'{s:.2f}'})"
                + ("" if paper is None else f" [{paper[0]:.2f} ({paper[1]:.2f})]")
            )
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    lat = []
    for m in methods:
        vals = [
            by[f"{s}__{m}"]["plan_latency_ms_median"]
            for s in SHIFT_LABELS
            if f"{s}__{m}" in by and by[f"{s}__{m}"]["plan_latency_ms_median"] is not None
        ]
        lat.append("--" if not vals else f"{np.median(vals):.0f} ms")
    lines.append("| plan wall time (median) | " + " | ".join(lat) + " |")
    lines += ["", "## Payload sweep: success at mild [CI], paper's in brackets", ""]
    lines += ["| method | 0.5 kg | 0.75 kg | 1.0 kg |", "|---|---|---|---|"]
    for m in ("ours", "b1", "b4"):
        cells = []
        for i, kg in enumerate(PAYLOAD_SWEEP_KG):
            name = f"{PAYLOAD}__{m}" if kg == 0.75 else f"payload{kg:g}__{m}"
            r = by.get(name)
            cells.append(
                "--" if r is None else f"{fmt_est(r['success_mild'])} [{PAPER_SWEEP[m][i]:.2f}]"
            )
        lines.append(f"| {METHOD_LABELS[m]} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def run(
    out: str | os.PathLike[str], cfg: ClosedLoopCfg, *, progress: bool = True, on_done: Any = None
) -> dict[str, Any]:
    """Run (or resume) E3 into ``out``: ``table_e3.json``, ``table_e3.md``, ``fig_e3.html``."""
    from ambit_lab.experiments.figures import shift_figure

    root = Path(out)
    robot = load_robot(cfg.robot)
    rows = select_rows(e3_rows(robot), cfg.rows)
    result = run_closed_loop("e3", root, rows, cfg, progress=progress, on_done=on_done)
    result["shifts"] = {k: v.to_dict() for k, v in e3_shifts(robot).items()}
    data = Path(result.get("heldout_data") or "")
    if data.name and (data / "manifest.json").is_file():
        result["shift_binding"] = shift_binding(robot, data, result["heldout"]["episodes"])
    (root / TABLE_JSON).write_text(json.dumps(result, indent=2) + "\n")
    md = table_markdown(result, title="E3")
    head, _, rest = md.partition("\n## ")
    (root / TABLE_MD).write_text(head + "\n" + shift_matrix_markdown(result) + "\n## " + rest)
    shift_figure(result, SHIFT_LABELS, METHOD_LABELS).write_html(
        root / FIGURE, include_plotlyjs="cdn"
    )
    return result


__all__ = [
    "FIGURE",
    "PAYLOAD_KG",
    "PAYLOAD_SWEEP_KG",
    "TABLE_JSON",
    "TABLE_MD",
    "e3_rows",
    "e3_shifts",
    "run",
    "shift_binding",
    "shift_matrix_markdown",
]
