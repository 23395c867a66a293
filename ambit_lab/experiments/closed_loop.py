"""The closed-loop experiment runner that E4 and E3 share: rows of methods
(:func:`ambit_lab.planner.methods.run_method`) x held-out episodes x seeds, each episode-run
executed in full dynamics and written as one small JSON file, resumable, with progress.

A **row** is a name, a label and a *spec*, plain data that becomes a
:class:`~ambit_lab.planner.methods.MethodCfg`::

    {"method": "ambit", "model": "cvae", "k": 16, "replan_s": 0.5, "latency": "zero",
     "execution": "soft", "fallback": true, "constraints": {...}, "payload_kg": 0.0}

``model`` names a checkpoint of the run's model map (``cvae``, ``flow``, ``cvae_nopreview``,
``regressor``, ``b3``); ``latency`` is ``zero``, ``measured`` or seconds; ``constraints`` a
:class:`~ambit_lab.planner.constraints.ConstraintSet` dict (the test-time shift).

Per episode-run (:func:`episode_run_metrics`) the file holds: validity and success at each
tolerance (success: valid *and* the executed trajectory satisfies the row's constraints within
:data:`EXEC_TOLERANCE`, 5 mm or 0.29 deg of summed violation: the torque layer's tracking
noise; with the shift as QP bounds the executed body overshoots them by 0.1-1.2 mm); the first
failure at
each tolerance (the criterion that failed earliest, ``constraint`` when only the shift was
violated); the anticipation margin t_sat - t_rec [s]; the *boundary error*, the mean over the
steps within 0.25 s of t_sat of the larger of the two hand position errors [m]; the peak hand
error [m]; the *frozen-body error growth* after t_sat (the slope of the frozen-body
counterfactual's larger hand error over [t_sat, t_sat + 0.5 s], [m/s]: how fast the task
demands recruitment); the *corrective motion*, the pelvis path length after t_sat [m];
switches, fallbacks, plans and plan latency.

Resume: a file is the result of exactly one job (its key: the row's resolved spec with the
checkpoint digests, the episode's task id, the seed); a finished file is skipped, a file of
another job is refused (:class:`ResumeMismatchError`), a partial file (``.*.tmp``) is removed.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ambit_lab.control.tolerance import TOLERANCE_NAMES
from ambit_lab.control.track import frozen_body_t_sat_s
from ambit_lab.experiments.exceptions import ExperimentInputError, ResumeMismatchError
from ambit_lab.experiments.heldout import HeldoutSet
from ambit_lab.model import Robot, shared_robot
from ambit_lab.oracle.dataset import episode_seed
from ambit_lab.parallel import Executor, job_progress, stream
from ambit_lab.planner.constraints import ConstraintSet
from ambit_lab.planner.latency import LatencyCfg
from ambit_lab.planner.methods import MethodCfg, run_method
from ambit_lab.tasks import task_from_dict
from ambit_lab.tasks.atomic import atomic_write, remove_temporaries

RESULT_SCHEMA = 1
#: The planner as the paper runs it (soft + fallback, K = 16, replan 0.5 s, the clock paused):
#: the spec that every row of ours starts from.
PLANNER_SPEC: dict[str, Any] = {
    "method": "ambit",
    "model": "cvae",
    "k": 16,
    "replan_s": 0.5,
    "latency": "zero",
    "execution": "soft",
    "fallback": True,
}
BOUNDARY_WINDOW_S = 0.25  # half-width of the window around t_sat of the boundary error [s]
GROWTH_WINDOW_S = 0.5  # window after t_sat of the frozen-body error growth [s]
#: Summed constraint violation [m or rad] the executed trajectory may show and still satisfy
#: the shift (module docstring); the raw violation is kept, so results can be rescored.
EXEC_TOLERANCE = 0.005
#: Methods whose run does not depend on the seed: one run stands for every seed.
DETERMINISTIC = ("b1",)


@dataclass(frozen=True, kw_only=True)
class Row:
    """One row of a closed-loop table.

    Attributes:
        name: file-safe identifier (the result folder).
        label: how the table names it.
        spec: the method spec (module docstring).
        paper: the paper's figures for this row, e.g. ``{"mild": 0.85, "strict": 0.74}``.
        group: a heading the row belongs to (``main``, ``K sweep``, a shift, ...).
    """

    name: str
    label: str
    spec: dict[str, Any]
    paper: dict[str, Any] = field(default_factory=dict)
    group: str = "main"


def _sha256(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def resolve_spec(spec: dict[str, Any], models: dict[str, Path]) -> dict[str, Any]:
    """The spec with ``model`` resolved to a checkpoint path and its digest.

    Raises:
        ExperimentInputError: the model is not in the map, or its file is missing.
    """
    out = dict(spec)
    name = spec.get("model")
    if name is not None:
        if name not in models:
            raise ExperimentInputError(
                f"row needs model {name!r}; the run's models are {sorted(models)} (train it, "
                "or pass a checkpoint folder that holds it)"
            )
        path = Path(models[name])
        if not path.is_file():
            raise ExperimentInputError(f"model {name!r}: no checkpoint at {path}")
        out["ckpt"] = str(path)
        out["ckpt_sha256"] = _sha256(path)
    return out


def method_cfg(spec: dict[str, Any], seed: int) -> MethodCfg:
    """The :class:`MethodCfg` of a resolved spec."""
    lat = spec.get("latency", "zero")
    latency = LatencyCfg.parse(str(lat)) if not isinstance(lat, int | float) else None
    if latency is None:
        latency = LatencyCfg(mode="fixed", fixed_s=float(lat))
    ckpt = spec.get("ckpt")
    return MethodCfg(
        method=spec["method"],
        ckpt=Path(ckpt) if ckpt else None,
        k=int(spec.get("k", 16)),
        replan_s=spec.get("replan_s", 0.5),
        latency=latency,
        execution=spec.get("execution", "soft"),
        fallback=bool(spec.get("fallback", True)),
        constraints=ConstraintSet.from_dict(spec.get("constraints", {"constraints": []})),
        payload_kg=float(spec.get("payload_kg", 0.0)),
        pelvis_speed_cap_mps=spec.get("pelvis_speed_cap_mps"),
        verify_pos_tol_m=spec.get("verify_pos_tol_m"),
        w_strategy=spec.get("w_strategy"),
        bounds_in_tracker=bool(spec.get("bounds_in_tracker", False)),
        seed=seed,
    )


@dataclass(frozen=True, kw_only=True)
class RunJob:
    """One (row, episode, replicate): plain data for a worker."""

    experiment: str
    row: str
    spec: dict[str, Any]
    robot: str
    episode: int
    replicate: int
    seed: int
    task: dict[str, Any]
    path: str

    def key(self) -> dict[str, Any]:
        """What the file's content depends on (checked on resume)."""
        return {
            "schema": RESULT_SCHEMA,
            "experiment": self.experiment,
            "spec": {k: v for k, v in self.spec.items() if k != "ckpt"},
            "robot": self.robot,
            "episode": self.episode,
            "task_id": self.task.get("task_id"),
            "seed": self.seed,
        }


def result_path(out: Path, row: str, episode: int, replicate: int) -> Path:
    """``out/runs/<row>/ep_NNNNNN_sR.json``."""
    return out / "runs" / row / f"ep_{episode:06d}_s{replicate}.json"


def plan_runs(
    experiment: str,
    out: Path,
    rows: Sequence[Row],
    heldout: HeldoutSet,
    episodes: Sequence[int],
    *,
    seeds: int,
    models: dict[str, Path],
    base_seed: int = 0,
) -> list[RunJob]:
    """Every job of a run, finished or not (a deterministic method runs once per episode)."""
    jobs = []
    for row in rows:
        spec = resolve_spec(row.spec, models)
        reps = 1 if spec["method"] in DETERMINISTIC else seeds
        for e in episodes:
            for r in range(reps):
                jobs.append(
                    RunJob(
                        experiment=experiment,
                        row=row.name,
                        spec=spec,
                        robot=heldout.robot,
                        episode=e,
                        replicate=r,
                        seed=episode_seed(base_seed + r, e),
                        task=heldout.tasks[e],
                        path=str(result_path(out, row.name, e, r)),
                    )
                )
    return jobs


def _first_failure(validity: dict[str, Any], constraints_ok: bool) -> str | None:
    if not validity["valid"]:
        failed = [
            (c["first_fail_s"] if c["first_fail_s"] is not None else math.inf, name)
            for name, c in validity["criteria"].items()
            if not c["passed"]
        ]
        return min(failed)[1] if failed else "unknown"
    return None if constraints_ok else "constraint"


def _frozen_growth(robot: Robot, task: Any) -> tuple[float, float]:
    """t_sat [s] and the frozen-body error growth after it [m/s] (0 when never saturating)."""
    t_sat, run = frozen_body_t_sat_s(robot, task)
    if not math.isfinite(t_sat):
        return t_sat, 0.0
    err = run.err_pos_m.max(axis=1)
    t = run.t_s
    k0 = int(np.searchsorted(t, t_sat))
    k1 = int(np.searchsorted(t, t_sat + GROWTH_WINDOW_S))
    k1 = min(max(k1, k0 + 1), len(t) - 1)
    if k1 <= k0:
        return t_sat, 0.0
    return t_sat, float((err[k1] - err[k0]) / (t[k1] - t[k0]))


def episode_run_metrics(job: RunJob) -> dict[str, Any]:
    """Run one job in full dynamics and return its JSON-ready result (module docstring)."""
    import torch

    torch.set_num_threads(1)
    robot = shared_robot(job.robot)
    task = task_from_dict(job.task)
    t_sat, growth = _frozen_growth(robot, task)
    t0 = time.perf_counter()
    rec, s = run_method(robot, task, method_cfg(job.spec, job.seed), t_sat_s=t_sat)
    wall = time.perf_counter() - t0
    err = rec.err_pos_m.max(axis=1)  # (N,) larger hand error [m]
    near = np.abs(rec.t_s - t_sat) <= BOUNDARY_WINDOW_S
    after = rec.t_s >= t_sat
    p = rec.T_world_pelvis[:, :3, 3]
    corrective = (
        float(np.linalg.norm(np.diff(p[after], axis=0), axis=1).sum()) if after.sum() > 1 else 0.0
    )
    violation = float(s["constraints"]["violation"])
    ok = violation <= EXEC_TOLERANCE
    out: dict[str, Any] = {
        "key": job.key(),
        "row": job.row,
        "episode": job.episode,
        "replicate": job.replicate,
        "family": task.family,
        "t_sat_s": t_sat if math.isfinite(t_sat) else None,
        "t_rec_s": s.get("t_rec_s"),
        "anticipation_margin_s": s.get("anticipation_margin_s"),
        "boundary_err_m": float(err[near].mean()) if near.any() else None,
        "peak_err_m": float(err.max()),
        "frozen_growth_m_per_s": growth,
        "corrective_pelvis_m": corrective,
        "constraints_satisfied": ok,
        "constraint_violation": violation,
        "fell": s["fell"],
        "switches": s.get("switches", 0),
        "fallbacks": s.get("fallbacks", 0),
        "plans": s.get("plans", 0),
        "plan_latency_ms_median": s.get("plan_latency_ms_median"),
        "plan_latency_ms_p95": s.get("plan_latency_ms_p95"),
        "wall_s": wall,
    }
    for tol in TOLERANCE_NAMES:
        v = s["validity"][tol]
        out[f"valid_{tol}"] = bool(v["valid"])
        out[f"success_{tol}"] = bool(v["valid"] and ok)
        out[f"first_failure_{tol}"] = _first_failure(v, ok)
    return {
        k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in out.items()
    }


def rescore(r: dict[str, Any], exec_tolerance: float = EXEC_TOLERANCE) -> dict[str, Any]:
    """A result with its success, constraint verdict and first failure recomputed for an
    execution tolerance from what the file keeps (validity per tolerance, or the first
    failure of files that predate it, and the raw violation)."""
    out = dict(r)
    ok = float(r["constraint_violation"]) <= exec_tolerance
    out["constraints_satisfied"] = ok
    for tol in TOLERANCE_NAMES:
        first = r[f"first_failure_{tol}"]
        valid = r.get(f"valid_{tol}", first in (None, "constraint"))
        out[f"valid_{tol}"] = bool(valid)
        out[f"success_{tol}"] = bool(valid and ok)
        out[f"first_failure_{tol}"] = first if not valid else (None if ok else "constraint")
    return out


def _work(job: RunJob) -> tuple[RunJob, dict[str, Any]]:
    return job, episode_run_metrics(job)


def _write(path: Path, data: dict[str, Any]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    text = json.dumps(data, indent=1) + "\n"
    atomic_write(path, lambda tmp: tmp.write_text(text))


def read_result(path: Path) -> dict[str, Any]:
    try:
        return dict(json.loads(path.read_text()))
    except (OSError, json.JSONDecodeError) as err:
        raise ExperimentInputError(
            f"{path}: unreadable result ({type(err).__name__}: {err}); delete it and run again"
        ) from err


def _finished(job: RunJob) -> bool:
    path = Path(job.path)
    if not path.is_file():
        return False
    have = read_result(path).get("key")
    if have != json.loads(json.dumps(job.key())):
        raise ResumeMismatchError(
            f"{path} was made by another job ({have}); this run needs {job.key()}: resume with "
            "the same rows, checkpoints and seeds, or write to a new folder"
        )
    return True


def clean_partial(out: Path) -> int:
    """Remove partial result files; how many."""
    return remove_temporaries(out / "runs", "*/.*.tmp")


def execute(
    name: str,
    out: Path,
    jobs: list[RunJob],
    *,
    executor: Executor = "local",
    workers: int = 1,
    progress: bool = True,
    on_done: Callable[[RunJob], None] | None = None,
) -> dict[str, Any]:
    """Run the unfinished jobs (resume), writing each result as it arrives; timing figures."""
    from rich.console import Console

    removed = clean_partial(out)
    todo = [j for j in jobs if not _finished(j)]
    console = Console(stderr=True)
    if progress and len(todo) < len(jobs):
        console.print(
            f"resuming: {len(jobs) - len(todo)} of {len(jobs)} episode-runs on disk, skipped; "
            f"{removed} partial files removed"
        )
    t0 = time.perf_counter()
    with job_progress(name, "runs", console, enabled=progress) as bar:
        tid = bar.add_task(name, total=len(todo), rate="-")
        for i, (job, res) in enumerate(
            stream(_work, [(j,) for j in todo], executor=executor, workers=workers), 1
        ):
            _write(Path(job.path), res)
            minutes = (time.perf_counter() - t0) / 60.0
            bar.update(tid, advance=1, rate=f"{i / max(minutes, 1e-9):.1f}")
            if on_done is not None:
                on_done(job)
    elapsed = time.perf_counter() - t0
    return {
        "runs_this_session": len(todo),
        "runs_total": len(jobs),
        "runs_s": elapsed,
        "s_per_run": elapsed / len(todo) if todo else None,
        "workers": workers,
        "executor": executor,
    }


def load_results(out: Path, jobs: Sequence[RunJob]) -> dict[str, list[dict[str, Any]]]:
    """Row name -> the results of its jobs (every job must be finished)."""
    rows: dict[str, list[dict[str, Any]]] = {}
    for j in jobs:
        rows.setdefault(j.row, []).append(rescore(read_result(Path(j.path))))
    return rows


RUNS_JSONL = "runs.jsonl"


def write_runs_jsonl(out: Path, results: dict[str, list[dict[str, Any]]]) -> Path:
    """Every episode-run result as one JSON line (the compact export that is committed; the
    per-run files under ``runs/`` are the resumable working copy)."""
    lines = [json.dumps(r, separators=(",", ":")) for rs in results.values() for r in rs]
    path = out / RUNS_JSONL
    atomic_write(path, lambda tmp: tmp.write_text("\n".join(lines) + "\n"))
    return path


def read_runs_jsonl(path: Path) -> dict[str, list[dict[str, Any]]]:
    """Row name -> its results, from a ``runs.jsonl``."""
    rows: dict[str, list[dict[str, Any]]] = {}
    for line in Path(path).read_text().splitlines():
        if line.strip():
            r = json.loads(line)
            rows.setdefault(r["row"], []).append(r)
    return rows


def seed_from_export(jobs: Sequence[RunJob], path: Path) -> int:
    """Write the finished file of each job that has none from a ``runs.jsonl`` export (the
    committed compact copy of an earlier run), where a record has the job's row, replicate and
    key (robot, episode, task, seed, and the row's spec with its checkpoint digest); how many
    were written. A run moved to a new machine then resumes from the export instead of
    running those episode-runs again.

    Raises:
        ExperimentInputError: the export cannot be read.
    """
    try:
        index = {
            (r["row"], int(r["replicate"]), json.dumps(r["key"], sort_keys=True)): r
            for rs in read_runs_jsonl(path).values()
            for r in rs
        }
    except (OSError, json.JSONDecodeError, KeyError, TypeError, ValueError) as err:
        raise ExperimentInputError(
            f"{path}: not a runs.jsonl export ({type(err).__name__}: {err}); pass the "
            "runs.jsonl an e4/e3 run wrote"
        ) from err
    written = 0
    for job in jobs:
        target = Path(job.path)
        key = json.dumps(job.key(), sort_keys=True)
        record = index.get((job.row, job.replicate, key))
        if record is not None and not target.is_file():
            _write(target, record)
            written += 1
    return written


__all__ = [
    "BOUNDARY_WINDOW_S",
    "DETERMINISTIC",
    "EXEC_TOLERANCE",
    "GROWTH_WINDOW_S",
    "PLANNER_SPEC",
    "RUNS_JSONL",
    "Row",
    "RunJob",
    "clean_partial",
    "episode_run_metrics",
    "execute",
    "load_results",
    "method_cfg",
    "plan_runs",
    "read_result",
    "read_runs_jsonl",
    "rescore",
    "resolve_spec",
    "result_path",
    "seed_from_export",
    "write_runs_jsonl",
]
