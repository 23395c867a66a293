"""The closed-loop table (E4, E3): every row's figures
(:func:`~ambit_lab.experiments.closed_loop_stats.row_stats`), paired counts against a
reference row, per task family and per tercile of frozen-body error growth, and its Markdown.
"""

from __future__ import annotations

from typing import Any

from ambit_lab.experiments.closed_loop import Row
from ambit_lab.experiments.closed_loop_stats import (
    by_group,
    fmt_est,
    paired_counts,
    per_episode,
    row_stats,
    tercile_edges,
    tercile_of,
)


def _reference_of(
    name: str, reference: str | None, results: dict[str, list[dict[str, Any]]]
) -> str | None:
    if reference is None:
        return None
    prefix, sep, _ = name.partition("__")
    ref = f"{prefix}__{reference}" if sep and f"{prefix}__{reference}" in results else reference
    return ref if ref in results and ref != name else None


def closed_loop_table(
    rows: list[Row],
    results: dict[str, list[dict[str, Any]]],
    *,
    reference: str | None,
    n_resamples: int,
) -> dict[str, Any]:
    """Every row's figures, paired counts against a reference row, per family and per tercile.

    A row ``<prefix>__<method>`` (E3: ``<shift>__<method>``) pairs with ``<prefix>__<reference>``
    when there is one, any other row with ``reference``; the key is ``paired_vs_reference``."""
    any_rows = next(iter(results.values()))
    growth = per_episode(any_rows, "frozen_growth_m_per_s")
    edges = tercile_edges(growth) if len(growth) >= 3 else None
    families = {int(r["episode"]): r["family"] for rs in results.values() for r in rs}
    terc = {e: tercile_of(g, edges) for e, g in growth.items()} if edges else {}
    out_rows = []
    for row in rows:
        rs = results[row.name]
        st = row_stats(rs, n_resamples=n_resamples)
        ref = _reference_of(row.name, reference, results)
        if ref is not None:
            st["paired_vs_reference"] = {"row": ref} | {
                tol: paired_counts(rs, results[ref], tol) for tol in ("mild", "strict")
            }
        st["by_family"] = by_group(rs, families, n_resamples=n_resamples)
        if terc:
            st["by_growth_tercile"] = by_group(rs, terc, n_resamples=n_resamples)
        out_rows.append(
            {
                "name": row.name,
                "label": row.label,
                "group": row.group,
                "spec": row.spec,
                "paper": row.paper,
                **st,
            }
        )
    return {
        "rows": out_rows,
        "reference": reference,
        "growth_tercile_edges_m_per_s": edges,
    }


def _pct(d: dict[str, Any]) -> str:
    return "--" if d.get("mean") is None else f"{100 * d['mean']:.0f}%"


def _paper_cell(p: dict[str, Any], key: str, fmt: str) -> str:
    v = p.get(key)
    return "" if v is None else fmt.format(v)


def table_markdown(result: dict[str, Any], title: str = "E4") -> str:
    """The table as Markdown: ours beside the paper's figures, then the paired counts, the
    failure breakdown and the per-family success."""
    t = result["table"]
    ref = t["reference"]
    lines = [
        f"# {title}: closed loop on {result['episodes']} held-out solvable episodes x "
        f"{result['seeds']} seed(s), {result['robot']}, scale {result['scale']}",
        "",
        "Success = valid at the tolerance (mild 3 cm / 15 deg, strict 2 cm / 10 deg) and the "
        "shift satisfied; 95% bootstrap CI over episodes. anticip. = share of runs that "
        "recruit before the frozen body saturates; bnd. err = mean hand error within 0.25 s "
        "of t_sat; sw. / fb. = switches / fallbacks per episode; plan = median plan latency.",
        "",
        "| method | mild [CI] | strict [CI] | anticip. | bnd. err | sw. | fb. | plan ms | "
        "paper mild / strict / anticip. / bnd. / sw. |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    group = None
    for r in t["rows"]:
        if r["group"] != group and r["group"] != "main":
            lines.append(f"| *{r['group']}* | | | | | | | | |")
        group = r["group"]
        p = r["paper"]
        paper = " / ".join(
            x
            for x in (
                _paper_cell(p, "mild", "{:.2f}"),
                _paper_cell(p, "strict", "{:.2f}"),
                _paper_cell(p, "anticipatory", "{:.0%}"),
                _paper_cell(p, "boundary_err_cm", "{:.2f} cm"),
                _paper_cell(p, "switches", "{:.1f}"),
            )
            if x
        )
        lat = r["plan_latency_ms_median"]
        b = r["boundary_err_m"]["mean"]
        bnd = "--" if b is None else f"{100 * b:.2f} cm"
        plan = "--" if lat is None else f"{lat:.0f}"
        lines.append(
            f"| {r['label']} | {fmt_est(r['success_mild'])} | {fmt_est(r['success_strict'])} | "
            f"{_pct(r['anticipatory'])} | "
            f"{bnd} | {fmt_est(r['switches'], 1)} | {fmt_est(r['fallbacks'], 1)} | "
            f"{plan} | {paper} |"
        )
    if ref:
        lines += ["", f"## Paired per episode-run against {ref} (wins / losses / pairs)", ""]
        lines += ["| method | mild | strict |", "|---|---|---|"]
        for r in t["rows"]:
            pc = r.get("paired_vs_reference")
            if pc:
                cells = [
                    f"{pc[x]['wins']} / {pc[x]['losses']} / {pc[x]['pairs']}"
                    for x in ("mild", "strict")
                ]
                lines.append(f"| {r['label']} | {cells[0]} | {cells[1]} |")
    lines += ["", "## First failure at mild (episode-runs)", ""]
    lines += ["| method | failures |", "|---|---|"]
    for r in t["rows"]:
        f = r["failures_mild"]
        cell = ", ".join(f"{k} {v}" for k, v in f.items()) or "none"
        lines.append(f"| {r['label']} | {cell} (fell in {100 * r['fell_share']:.0f}% of runs) |")
    fams = sorted({f for r in t["rows"] for f in r["by_family"]})
    if fams:
        lines += ["", "## Success at mild per task family", ""]
        lines += ["| method | " + " | ".join(fams) + " |", "|---" * (len(fams) + 1) + "|"]
        for r in t["rows"]:
            cells = [
                fmt_est(r["by_family"][f]["success_mild"]) if f in r["by_family"] else "--"
                for f in fams
            ]
            lines.append(f"| {r['label']} | " + " | ".join(cells) + " |")
    if t.get("growth_tercile_edges_m_per_s"):
        lo, hi = t["growth_tercile_edges_m_per_s"]
        lines += [
            "",
            f"## Terciles of frozen-body error growth after t_sat (edges {lo:.3f}, {hi:.3f} "
            "m/s): success at mild / anticipatory share",
            "",
            "| method | low | middle | high |",
            "|---|---|---|---|",
        ]
        for r in t["rows"]:
            tt = r.get("by_growth_tercile", {})
            cells = [
                f"{fmt_est(tt[k]['success_mild'])} / {_pct(tt[k]['anticipatory'])}"
                if k in tt
                else "--"
                for k in ("0", "1", "2")
            ]
            lines.append(f"| {r['label']} | " + " | ".join(cells) + " |")
    prov = result["provenance"]
    lines += [
        "",
        f"Command: `{prov['command']}`; git {prov['git_revision']}"
        f"{' (dirty)' if prov.get('git_dirty') else ''}; {result['timing']['runs_total']} "
        f"episode-runs, {result['timing']['s_per_run'] or 0:.2f} s per run this session.",
        "",
    ]
    return "\n".join(lines)


__all__ = ["closed_loop_table", "table_markdown"]
