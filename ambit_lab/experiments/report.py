"""``results/REPORT.md``: every headline figure of the paper beside ours, read from the
committed results (each with its CI, scale and the file that holds its command and git
revision), and a verdict per claim H1-H4 by a rule stated in the report. A figure whose result
file is missing reads "not yet measured". ``ambit exp report [--results DIR] [--out FILE]``;
the discussion paragraphs come from ``results/report_notes.md`` (hand-written, included
verbatim).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ambit_lab.experiments.closed_loop_stats import fmt_est
from ambit_lab.experiments.e0 import FIGURES as E0_FIGURES
from ambit_lab.experiments.e0 import PAPER as E0_PAPER
from ambit_lab.experiments.e3 import PAPER as E3_PAPER
from ambit_lab.experiments.e4 import PAPER_G1_PAIRED, e4_rows

NOT_YET = "not yet measured"
METHODS3 = ("ours", "b1", "b4")  # the E3 columns the paper reports


def _load(path: Path) -> dict[str, Any] | None:
    return json.loads(path.read_text()) if path.is_file() else None


def _num(x: Any, digits: int = 2) -> str:
    return NOT_YET if x is None else (f"{x:.{digits}f}" if isinstance(x, float) else str(x))


def _rows_by_name(table: dict[str, Any] | None) -> dict[str, dict[str, Any]]:
    return {} if table is None else {r["name"]: r for r in table["table"]["rows"]}


def _scale(d: dict[str, Any] | None) -> str:
    if d is None:
        return ""
    if "scale" in d and isinstance(d["scale"], str):
        return d["scale"]
    return str(d.get("config", {}).get("scale", d.get("provenance", {}).get("scale", {})))


class _Table:
    def __init__(self, title: str, source: str) -> None:
        self.lines = [
            f"### {title}",
            "",
            f"Source: `{source}`",
            "",
            "| figure | ours | paper |",
            "|---|---|---|",
        ]

    def add(self, figure: str, ours: str, paper: str) -> None:
        self.lines.append(f"| {figure} | {ours} | {paper} |")

    def text(self) -> str:
        return "\n".join(self.lines) + "\n"


def _e0(res: Path, robot: str, sub: str) -> tuple[str, dict[str, Any] | None]:
    path = res / sub / f"e0_{robot}_main.json"
    d = _load(path)
    t = _Table(f"E0, {robot.upper()}: the valid strategy set (mild)", str(path))
    paper = E0_PAPER.get(robot, {})
    for k, label in E0_FIGURES:
        p = paper.get(k)
        t.add(label, NOT_YET if d is None else _num(d["mild"][k]), "" if p is None else str(p))
    if d is not None:
        t.add("episodes", str(d["episodes"]), "3000")
    return t.text(), d


def _e1e2(res: Path) -> tuple[str, dict[str, Any] | None]:
    path = res / "e1e2" / "table_e1e2.json"
    d = _load(path)
    t = _Table("E1/E2, R1: precision and coverage (main set; mild unless said)", str(path))
    main = (d or {}).get("sets", {}).get("main", {}).get("models", {})

    def m(name: str, f: Callable[[dict[str, Any]], Any]) -> str:
        return fmt_est(f(main[name])) if name in main else NOT_YET

    t.add(
        "regressor precision", m("regressor", lambda x: x["precision"]["mild"]), "0.35 [0.28, 0.42]"
    )
    t.add("CVAE precision", m("cvae", lambda x: x["precision"]["mild"]), "0.52 [0.46, 0.57]")
    t.add("flow precision", m("flow", lambda x: x["precision"]["mild"]), "0.34 [0.30, 0.39]")
    t.add("flow matching precision", m("fm", lambda x: x["precision"]["mild"]), "(not in paper)")
    t.add(
        "CVAE P(>=1 valid of 16)",
        m("cvae", lambda x: x["p_at_least_one_valid"]["mild"]),
        "0.82 [0.76, 0.87]",
    )
    t.add(
        "coverage regressor / CVAE / flow",
        " / ".join(m(n, lambda x: x["coverage"]) for n in ("regressor", "cvae", "flow")),
        "0.20 / 0.46 / 0.43",
    )
    t.add(
        "MMD^2 CVAE / flow",
        " / ".join(m(n, lambda x: x["mmd2"]) for n in ("cvae", "flow")),
        "0.11 / 0.08",
    )
    narrow = (d or {}).get("sets", {}).get("narrow", {}).get("models", {})
    if "cvae" in narrow:
        t.add(
            "narrow shard: CVAE precision / P(>=1)",
            f"{fmt_est(narrow['cvae']['precision']['mild'])} / "
            f"{fmt_est(narrow['cvae']['p_at_least_one_valid']['mild'])}",
            "0.60 / 0.85",
        )
    return t.text(), d


def _e4(res: Path, robot: str, sub: str) -> tuple[str, dict[str, Any] | None]:
    path = res / sub / "table_e4.json"
    d = _load(path)
    rows = _rows_by_name(d)
    n = "" if d is None else f", {d['episodes']} episodes x {d['seeds']} seed(s), {d['scale']}"
    t = _Table(f"E4, {robot.upper()}: closed loop{n}", str(path))
    papers = {row.name: row.paper for row in e4_rows(robot=robot)}
    for name, label in (
        ("ours", "ours (soft) + fallback"),
        ("b1", "B1 reactive QP"),
        ("nopreview_soft", "no-preview (soft)"),
        ("ours_hard", "ours (hard)"),
        ("b3", "B3 per-pose"),
        ("ours_single", "single plan at t = 0"),
    ):
        r = rows.get(name)
        if r is None and d is not None and name not in (d.get("config", {}).get("rows") or [name]):
            continue  # a run of chosen rows (e.g. the three-seed headline rows)
        p = papers.get(name, {}) if r else {}
        ours = (
            NOT_YET
            if r is None
            else (f"{fmt_est(r['success_mild'])} / {_num(r['success_strict']['mean'])}")
        )
        paper = f"{p.get('mild', '')} / {p.get('strict', '')}" if p else ""
        t.add(f"{label}: success mild [CI] / strict", ours, paper)
    for name, label in (("ours", "ours"), ("b1", "B1")):
        r = rows.get(name)
        a = None if r is None else r["anticipatory"]["mean"]
        t.add(
            f"{label}: anticipatory share",
            NOT_YET if a is None else f"{100 * a:.0f}%",
            f"{papers[name]['anticipatory']:.0%}",
        )
    r = rows.get("ours")
    if r and "paired_vs_reference" in r:
        pc = r["paired_vs_reference"]
        t.add(
            "ours vs B1, paired wins / losses (mild; strict)",
            f"{pc['mild']['wins']} / {pc['mild']['losses']}; "
            f"{pc['strict']['wins']} / {pc['strict']['losses']}",
            PAPER_G1_PAIRED if robot == "g1" else "69 / 20; 127 / 18",
        )
    return t.text(), d


#: Paper Sec. V-E: the G1 under the five shifts (Table V's order), mild, ours / B1 / B4.
PAPER_G1_E3: dict[str, tuple[float, float, float]] = {
    "torso": (0.90, 0.53, 0.65),
    "keepout": (0.90, 0.53, 0.65),
    "waist": (0.90, 0.53, 0.63),
    "lean": (0.78, 0.50, 0.58),
    "payload": (0.77, 0.39, 0.54),
}


def _e3(res: Path, robot: str, sub: str) -> tuple[str, dict[str, Any] | None]:
    path = res / sub / "table_e3.json"
    d = _load(path)
    rows = _rows_by_name(d)
    n = "" if d is None else f", {d['episodes']} episodes x {d['seeds']} seed(s), {d['scale']}"
    paper_cols = "ours (CVAE) / B1 / B4" if robot == "g1" else "the first four"
    t = _Table(
        f"E3, {robot.upper()}: success at mild under the five shifts, ours (CVAE) / ours (flow) / "
        f"B1 / B4 / ours + bounds in tracker (paper: {paper_cols}){n}",
        str(path),
    )
    for shift, paper in E3_PAPER.items():
        vals = (
            PAPER_G1_E3[shift]
            if robot == "g1"
            else tuple(paper[m][0] for m in ("ours", "flow", "b1", "b4"))
        )
        cells = [rows.get(f"{shift}__{m}") for m in ("ours", "flow", "b1", "b4", "ours_bounds")]
        ours = " / ".join(NOT_YET if c is None else _num(c["success_mild"]["mean"]) for c in cells)
        t.add(shift, ours, " / ".join(f"{v:.2f}" for v in vals))
    return t.text(), d


def _e5(res: Path) -> tuple[str, dict[str, Any] | None]:
    path = res / "e5" / "summary.json"
    d = _load(path)
    t = _Table("E5 (SIMULATED supported robot, mismatched model): hardware execution", str(path))
    if d is None:
        t.add("hand error median [mm]", NOT_YET, "10.6")
        return t.text(), d
    for variant, label in (("mismatch", "mismatched robot"), ("nominal", "nominal robot")):
        v = d["robots"].get(variant)
        if not v:
            continue
        lo, hi = v["hand_err_median_mm_range"]
        r0, r1 = v["ff_median_ratio_range"]
        t.add(f"{label}: hand error median [mm] (range over files)", f"{lo:.1f}-{hi:.1f}", "10.6")
        t.add(f"{label}: gravity feed-forward, arm error ratio", f"x{r0:.2f}-x{r1:.2f}", "x0.55")
    return t.text(), d


def _verdicts(e0: Any, e1e2: Any, e4: Any, e3: Any) -> list[str]:
    out = []
    if e0 is None:
        out.append(f"- **H1** (the valid set is multimodal): {NOT_YET}.")
    else:
        mm, dist = (
            e0["mild"]["multimodal_share_of_solvable"],
            e0["mild"]["distinct_per_solvable_mean"],
        )
        ok = mm >= 0.5 and dist >= 2
        out.append(
            f"- **H1** (the valid set is multimodal): {'holds' if ok else 'does not hold'} by the "
            f"rule *most solvable episodes have >= 2 distinct strategies*: multimodal share "
            f"{mm:.2f}, {dist:.1f} distinct per solvable episode (mild)."
        )
    main = (e1e2 or {}).get("sets", {}).get("main", {}).get("models", {})
    if "cvae" in main and "regressor" in main:
        c, r = main["cvae"]["precision"]["mild"], main["regressor"]["precision"]["mild"]
        sep = c["lo"] is not None and r["hi"] is not None and c["lo"] > r["hi"]
        verdict = (
            "holds"
            if sep
            else ("not shown at this scale" if c["mean"] > r["mean"] else "does not hold")
        )
        out.append(
            f"- **H2** (regression mode-averages): {verdict} by the rule *the CVAE's precision "
            f"CI at mild lies above the regressor's*: CVAE {fmt_est(c)}, regressor {fmt_est(r)}."
        )
    else:
        out.append(f"- **H2** (regression mode-averages): {NOT_YET}.")
    rows = _rows_by_name(e4)
    if "ours" in rows and "b1" in rows:
        o, b = rows["ours"]["success_mild"], rows["b1"]["success_mild"]
        sep = o["lo"] is not None and b["hi"] is not None and o["lo"] > b["hi"]
        ao, ab = rows["ours"]["anticipatory"]["mean"], rows["b1"]["anticipatory"]["mean"]
        verdict = (
            "holds"
            if sep and (ao or 0) > (ab or 0)
            else ("not shown at this scale" if o["mean"] > b["mean"] else "does not hold")
        )
        out.append(
            f"- **H3** (preview lets the planner succeed more and recruit earlier): {verdict} by "
            "the rule *ours' mild CI lies above B1's and ours anticipates more often*: ours "
            f"{fmt_est(o)}, B1 {fmt_est(b)}; anticipatory {_pct(ao)} vs {_pct(ab)}."
        )
    else:
        out.append(f"- **H3** (preview helps in closed loop): {NOT_YET}.")
    out += _h4_line(e3, "")
    return out


def _h4_line(e3: dict[str, Any] | None, robot: str) -> list[str]:
    """H4's verdict line (``robot``: a prefix naming the robot, "" for the R1's headline)."""
    rows3 = _rows_by_name(e3)
    shifts = tuple(E3_PAPER)
    parts = []
    for method, label in (
        ("ours", "ours (selection alone, as the paper)"),
        ("ours_bounds", "ours + the shift's bounds in the tracker"),
    ):
        pairs = [(rows3.get(f"{s}__{method}"), rows3.get(f"{s}__b1")) for s in shifts]
        full = [(a, b) for a, b in pairs if a is not None and b is not None]
        if len(full) == len(shifts):
            wins = sum(a["success_mild"]["mean"] >= b["success_mild"]["mean"] for a, b in full)
            parts.append((label, wins))
    name = f"**H4, {robot}**" if robot else "**H4**"
    if not parts:
        return [f"- {name} (zero-shot constraint shift): {NOT_YET}."]
    verdict = "holds" if parts[0][1] == len(shifts) else "does not hold on every shift"
    detail = "; ".join(f"{lab}: {w} of 5" for lab, w in parts)
    return [
        f"- {name} (constraints unseen in training are honoured by selection): {verdict} by "
        f"the rule *ours is at least B1 on all five shifts at mild*: {detail}."
    ]


def _pct(x: float | None) -> str:
    return "--" if x is None else f"{100 * x:.0f}%"


def build_report(results: Path) -> str:
    """The report's Markdown from the result files under ``results``."""
    parts = [
        "# REPORT: the paper's tables, re-measured by ambit-lab",
        "",
        "Every number below is read from a result file of this repository (named under "
        "each table; each holds the command, scale, seed and git revision that made it). "
        "Ours were measured on a 2-core CPU machine at the `small` scale unless a table "
        "says otherwise; the paper's at its own sizes (e.g. 160 held-out episodes x 3 "
        "seeds). Made by `ambit exp report`.",
        "",
    ]
    e0_text, e0 = _e0(results, "r1", "e0")
    e1_text, e1e2 = _e1e2(results)
    e4_text, e4 = _e4(results, "r1", "e4")
    e4_seeds, _ = _e4(results, "r1", "e4/seeds3")
    e3_text, e3 = _e3(results, "r1", "e3")
    e5_text, _ = _e5(results)
    g1_e0, _ = _e0(results, "g1", "g1")
    g1_e4, _ = _e4(results, "g1", "g1")
    g1_e3, g1_e3_d = _e3(results, "g1", "g1/e3")
    parts += ["## Claims", "", *_verdicts(e0, e1e2, e4, e3), ""]
    notes = results / "report_notes.md"
    if notes.is_file():
        parts += [notes.read_text().rstrip(), ""]
    parts += [
        "## Tables",
        "",
        e0_text,
        e1_text,
        e4_text,
        e4_seeds,
        e3_text,
        e5_text,
        "## G1",
        "",
        g1_e0,
        g1_e4,
        g1_e3,
        *_h4_line(g1_e3_d, "G1"),
    ]
    return "\n".join(parts) + "\n"


__all__ = ["build_report"]
