"""The closed-loop runner of E4/E3: paired counts, the failure breakdown, terciles, the
held-out file, resume, and a shift that the executed trajectory violates."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ambit_lab.experiments.closed_loop import Row, RunJob, episode_run_metrics, plan_runs
from ambit_lab.experiments.closed_loop_run import ClosedLoopCfg, run_closed_loop
from ambit_lab.experiments.closed_loop_stats import (
    anticipatory,
    failure_breakdown,
    paired_counts,
    per_episode,
    tercile_edges,
    tercile_of,
)
from ambit_lab.experiments.exceptions import ExperimentInputError, ResumeMismatchError
from ambit_lab.experiments.heldout import default_heldout, load_heldout
from ambit_lab.model import load_robot
from ambit_lab.planner.constraints import ConstraintSet, PelvisKeepOutBox

EASY = 11  # a held-out R1 episode on which B1 is valid at the loose tolerance


def _run(ep: int, rep: int, mild: bool, strict: bool = False, **kw: object) -> dict:
    return {"episode": ep, "replicate": rep, "success_mild": mild, "success_strict": strict} | kw


def test_paired_counts_on_a_built_case() -> None:
    ours = [
        _run(0, 0, True),
        _run(0, 1, True),
        _run(1, 0, False),
        _run(1, 1, True),
        _run(2, 0, True),
    ]
    ref = [
        _run(0, 0, False),
        _run(0, 1, True),
        _run(1, 0, True),
        _run(1, 1, True),
        _run(2, 0, True),
    ]
    assert paired_counts(ours, ref, "mild") == {"wins": 1, "losses": 1, "pairs": 5}
    # a deterministic reference (replicate 0 only) stands for every replicate of its episode
    det = [_run(0, 0, False), _run(1, 0, True), _run(2, 0, False)]
    assert paired_counts(ours, det, "mild") == {"wins": 3, "losses": 1, "pairs": 5}


def test_failure_breakdown_counts_first_failures_in_a_fixed_order() -> None:
    rs: list[dict[str, Any]] = [
        {"first_failure_mild": "no_fall"},
        {"first_failure_mild": "hands_within_tolerance"},
        {"first_failure_mild": "no_fall"},
        {"first_failure_mild": "constraint"},
        {"first_failure_mild": None},
    ]
    got = failure_breakdown(rs, "mild")
    assert got == {"hands_within_tolerance": 1, "no_fall": 2, "constraint": 1}
    assert list(got) == ["hands_within_tolerance", "no_fall", "constraint"]


def test_anticipatory_is_undefined_without_saturation_or_recruitment() -> None:
    assert anticipatory({"t_sat_s": 1.0, "t_rec_s": 0.6, "anticipation_margin_s": 0.4}) == 1.0
    assert anticipatory({"t_sat_s": 1.0, "t_rec_s": 1.3, "anticipation_margin_s": -0.3}) == 0.0
    assert np.isnan(anticipatory({"t_sat_s": None, "t_rec_s": 1.0, "anticipation_margin_s": 1}))
    assert np.isnan(anticipatory({"t_sat_s": 1.0, "t_rec_s": None, "anticipation_margin_s": 1}))


def test_terciles_split_episodes_by_growth_and_replicates_are_averaged() -> None:
    rs = [{"episode": e, "g": float(e)} for e in range(9)] + [{"episode": 0, "g": 2.0}]
    growth = per_episode(rs, "g")
    assert growth[0] == 1.0  # (0 + 2) / 2
    edges = tercile_edges(growth)
    groups = [tercile_of(g, edges) for g in growth.values()]
    assert sorted(groups) == [0, 0, 0, 1, 1, 1, 2, 2, 2]


def test_shipped_heldout_set_is_solvable_test_split_with_tasks() -> None:
    h = load_heldout(default_heldout("r1"), "r1")
    d = json.loads(default_heldout("r1").read_text())
    assert set(h.test) <= set(d["split"]["test"])
    assert not set(h.tuning) & set(d["split"]["test"])  # tuning comes from validation
    assert all(h.info[e]["n_valid"] >= 1 for e in h.test)
    assert h.task(h.test[0]).duration_s > 0
    with pytest.raises(ExperimentInputError, match="not 'g1'"):
        load_heldout(default_heldout("r1"), "g1")


@pytest.fixture(scope="module")
def robot():
    return load_robot("r1")


def _job(robot, spec: dict, episode: int = EASY) -> RunJob:
    h = load_heldout(default_heldout("r1"), "r1")
    rows = [Row(name="x", label="x", spec=spec)]
    (job,) = plan_runs("t", Path("/nonexistent"), rows, h, [episode], seeds=1, models={})
    return job


def test_a_shift_the_executed_trajectory_violates_is_a_failure(robot) -> None:
    """B1 on an episode it solves at loose; with a keep-out box around the home pelvis (B1
    cannot express it as a bound when its reference is inside) it runs the same motion, and the
    run is counted a failure, first failure "constraint"."""
    free = episode_run_metrics(_job(robot, {"method": "b1"}))
    assert free["success_loose"] and free["constraints_satisfied"]
    p = robot.q_home[:3]
    box = ConstraintSet(constraints=(PelvisKeepOutBox(center_m=tuple(p), size_m=(0.3, 0.3, 0.3)),))
    shifted = episode_run_metrics(_job(robot, {"method": "b1", "constraints": box.to_dict()}))
    assert not shifted["constraints_satisfied"] and shifted["constraint_violation"] > 0
    assert not any(shifted[f"success_{t}"] for t in ("strict", "mild", "loose"))
    assert shifted["first_failure_loose"] == "constraint"


ROWS = [
    Row(name="b1", label="B1", spec={"method": "b1"}),
    Row(
        name="ours_single",
        label="ours single",
        spec={"method": "ambit", "model": "cvae", "k": 4, "replan_s": None},
    ),
]


def _strip(result: dict) -> dict:
    t = json.loads(json.dumps(result["table"]))
    for r in t["rows"]:
        r.pop("wall_s_median")
        r.pop("plan_latency_ms_median")
    return t


def test_interrupted_and_resumed_run_gives_the_same_table(tmp_path: Path) -> None:
    from ambit_lab.experiments.closed_loop_run import shipped_models

    assert "cvae" in shipped_models("r1")
    cfg = ClosedLoopCfg(scale="tiny", episodes=2, seeds=1)
    whole = run_closed_loop("t", tmp_path / "whole", ROWS, cfg, progress=False)

    class StopError(Exception):
        pass

    done: list[RunJob] = []

    def stop_after_two(job: RunJob) -> None:
        done.append(job)
        if len(done) == 2:
            raise StopError

    with pytest.raises(StopError):
        run_closed_loop("t", tmp_path / "cut", ROWS, cfg, progress=False, on_done=stop_after_two)
    assert len(list((tmp_path / "cut" / "runs").glob("*/*.json"))) == 2
    resumed = run_closed_loop("t", tmp_path / "cut", ROWS, cfg, progress=False)
    assert resumed["timing"]["runs_this_session"] == 2  # nothing redone, nothing doubled
    assert len(list((tmp_path / "cut" / "runs").glob("*/*.json"))) == 4
    assert _strip(resumed) == _strip(whole)
    other = ClosedLoopCfg(scale="tiny", episodes=2, seeds=1, seed=7)
    with pytest.raises(ResumeMismatchError):
        run_closed_loop("t", tmp_path / "cut", ROWS, other, progress=False)


def test_a_run_on_a_new_machine_resumes_from_its_committed_export(tmp_path: Path) -> None:
    """With its runs/ folder gone, a run given the runs.jsonl it exported runs nothing again
    and writes the same table; extended by one episode, it runs only that episode's jobs; an
    export made with another base seed matches no job (its keys differ), so all run."""
    from dataclasses import replace

    cfg = ClosedLoopCfg(scale="tiny", episodes=1, seeds=1)
    whole = run_closed_loop("t", tmp_path / "whole", ROWS, cfg, progress=False)
    export = tmp_path / "whole" / "runs.jsonl"
    moved = replace(cfg, from_runs=str(export))
    again = run_closed_loop("t", tmp_path / "new", ROWS, moved, progress=False)
    assert again["timing"]["runs_this_session"] == 0
    assert _strip(again) == _strip(whole)
    assert len(list((tmp_path / "new" / "runs").glob("*/*.json"))) == len(ROWS)
    more = run_closed_loop("t", tmp_path / "more", ROWS, replace(moved, episodes=2), progress=False)
    assert more["timing"]["runs_this_session"] == len(ROWS)  # the second episode's only
    b1_only = [r for r in ROWS if r.name == "b1"]  # (B1 is quick; its key holds the seed)
    other = run_closed_loop(
        "t", tmp_path / "other", b1_only, replace(moved, seed=7), progress=False
    )
    assert other["timing"]["runs_this_session"] == 1
    with pytest.raises(ExperimentInputError, match=r"not a runs\.jsonl"):
        bad = tmp_path / "bad.jsonl"
        bad.write_text('{"row": "b1"}\n')
        run_closed_loop("t", tmp_path / "bad", b1_only, replace(cfg, from_runs=str(bad)))


def test_tuning_rule_picks_best_mild_then_strict_then_the_defaults() -> None:
    from ambit_lab.experiments.tune import DEFAULT, GRID, choose

    def row(g: dict, mild: float, strict: float) -> dict:
        return {
            "name": str(g),
            "spec": dict(g),
            "success_mild": {"mean": mild},
            "success_strict": {"mean": strict},
        }

    other = next(g for g in GRID if g != DEFAULT)
    assert (
        choose({"rows": [row(DEFAULT, 0.8, 0.6), row(other, 0.9, 0.1)]})["w_strategy"]
        == other["w_strategy"]
    )
    tie = choose({"rows": [row(other, 0.8, 0.6), row(DEFAULT, 0.8, 0.6)]})
    assert {k: tie[k] for k in DEFAULT} == DEFAULT
    by_strict = choose({"rows": [row(DEFAULT, 0.8, 0.5), row(other, 0.8, 0.6)]})
    assert by_strict["verify_pos_tol_m"] == other["verify_pos_tol_m"]
    assert by_strict["w_strategy"] == other["w_strategy"]


def test_rescore_applies_the_execution_tolerance_to_the_kept_violation() -> None:
    from ambit_lab.experiments.closed_loop import EXEC_TOLERANCE, rescore

    base = {f"first_failure_{t}": "constraint" for t in ("strict", "mild", "loose")}
    grazed = rescore(base | {"constraint_violation": 0.2 * EXEC_TOLERANCE})
    assert grazed["success_mild"] and grazed["constraints_satisfied"]
    assert grazed["first_failure_mild"] is None
    crossed = rescore(base | {"constraint_violation": 3 * EXEC_TOLERANCE})
    assert not crossed["success_mild"] and crossed["first_failure_mild"] == "constraint"
    missed = rescore(
        base | {"first_failure_mild": "hands_within_tolerance", "constraint_violation": 0.0}
    )
    assert not missed["success_mild"] and missed["success_loose"]
    assert missed["first_failure_mild"] == "hands_within_tolerance"
