"""E0 statistics over the shipped demo dataset (k-means and silhouette from scikit-learn)."""

from __future__ import annotations

from ambit_lab.experiments.e0_stats import e0_stats
from ambit_lab.oracle.dataset import load_dataset
from ambit_lab.provenance import REPO


def test_e0_stats_on_the_demo_dataset() -> None:
    """Every tolerance gets its figures; the k = 2 silhouette lies in [-1, 1] and is the same
    for the same seed."""
    _, episodes = load_dataset(REPO / "data" / "r1_demo")
    stats = e0_stats(list(episodes.values()))
    again = e0_stats(list(episodes.values()))
    for tol in ("strict", "mild", "loose"):
        sil = stats[tol]["silhouette_k2"]
        assert sil is not None and -1.0 <= sil <= 1.0
        assert sil == again[tol]["silhouette_k2"]
        assert stats[tol]["twonn_dimension"] is not None
    assert stats["episodes"] == len(episodes)
