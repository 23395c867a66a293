"""The load check's bar on the times until each answer was on its user's socket
(``benchmarks/bench_app_load.py``: pure arithmetic on the users' times)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import pytest

sys.path.insert(0, str(Path(__file__).parents[1] / "benchmarks"))
from bench_app_load import _bar, _on_socket_bar, _ratios, _stamped, _timed_keys


def _times(shown: list[float], on_socket: list[float]) -> dict[str, Any]:
    return {
        "add_box": shown,
        "add_box_on_socket": on_socket,
        "edit_box": shown,
        "edit_box_on_socket": on_socket,
    }


def test_the_bar_on_the_socket_leaves_out_the_users_own_wait() -> None:
    single = _times([3.0, 3.0, 3.0], [2.0, 2.0, 2.0])
    # tab 1: shown late by its own process (7 ms shown, 2.5 on the socket); tab 2: the server
    loaded = [_times([3.0, 7.0], [2.0, 2.5]), _times([3.0, 5.5], [2.0, 4.5])]
    bar = _on_socket_bar(single, loaded)
    assert bar["single_tab_ms_median"] == {"add_box": 2.0, "edit_box": 2.0}
    assert bar["single_tab_edits"] == 6 and bar["edits_under_load"] == 8
    assert bar["edits_within_2x_single"] == 6  # the two 4.5 ms answers miss 4.0
    assert bar["worst_ratio"] == pytest.approx(2.25)
    assert not bar["bar_every_edit_within_2x"]
    assert bar["single_tab_edits_within_2x_median"] == 6
    assert bar["user_process_ms"]["single_median"] == pytest.approx(1.0)
    assert bar["user_process_ms"]["load_max"] == pytest.approx(4.5)


def test_the_bar_until_shown_counts_the_users_own_wait() -> None:
    single = _times([3.0, 3.0, 3.0], [2.0, 2.0, 2.0])
    loaded = [_times([3.0, 7.0], [2.0, 2.5]), _times([3.0, 5.5], [2.0, 4.5])]
    bar = _bar(single, loaded)
    assert bar["single_tab_ms_median"] == {"add_box": 3.0, "edit_box": 3.0}
    assert bar["edits_within_2x_single"] == 6  # the two 7 ms answers miss 6.0
    assert bar["worst_ratio"] == pytest.approx(7.0 / 3.0)
    assert not bar["bar_every_edit_within_2x"]


def test_an_interleaved_run_holds_each_edit_to_its_own_base() -> None:
    res = {"add_box_on_socket": [3.0, 3.0], "base_ms": {"add_box_on_socket": [1.0, 3.0]}}
    assert _ratios(res, "add_box_on_socket", 2.0) == [3.0, 1.0]
    assert _ratios({"add_box": [3.0]}, "add_box", 2.0) == [1.5]


def test_without_the_kernels_stamps_only_the_shown_times_count() -> None:
    stamped = _times([3.0], [2.0])
    assert _stamped(stamped) and len(_timed_keys(stamped)) == 4
    unstamped = _times([3.0], [None])  # type: ignore[list-item]
    assert not _stamped(unstamped) and _timed_keys(unstamped) == ["add_box", "edit_box"]
    assert not _stamped({"add_box": [3.0], "edit_box": [3.0]})
