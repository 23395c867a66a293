"""E1/E2 (paper Sec. V-B, Table II, Fig. 4): mode averaging, precision and coverage of the
learned strategy models, measured in full dynamics.

For every evaluation set (``main``: the held-out test split recorded in the checkpoints, or the
episodes given; ``narrow``: the solvable episodes of a narrow-range dataset, which no model was
trained on) and every model, K samples are drawn per episode at ``t0_s`` (0 by default) with a
seed that depends only on (run seed, episode), each executed in full dynamics in soft mode
(:func:`ambit_lab.control.rollout.rollout`, torque QP, no bare-physics timing, stopped once it
can no longer be valid at the loose tolerance, as the oracle does: the labels are the same) and
labelled with :func:`~ambit_lab.control.validity.validity_all`. Its executed motion is described
with the oracle's descriptor (:func:`ambit_lab.oracle.descriptors.descriptor`).

The B2 regressor is deterministic: its one output is executed *once* (K = 1) and counted once,
so its precision is that output's validity and its P(>=1 valid) equals its precision; its
MMD^2 is undefined (one point) and shown as ``--``, as in the paper's Table II.

A model may come with several checkpoints (training seeds, "replicates"): each is evaluated
and an episode's figure is the mean over them; the CI stays over episodes.

Each (set, model, replicate, episode) result goes to ``out/<set>/<model>/ep_NNNNNN.npz``
(replicate r > 0: ``ep_NNNNNN_rR.npz``), written atomically; a run skips the files that exist
(resume) after checking that they were made with the same checkpoint (sha256), K, seed, t0 and
stopping rule. The rollouts use the default :class:`~ambit_lab.control.rollout.RolloutCfg`
(the oracle's default too). The table (``table_e1e2.json``,
``table_e1e2.md``) and the E1 figure (``fig_e1.html``) are recomputed from those files at the
end of every run. Metric definitions: :mod:`ambit_lab.experiments.metrics`.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ambit_lab.control.rollout import RolloutCfg, rollout
from ambit_lab.control.tolerance import LOOSE, TOLERANCE_NAMES, tolerance_column
from ambit_lab.control.track import hand_references
from ambit_lab.control.validity import validity_all
from ambit_lab.experiments.exceptions import ExperimentInputError, ResumeMismatchError
from ambit_lab.experiments.metrics import (
    Estimate,
    Standardizer,
    bootstrap_ci,
    coverage,
    hit,
    mmd2_unbiased,
    precision,
)
from ambit_lab.experiments.scale import get_scale
from ambit_lab.learn import Checkpoint, Sampler, load_checkpoint
from ambit_lab.model import shared_robot
from ambit_lab.oracle.dataset import done_episodes, episode_seed, read_episode
from ambit_lab.oracle.dedup import DEDUP_THRESHOLD
from ambit_lab.oracle.descriptors import N_DESCRIPTORS, descriptor
from ambit_lab.oracle.episode import CRITERIA, EpisodeResult
from ambit_lab.oracle.exceptions import OracleInputError
from ambit_lab.parallel import job_progress, stream
from ambit_lab.provenance import provenance
from ambit_lab.tasks import task_from_dict
from ambit_lab.tasks.atomic import atomic_savez, remove_temporaries

#: Checkpoint file names that ``ambit exp run e1e2 --ckpt-dir`` looks for, by model name.
MODEL_FILES: dict[str, str] = {
    "cvae": "cvae.pt",
    "flow": "flow.pt",
    "fm": "fm.pt",
    "regressor": "regressor.pt",
    "cvae_nopreview": "cvae_nopreview.pt",
}
#: How the table names each model.
MODEL_LABELS: dict[str, str] = {
    "regressor": "B2 regressor (K = 1)",
    "cvae": "CVAE (ours)",
    "flow": "cond. flow",
    "fm": "flow matching",
    "cvae_nopreview": "CVAE, no preview",
}
RESULT_SCHEMA = 1
TABLE_JSON = "table_e1e2.json"
TABLE_MD = "table_e1e2.md"
FIGURE_E1 = "fig_e1.html"


@dataclass(frozen=True, kw_only=True)
class E1E2Cfg:
    """One E1/E2 run.

    Attributes:
        robot: robot name (checkpoints for another robot are refused).
        data: the oracle dataset the models were trained on (main shard).
        narrow_data: an oracle dataset of the narrow-range shard (second evaluation set), or None.
        models: (name, checkpoint path) pairs; names as in :data:`MODEL_FILES` or any other. A
            name given several times (different files) is one model trained with several
            seeds: each checkpoint is evaluated, and an episode's figure is the mean over them
            (the CI stays over episodes).
        scale: ``tiny``, ``small`` or ``paper`` (:mod:`ambit_lab.experiments.scale`): the
            default episode count, K and bootstrap resamples.
        k: samples per model per episode (None: the scale's; the regressor always gets 1).
        n_episodes: episodes per evaluation set at most (None: the scale's).
        episodes: main-set episodes (None: the checkpoints' test split).
        narrow_episodes: narrow-set episodes (None: its solvable episodes in index order).
        t0_s: replan time the samples are drawn at [s].
        seed: sampling seed (per episode: ``episode_seed(seed, episode)``) and bootstrap seed.
        tolerance: the tolerance of the oracle's valid set, of solvability, and of the samples
            that count for coverage (the paper: mild).
        stop_on_failure: stop each rollout once it cannot be valid at the loose tolerance
            (labels unchanged, as in the oracle).
        coverage_cut: the distance beyond a cluster's radius within which a sample still
            covers it [scale units of the descriptor].
        bootstrap_method: ``BCa`` or ``percentile``.
        workers: processes for the rollouts (1: in this process).
    """

    robot: str = "r1"
    data: str
    narrow_data: str | None = None
    models: tuple[tuple[str, str], ...]
    scale: str = "small"
    k: int | None = None
    n_episodes: int | None = None
    episodes: tuple[int, ...] | None = None
    narrow_episodes: tuple[int, ...] | None = None
    t0_s: float = 0.0
    seed: int = 0
    tolerance: str = "mild"
    stop_on_failure: bool = True
    coverage_cut: float = DEDUP_THRESHOLD
    bootstrap_method: str = "BCa"
    workers: int = 1

    def __post_init__(self) -> None:
        get_scale(self.scale)
        tolerance_column(self.tolerance)
        if not self.models:
            raise ExperimentInputError("models: no checkpoint to evaluate")
        pairs = [tuple(m) for m in self.models]
        if len(set(pairs)) != len(pairs):
            raise ExperimentInputError(f"models: duplicate (name, checkpoint) pairs in {pairs}")
        if self.k is not None and self.k < 1:
            raise ExperimentInputError(f"k: must be >= 1; got {self.k}")
        if self.n_episodes is not None and self.n_episodes < 1:
            raise ExperimentInputError(f"n_episodes: must be >= 1; got {self.n_episodes}")
        if self.bootstrap_method not in ("BCa", "percentile"):
            raise ExperimentInputError(
                f"bootstrap_method: {self.bootstrap_method!r}; methods: BCa, percentile"
            )

    def replicates(self) -> dict[str, list[str]]:
        """Checkpoint paths per model name, in the order given (replicate 0, 1, ...)."""
        out: dict[str, list[str]] = {}
        for name, path in self.models:
            out.setdefault(name, []).append(path)
        return out

    @property
    def k_samples(self) -> int:
        return self.k if self.k is not None else get_scale(self.scale).e1e2_k

    @property
    def max_episodes(self) -> int:
        return (
            self.n_episodes if self.n_episodes is not None else get_scale(self.scale).e1e2_episodes
        )

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["models"] = [list(m) for m in self.models]
        for key in ("episodes", "narrow_episodes"):
            d[key] = None if d[key] is None else list(d[key])
        return d


def models_in_dir(
    ckpt_dir: str | os.PathLike[str],
) -> tuple[tuple[tuple[str, str], ...], list[str]]:
    """The checkpoints of :data:`MODEL_FILES` found in ``ckpt_dir`` as (name, path) pairs, and
    the names of those missing."""
    root = Path(ckpt_dir)
    found, missing = [], []
    for name, fname in MODEL_FILES.items():
        if (root / fname).is_file():
            found.append((name, str(root / fname)))
        else:
            missing.append(name)
    return tuple(found), missing


def _sha256(path: str | os.PathLike[str]) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@dataclass(frozen=True, kw_only=True)
class EvalSet:
    """One evaluation set: its name, dataset folder and episodes."""

    name: str
    data: str
    episodes: tuple[int, ...]


@dataclass(frozen=True, kw_only=True)
class Job:
    """One (set, model, episode): everything a worker needs (plain data)."""

    set_name: str
    model: str
    replicate: int
    ckpt_path: str
    ckpt_sha256: str
    robot: str
    episode: int
    task: dict[str, Any]
    k: int
    t0_s: float
    seed: int
    stop_on_failure: bool
    path: str

    def key(self) -> dict[str, Any]:
        """What the file's content depends on (checked on resume)."""
        return {
            "schema": RESULT_SCHEMA,
            "ckpt_sha256": self.ckpt_sha256,
            "episode": self.episode,
            "task_id": self.task.get("task_id"),
            "k": self.k,
            "t0_s": self.t0_s,
            "seed": self.seed,
            "stop_on_failure": self.stop_on_failure,
        }


@dataclass(kw_only=True)
class EpisodeEval:
    """The executed samples of one model on one episode (K samples, N plan samples).

    Attributes:
        valid: (K, 3) validity per tolerance (``TOLERANCE_NAMES`` order).
        failed: (K, 3, 8) failed criteria (:data:`ambit_lab.oracle.episode.CRITERIA` order).
        descriptors: (K, 11) scaled descriptors of the executed motion (nan if undefined).
        t_s: (N,) plan times [s]; z_dev: (K, N, 8) the sampled plans (deviation from home).
        worst_pos_err_m: (K,) worst hand position error [m]; steps: (K,) executed steps.
        meta: the job key, model, kind, set, task id, wall time.
    """

    valid: np.ndarray
    failed: np.ndarray
    descriptors: np.ndarray
    t_s: np.ndarray
    z_dev: np.ndarray
    worst_pos_err_m: np.ndarray
    steps: np.ndarray
    meta: dict[str, Any] = field(default_factory=dict)

    _ARRAYS = ("valid", "failed", "descriptors", "t_s", "z_dev", "worst_pos_err_m", "steps")

    def save(self, path: Path) -> None:
        """Write atomically (temporary file, fsync, rename)."""
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_savez(path, self.meta, {n: getattr(self, n) for n in self._ARRAYS})

    @classmethod
    def load(cls, path: Path) -> EpisodeEval:
        try:
            with np.load(path, allow_pickle=False) as d:
                arrays = {n: d[n] for n in cls._ARRAYS}
                meta = json.loads(str(d["meta_json"]))
        except Exception as err:
            raise ExperimentInputError(
                f"{path}: unreadable result file ({type(err).__name__}: {err}); delete it and "
                "run again to recompute it"
            ) from err
        return cls(**arrays, meta=meta)


_SAMPLERS: dict[str, Sampler] = {}


def _sampler(path: str) -> Sampler:
    if path not in _SAMPLERS:
        _SAMPLERS[path] = Sampler(load_checkpoint(path))
    return _SAMPLERS[path]


def evaluate_episode(job: Job) -> EpisodeEval:
    """Draw the job's K samples, execute each in full dynamics (soft mode), label and
    describe it. Sets torch to one CPU thread (sampling is tiny; the rollouts are the cost)."""
    import torch

    torch.set_num_threads(1)
    t_start = time.perf_counter()
    robot = shared_robot(job.robot)
    sampler = _sampler(job.ckpt_path)
    task = task_from_dict(job.task)
    batch = sampler.sample(task, job.k, t0_s=job.t0_s, seed=job.seed)
    strategies = sampler.strategies(batch)
    dt = RolloutCfg().wbik.dt_s  # the control period of the rollouts (default config) [s]
    hands = hand_references(robot, task, task.control_times_s(dt), robot.q_home)
    K = len(strategies)
    valid = np.zeros((K, len(TOLERANCE_NAMES)), dtype=bool)
    failed = np.zeros((K, len(TOLERANCE_NAMES), len(CRITERIA)), dtype=bool)
    desc = np.full((K, N_DESCRIPTORS), np.nan)
    worst = np.zeros(K)
    steps = np.zeros(K, dtype=int)
    waist_q = robot.index.waist_q
    for i, strategy in enumerate(strategies):
        rec = rollout(
            robot,
            task,
            "soft",
            strategy=strategy,
            hands=hands,
            measure_bare_physics=False,
            stop_on_failure=LOOSE if job.stop_on_failure else None,
        )
        for j, v in enumerate(validity_all(rec, robot).values()):
            valid[i, j] = v.valid
            for c in v.criteria:
                failed[i, j, CRITERIA.index(c.name)] = not c.passed
        # a diverged rollout (non-finite state) has no descriptor: it stays nan
        with contextlib.suppress(OracleInputError):
            desc[i] = descriptor(rec.t_s, rec.T_world_pelvis, rec.q[:, waist_q], rec.p_world_com_m)
        worst[i] = float(rec.err_pos_m.max())
        steps[i] = len(rec)
    return EpisodeEval(
        valid=valid,
        failed=failed,
        descriptors=desc,
        t_s=batch.t_s,
        z_dev=batch.z_dev.astype(np.float32),
        worst_pos_err_m=worst,
        steps=steps,
        meta={
            "key": job.key(),
            "set": job.set_name,
            "model": job.model,
            "kind": sampler.ckpt.kind,
            "task_id": task.task_id,
            "family": task.family,
            "wall_s": time.perf_counter() - t_start,
        },
    )


def _work(job: Job) -> tuple[Job, EpisodeEval]:
    return job, evaluate_episode(job)


def _solvable(result: EpisodeResult, tolerance: str) -> bool:
    return bool(result.valid[:, tolerance_column(tolerance)].any())


def eval_sets(cfg: E1E2Cfg, ckpts: dict[str, list[Checkpoint]]) -> list[EvalSet]:
    """The evaluation sets of a run: ``main`` (the checkpoints' common test split unless
    ``cfg.episodes`` is given) and, with ``cfg.narrow_data``, ``narrow``; each restricted to
    solvable episodes that have a file, the first ``cfg.max_episodes`` in index order.

    Raises:
        ExperimentInputError: the checkpoints disagree on the test split, or a set is empty.
    """
    out = []
    if cfg.episodes is None:
        splits = {
            f"{name}[{r}]": ck.split.test for name, cks in ckpts.items() for r, ck in enumerate(cks)
        }
        first = next(iter(splits.values()))
        differ = [n for n, s in splits.items() if s != first]
        if differ:
            raise ExperimentInputError(
                f"the checkpoints' test splits differ ({', '.join(differ)} vs "
                f"{next(iter(splits))}): train every model on one dataset and split seed, or "
                "give the episodes"
            )
        main_eps: tuple[int, ...] = tuple(first)
    else:
        main_eps = tuple(cfg.episodes)
    sources = [("main", cfg.data, main_eps)]
    if cfg.narrow_data is not None:
        sources.append(("narrow", cfg.narrow_data, cfg.narrow_episodes))  # type: ignore[arg-type]
    for name, data, wanted in sources:
        files = done_episodes(Path(data))
        if not files:
            raise ExperimentInputError(f"{data}: no oracle episode files")
        candidates = sorted(files) if wanted is None else sorted(set(wanted))
        missing = [e for e in candidates if e not in files]
        if missing:
            raise ExperimentInputError(
                f"{name} set: episodes {missing} have no file in {data} (is it the dataset the "
                "checkpoints were trained on?)"
            )
        chosen: list[int] = []
        for e in candidates:
            if len(chosen) >= cfg.max_episodes:
                break
            if _solvable(read_episode(files[e]), cfg.tolerance):
                chosen.append(e)
        if not chosen:
            raise ExperimentInputError(f"{name} set: no solvable episode at {cfg.tolerance}")
        out.append(EvalSet(name=name, data=str(data), episodes=tuple(chosen)))
    return out


def result_path(out: Path, set_name: str, model: str, episode: int, replicate: int = 0) -> Path:
    """``out/<set>/<model>/ep_NNNNNN.npz`` (replicate 0) or ``ep_NNNNNN_rR.npz``."""
    suffix = "" if replicate == 0 else f"_r{replicate}"
    return out / set_name / model / f"ep_{episode:06d}{suffix}.npz"


def plan_jobs(
    out: Path, cfg: E1E2Cfg, sets: list[EvalSet], ckpts: dict[str, list[Checkpoint]]
) -> list[Job]:
    """Every (set, model, replicate, episode) job of the run, finished or not."""
    replicates = cfg.replicates()
    shas = {p: _sha256(p) for paths in replicates.values() for p in paths}
    jobs = []
    for s in sets:
        files = done_episodes(Path(s.data))
        tasks = {e: read_episode(files[e]).meta["task"] for e in s.episodes}
        for name, cks in ckpts.items():
            for r, (ck, path) in enumerate(zip(cks, replicates[name], strict=True)):
                k = 1 if ck.kind == "regressor" else cfg.k_samples
                for e in s.episodes:
                    jobs.append(
                        Job(
                            set_name=s.name,
                            model=name,
                            replicate=r,
                            ckpt_path=path,
                            ckpt_sha256=shas[path],
                            robot=cfg.robot,
                            episode=e,
                            task=tasks[e],
                            k=k,
                            t0_s=cfg.t0_s,
                            seed=episode_seed(cfg.seed, e),
                            stop_on_failure=cfg.stop_on_failure,
                            path=str(result_path(out, s.name, name, e, r)),
                        )
                    )
    return jobs


def _check_existing(job: Job) -> bool:
    """True when the job's file exists and was made by the same job; a file of another job
    raises (resume with the same settings, or use another output folder)."""
    path = Path(job.path)
    if not path.is_file():
        return False
    meta = EpisodeEval.load(path).meta
    if meta.get("key") != json.loads(json.dumps(job.key())):
        raise ResumeMismatchError(
            f"{path} was made with {meta.get('key')}, this run needs {job.key()}: resume with "
            "the same checkpoints, K, seed and t0, or write to a new folder"
        )
    return True


def _clean_partial(out: Path) -> int:
    return remove_temporaries(out, "*/*/.*.tmp")


def episode_metrics(
    ev: EpisodeEval,
    oracle: EpisodeResult,
    standardizer: Standardizer,
    *,
    tolerance: str,
    cut: float,
    seed: int,
) -> dict[str, Any]:
    """The per-episode figures of one model: precision and hit per tolerance, coverage and
    MMD^2 (see :mod:`ambit_lab.experiments.metrics`)."""
    col = tolerance_column(tolerance)
    X_oracle = oracle.descriptors[oracle.valid[:, col]]
    finite = np.all(np.isfinite(ev.descriptors), axis=1)
    X_valid = ev.descriptors[finite & ev.valid[:, col]]
    mmd = mmd2_unbiased(standardizer(ev.descriptors[finite]), standardizer(X_oracle))
    return {
        "precision": dict(zip(TOLERANCE_NAMES, precision(ev.valid).tolist(), strict=True)),
        "hit": dict(zip(TOLERANCE_NAMES, hit(ev.valid).tolist(), strict=True)),
        "coverage": coverage(X_oracle, X_valid, oracle.mode_count(tolerance), cut=cut, seed=seed)
        if len(X_oracle)
        else None,
        "mmd2": mmd,
        "k": len(ev.valid),
        "oracle_valid": len(X_oracle),
        "oracle_modes": oracle.mode_count(tolerance),
    }


def _mean_over_replicates(per_rep: list[dict[str, Any]]) -> dict[str, Any]:
    """One episode's figures averaged over the replicates (None where every one is None)."""
    if len(per_rep) == 1:
        return {**per_rep[0], "replicates": 1}

    def mean(values: list[float | None]) -> float | None:
        x = [v for v in values if v is not None]
        return float(np.mean(x)) if x else None

    first = per_rep[0]
    return {
        "precision": {t: mean([m["precision"][t] for m in per_rep]) for t in TOLERANCE_NAMES},
        "hit": {t: mean([m["hit"][t] for m in per_rep]) for t in TOLERANCE_NAMES},
        "coverage": mean([m["coverage"] for m in per_rep]),
        "mmd2": mean([m["mmd2"] for m in per_rep]),
        "k": first["k"],
        "oracle_valid": first["oracle_valid"],
        "oracle_modes": first["oracle_modes"],
        "replicates": len(per_rep),
    }


def aggregate(
    out: Path, cfg: E1E2Cfg, sets: list[EvalSet], ckpts: dict[str, list[Checkpoint]]
) -> dict[str, Any]:
    """The table of a finished run, from its result files (every figure with its CI over
    episodes; with several replicates of a model, each episode's figure is their mean)."""
    scale = get_scale(cfg.scale)
    col = tolerance_column(cfg.tolerance)
    table: dict[str, Any] = {}
    for s in sets:
        files = done_episodes(Path(s.data))
        oracle = {e: read_episode(files[e]) for e in s.episodes}
        pooled = np.concatenate([r.descriptors[r.valid[:, col]] for r in oracle.values()])
        std = Standardizer.fit(pooled)
        models: dict[str, Any] = {}
        for name, cks in ckpts.items():
            per_ep = {}
            for e in s.episodes:
                per_rep = [
                    episode_metrics(
                        EpisodeEval.load(result_path(out, s.name, name, e, r)),
                        oracle[e],
                        std,
                        tolerance=cfg.tolerance,
                        cut=cfg.coverage_cut,
                        seed=cfg.seed,
                    )
                    for r in range(len(cks))
                ]
                per_ep[e] = _mean_over_replicates(per_rep)

            def ci(values: list[float | None]) -> dict[str, Any]:
                x = [np.nan if v is None else v for v in values]
                est: Estimate = bootstrap_ci(
                    x,
                    n_resamples=scale.n_bootstrap,
                    method=cfg.bootstrap_method,  # type: ignore[arg-type]
                    seed=cfg.seed,
                )
                return est.to_dict()

            eps = list(per_ep.values())
            n_valid = np.array([m["oracle_valid"] for m in eps], dtype=float)
            edges = np.quantile(n_valid, [1 / 3, 2 / 3])
            terc = np.digitize(n_valid, edges, right=True)  # 0: fewest valid oracle strategies
            models[name] = {
                "label": MODEL_LABELS.get(name, name),
                "kind": cks[0].kind,
                "k": eps[0]["k"],
                "replicates": len(cks),
                "episodes": len(eps),
                "precision": {t: ci([m["precision"][t] for m in eps]) for t in TOLERANCE_NAMES},
                "p_at_least_one_valid": {
                    t: ci([m["hit"][t] for m in eps]) for t in TOLERANCE_NAMES
                },
                "coverage": ci([m["coverage"] for m in eps]),
                "mmd2": ci([m["mmd2"] for m in eps]),
                "precision_mild_by_difficulty": {
                    "edges_oracle_valid": edges.tolist(),
                    "terciles": [
                        ci(
                            [
                                m["precision"]["mild"]
                                for m, t in zip(eps, terc, strict=True)
                                if t == j
                            ]
                        )
                        for j in range(3)
                    ],
                },
                "per_episode": {str(e): m for e, m in per_ep.items()},
            }
        table[s.name] = {
            "data": s.data,
            "episodes": list(s.episodes),
            "standardizer": {"mean": std.mean.tolist(), "std": std.std.tolist()},
            "models": models,
        }
    return table


def _json_ready(x: Any) -> Any:
    """Plain JSON types; non-finite floats become None."""
    if isinstance(x, dict):
        return {str(k): _json_ready(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_json_ready(v) for v in x]
    if isinstance(x, np.generic):
        x = x.item()
    if isinstance(x, float) and not np.isfinite(x):
        return None
    return x


def _fmt(d: dict[str, Any]) -> str:
    e = Estimate(**{k: d[k] for k in ("mean", "lo", "hi", "n", "level", "method")})
    return e.fmt()


def table_markdown(result: dict[str, Any]) -> str:
    """The Markdown of ``table_e1e2.json``: one table per evaluation set, then the definitions
    and the provenance."""
    cfg = result["config"]
    tol = cfg["tolerance"]
    lines = [
        "# E1/E2: precision, P(>=1 valid), coverage and MMD^2 of the strategy models",
        "",
        f"Robot {cfg['robot']}, scale {cfg['scale']}, K = {result['k']} samples per episode "
        f"(regressor: 1), drawn at t0 = {cfg['t0_s']} s, executed in full dynamics (soft mode). "
        f"Every figure is a mean over episodes with its 95% bootstrap CI "
        f"({cfg['bootstrap_method']}, seed {cfg['seed']}).",
        "",
    ]
    for set_name, s in result["sets"].items():
        lines += [
            f"## {set_name} set ({len(s['episodes'])} episodes of `{s['data']}`)",
            "",
            f"| model | precision strict | precision mild | precision loose | "
            f"P(>=1 valid of K) ({tol}) | coverage ({tol}) | MMD^2 | K | seeds | episodes |",
            "|---|---|---|---|---|---|---|---|---|---|",
        ]
        for m in s["models"].values():
            p = m["precision"]
            lines.append(
                f"| {m['label']} | {_fmt(p['strict'])} | {_fmt(p['mild'])} | {_fmt(p['loose'])} "
                f"| {_fmt(m['p_at_least_one_valid'][tol])} | {_fmt(m['coverage'])} "
                f"| {_fmt(m['mmd2'])} | {m['k']} | {m['replicates']} | {m['episodes']} |"
            )
        first = next(iter(s["models"].values()))
        if "precision_mild_by_difficulty" in first:
            lo, hi = first["precision_mild_by_difficulty"]["edges_oracle_valid"]
            lines += [
                "",
                f"Precision at mild by difficulty: terciles of the episode's valid oracle "
                f"strategies (of 41; edges {lo:g}, {hi:g}; the first tercile is the hardest)",
                "",
                "| model | fewest valid | middle | most valid |",
                "|---|---|---|---|",
            ]
            for m in s["models"].values():
                t = m["precision_mild_by_difficulty"]["terciles"]
                lines.append(f"| {m['label']} | " + " | ".join(_fmt(x) for x in t) + " |")
        lines += ["", f"Episodes: {', '.join(str(e) for e in s['episodes'])}", ""]
    prov = result["provenance"]
    lines += [
        "## Definitions",
        "",
        "- precision: share of an episode's executed samples valid at the tolerance.",
        "- P(>=1 valid of K): 1 if any sample of the episode is valid, else 0. The regressor is "
        "deterministic: its one output is executed once, so this equals its precision.",
        f"- coverage: the oracle's valid set ({tol}) of the episode in k-means clusters "
        "(scikit-learn, k = the episode's mode count) of the scaled oracle descriptor; a valid "
        "sample covers its nearest centroid's cluster when within the cluster radius + "
        f"{cfg['coverage_cut']} scale units; coverage = share of clusters covered.",
        "- seeds: checkpoints of the model (training seeds); an episode's figure is their "
        "mean, the CI is over episodes.",
        "- MMD^2: unbiased, RBF kernel, median-heuristic bandwidth over the pooled samples, on "
        "descriptors standardised by the pooled oracle valid sets of the set; all K samples "
        "against the oracle valid set; undefined (--) for one sample.",
        "",
        "## Provenance",
        "",
        f"- command: `{prov['command']}`",
        f"- git revision: {prov['git_revision']}{' (dirty)' if prov['git_dirty'] else ''}",
        f"- created: {prov['created_utc']}, machine: {prov['machine']}",
        f"- seed: {cfg['seed']}",
        "- checkpoints: "
        + ", ".join(
            f"{n} `{c['path']}` (sha256 {c['sha256'][:12]}, train seed {c['train_seed']})"
            for n, cs in result["checkpoints"].items()
            for c in cs
        ),
        "",
        "```json",
        json.dumps(cfg, indent=2),
        "```",
        "",
    ]
    return "\n".join(lines)


def run_e1e2(
    out: str | os.PathLike[str],
    cfg: E1E2Cfg,
    *,
    progress: bool = True,
    on_job_done: Callable[[Job], None] | None = None,
) -> dict[str, Any]:
    """Run (or resume) E1/E2 and write the table and the E1 figure into ``out``.

    Args:
        out: the output folder (created; a folder of an earlier run is resumed).
        cfg: the run.
        progress: show a rich progress bar (done, rate, ETA) on stderr.
        on_job_done: called after each finished (set, model, episode) is on disk.

    Returns:
        The table (as written to ``table_e1e2.json``).
    """
    from rich.console import Console

    from ambit_lab.experiments.figures import e1_fan_figure

    root = Path(out)
    root.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    ckpts = {
        name: [load_checkpoint(p, robot=cfg.robot) for p in paths]
        for name, paths in cfg.replicates().items()
    }
    sets = eval_sets(cfg, ckpts)
    removed = _clean_partial(root)
    jobs = plan_jobs(root, cfg, sets, ckpts)
    todo = [j for j in jobs if not _check_existing(j)]
    console = Console(stderr=True)
    if progress and len(todo) < len(jobs):
        console.print(
            f"resuming: {len(jobs) - len(todo)} of {len(jobs)} (set, model, episode) results on "
            f"disk, skipped; {removed} partial files removed"
        )
    n_rollouts = sum(j.k for j in todo)
    done_rollouts = 0
    t_jobs = time.perf_counter()
    with job_progress("e1e2", "rollouts", console, enabled=progress) as bar:
        task_id = bar.add_task("e1e2", total=len(todo), rate="-")
        for job, ev in stream(_work, [(j,) for j in todo], workers=cfg.workers):
            ev.save(Path(job.path))
            done_rollouts += job.k
            minutes = (time.perf_counter() - t_jobs) / 60.0
            bar.update(task_id, advance=1, rate=f"{done_rollouts / max(minutes, 1e-9):.1f}")
            if on_job_done is not None:
                on_job_done(job)
    elapsed_jobs = time.perf_counter() - t_jobs
    table = aggregate(root, cfg, sets, ckpts)
    result = {
        "experiment": "e1e2",
        "config": cfg.to_dict(),
        "scale": get_scale(cfg.scale).to_dict(),
        "k": cfg.k_samples,
        "sets": table,
        "checkpoints": {
            name: [
                {
                    "path": path,
                    "sha256": _sha256(path),
                    "kind": ck.kind,
                    "preview": ck.preview,
                    "data_id": ck.data.get("id"),
                    "test_split": list(ck.split.test),
                    "train_seed": ck.train.get("cfg", {}).get("seed"),
                    "git_revision": ck.provenance.get("git_revision"),
                }
                for path, ck in zip(cfg.replicates()[name], ckpts[name], strict=True)
            ]
            for name in ckpts
        },
        "timing": {
            "rollouts_this_run": n_rollouts,
            "jobs_this_run": len(todo),
            "jobs_total": len(jobs),
            "jobs_s": elapsed_jobs,
            "s_per_rollout": elapsed_jobs / n_rollouts if n_rollouts else None,
            "total_s": time.perf_counter() - t_start,
        },
        "provenance": provenance(seed=cfg.seed),
    }
    result = _json_ready(result)
    (root / TABLE_JSON).write_text(json.dumps(result, indent=2) + "\n")
    (root / TABLE_MD).write_text(table_markdown(result))
    fig = e1_fan_figure(root, result)
    if fig is not None:
        fig.write_html(root / FIGURE_E1, include_plotlyjs="cdn")
    return result


__all__ = [
    "FIGURE_E1",
    "MODEL_FILES",
    "MODEL_LABELS",
    "TABLE_JSON",
    "TABLE_MD",
    "E1E2Cfg",
    "EpisodeEval",
    "EvalSet",
    "Job",
    "aggregate",
    "episode_metrics",
    "eval_sets",
    "evaluate_episode",
    "models_in_dir",
    "plan_jobs",
    "result_path",
    "run_e1e2",
    "table_markdown",
]
