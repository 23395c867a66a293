"""E0 (paper Sec. V-A, Fig. 3): the valid strategy set, as one resumable experiment.

``ambit exp run e0 --robot r1|g1 --scale tiny|small|paper --out DIR [--data DATA]``: draws the
robot's main task shard (``DIR/shard``, unless one is there), runs the oracle on the scale's
first episodes (``DIR/oracle``, or an existing data set given as ``--data``; resumable, the
oracle's own runner), then writes ``e0_<robot>_main.json`` (the figures of
:func:`~ambit_lab.experiments.e0_stats.e0_stats`, with provenance), ``table_e0.md`` beside the
paper's figures, and the two figures.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from ambit_lab.control.tolerance import TOLERANCE_NAMES
from ambit_lab.experiments.e0_figures import counts_figure, validity_curves_figure
from ambit_lab.experiments.e0_stats import e0_stats
from ambit_lab.experiments.scale import get_scale
from ambit_lab.oracle.dataset import done_episodes, load_dataset
from ambit_lab.oracle.runner import run_oracle
from ambit_lab.parallel import Executor
from ambit_lab.provenance import write_json_with_provenance
from ambit_lab.tasks import make_shard, read_shard, shard_spec, write_shard

TABLE_MD = "table_e0.md"
#: The paper's E0 (R1; G1 in Sec. V-E where given), at the mild tolerance.
PAPER = {
    "r1": {
        "valid_per_episode_mean": 11.3,
        "unsolvable_share": 0.52,
        "distinct_per_solvable_mean": 9.2,
        "multimodal_share_of_solvable": 0.92,
        "silhouette_k2": 0.33,
        "twonn_dimension": 4.3,
    },
    "g1": {
        "valid_per_episode_mean": 9.5,
        "unsolvable_share": 0.57,
        "distinct_per_solvable_mean": 9.0,
        "multimodal_share_of_solvable": 0.89,
        "twonn_dimension": 4.3,
    },
}
FIGURES = (
    ("valid_per_episode_mean", "valid candidates per episode (of 41)"),
    ("unsolvable_share", "unsolvable share"),
    ("distinct_per_solvable_mean", "distinct strategies per solvable episode"),
    ("multimodal_share_of_solvable", "multimodal share of solvable"),
    ("silhouette_k2", "silhouette at k = 2"),
    ("twonn_dimension", "TwoNN intrinsic dimension"),
)


def _r(x: float | None) -> str:
    return "-" if x is None else f"{x:.2f}"


def table_markdown(summary: dict[str, Any]) -> str:
    """The E0 figures per tolerance, the paper's (mild) beside them."""
    robot = summary["robot"]
    paper = PAPER.get(robot, {})
    lines = [
        f"# E0: the valid strategy set, {robot}, {summary['episodes']} episodes of the main shard",
        "",
        "| figure | " + " | ".join(TOLERANCE_NAMES) + " | paper (mild) |",
        "|---" * (len(TOLERANCE_NAMES) + 2) + "|",
    ]
    for key, label in FIGURES:
        cells = [
            "-" if summary[t][key] is None else f"{summary[t][key]:.3g}" for t in TOLERANCE_NAMES
        ]
        p = paper.get(key)
        lines.append(f"| {label} | " + " | ".join(cells) + f" | {'' if p is None else p} |")
    m = summary["validity_vs_anticipation_margin_strict"]
    lines += [
        "",
        f"Strict validity of early vs late recruiters: {_r(m['early'])} / {_r(m['late'])}; "
        "frozen-body "
        f"t_sat median {summary['t_sat_median_s']} s (paper: 0.71 s).",
        "",
    ]
    return "\n".join(lines)


def run(
    out: str | os.PathLike[str],
    *,
    robot: str = "r1",
    scale: str = "small",
    data: str | os.PathLike[str] | None = None,
    episodes: int | None = None,
    workers: int = 1,
    executor: Executor = "local",
    progress: bool = True,
) -> dict[str, Any]:
    """Run (or resume) E0 into ``out`` and return its summary (module docstring)."""
    root = Path(out)
    root.mkdir(parents=True, exist_ok=True)
    n = episodes if episodes is not None else get_scale(scale).e0_episodes
    if data is None:
        shard_dir = root / "shard"
        if not (shard_dir / "shard.json").is_file():
            spec = shard_spec("main")
            write_shard(make_shard(robot, spec.cfg, 0, spec.count), shard_dir)
        shard = read_shard(shard_dir)
        data = root / "oracle"
        run_oracle(
            shard,
            data,
            episodes=list(range(min(n, shard.count))),
            executor=executor,
            workers=workers,
            progress=progress,
        )
    have = sorted(done_episodes(Path(data)))[:n]
    manifest, eps = load_dataset(Path(data))
    chosen = [eps[e] for e in have]
    summary = {"dataset": str(data), "robot": manifest["robot"], **e0_stats(chosen)}
    summary["paper"] = PAPER.get(manifest["robot"], {})
    write_json_with_provenance(root / f"e0_{manifest['robot']}_main.json", summary, scale=scale)
    (root / TABLE_MD).write_text(table_markdown(summary))
    validity_curves_figure(summary).write_html(root / "e0_validity.html", include_plotlyjs="cdn")
    counts_figure(chosen).write_html(root / "e0_counts.html", include_plotlyjs="cdn")
    return summary


__all__ = ["PAPER", "TABLE_MD", "run", "table_markdown"]
