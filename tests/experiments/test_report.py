"""REPORT.md from result files: figures read from them, "not yet measured" where a file is
missing, and the verdicts follow their stated rules."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from ambit_lab.experiments.report import NOT_YET, build_report
from ambit_lab.provenance import RESULTS


def _est(mean: float, lo: float, hi: float) -> dict:
    return {"mean": mean, "lo": lo, "hi": hi, "n": 40}


def test_report_reads_the_files_and_applies_the_rules(tmp_path: Path) -> None:
    (tmp_path / "e0").mkdir()
    shutil.copy(RESULTS / "e0" / "e0_r1_main.json", tmp_path / "e0")
    text = build_report(tmp_path)
    e0 = json.loads((RESULTS / "e0" / "e0_r1_main.json").read_text())
    assert f"{e0['mild']['unsolvable_share']:.2f}" in text
    assert "**H1** (the valid set is multimodal): holds" in text
    assert f"**H3** (preview helps in closed loop): {NOT_YET}" in text

    def row(name: str, mild: dict, antic: float) -> dict:
        return {
            "name": name,
            "paper": {},
            "success_mild": mild,
            "success_strict": {"mean": 0.5},
            "anticipatory": {"mean": antic},
        }

    (tmp_path / "e4").mkdir()
    table = {
        "episodes": 40,
        "seeds": 1,
        "scale": "small",
        "table": {
            "rows": [
                row("ours", _est(0.85, 0.70, 0.95), 0.6),
                row("b1", _est(0.68, 0.53, 0.80), 0.3),
            ]
        },
    }
    (tmp_path / "e4" / "table_e4.json").write_text(json.dumps(table))
    assert (
        "**H3** (preview lets the planner succeed more and recruit earlier): not shown at "
        "this scale" in build_report(tmp_path)
    )
    rows: list[dict] = table["table"]["rows"]  # type: ignore[index]
    rows[0]["success_mild"] = _est(0.92, 0.85, 0.97)
    (tmp_path / "e4" / "table_e4.json").write_text(json.dumps(table))
    assert "recruit earlier): holds" in build_report(tmp_path)
