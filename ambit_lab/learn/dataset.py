"""Training examples from an oracle dataset: (strategy code, condition) at every replan time.

For each *solvable* episode (at least one candidate valid at ``solvable_tolerance``) and each
candidate valid at ``tolerance``, one example per replan time t0 (every 0.5 s while at least
``min_remaining_s`` remain): the strategy code of the candidate's plan over [t0, T]
(:class:`~ambit_lab.codec.StrategyCodec`, 128) and the condition at t0
(:class:`~ambit_lab.codec.ConditionCodec`, 201) with the body state that the candidate's
*executed* rollout had at t0.

Splits are by episode, never by window: the solvable episodes are shuffled with the split seed
and cut into train / validation / test. The split and a content hash of the data set (manifest
plus the bytes of every episode file used) are recorded with every model trained on it.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from ambit_lab.codec import (
    ConditionCfg,
    ConditionCodec,
    HomeFrame,
    Normalizer,
    StrategyCodec,
    StrategyCodecCfg,
    WindowCfg,
    hand_trajectory,
    replan_times,
    window_start,
)
from ambit_lab.learn.exceptions import TrainingDataError
from ambit_lab.learn.split import Split, split_episodes
from ambit_lab.tasks import Shard, Task, task_from_dict

if TYPE_CHECKING:
    from ambit_lab.oracle.episode import EpisodeResult

ToleranceName = Literal["strict", "mild", "loose"]
SPLITS = ("train", "val", "test")


def _tol_index(name: str) -> int:
    from ambit_lab.control.tolerance import TOLERANCES  # keeps `ambit sample` off control

    names = [t.name for t in TOLERANCES]
    if name not in names:
        raise TrainingDataError(f"unknown tolerance {name!r}; tolerances: {', '.join(names)}")
    return names.index(name)


@dataclass(frozen=True, kw_only=True)
class DatasetCfg:
    """Which candidates become examples, how they are encoded and how episodes are split."""

    tolerance: ToleranceName = "mild"  # a candidate is an example when valid at this tolerance
    solvable_tolerance: ToleranceName = "mild"  # an episode is used when solvable at this one
    windows: WindowCfg = field(default_factory=WindowCfg)
    strategy: StrategyCodecCfg = field(default_factory=StrategyCodecCfg)
    condition: ConditionCfg = field(default_factory=ConditionCfg)
    split_fractions: tuple[float, float, float] = (0.8, 0.1, 0.1)  # train, val, test
    split_seed: int = 0

    def __post_init__(self) -> None:
        _tol_index(self.tolerance)
        _tol_index(self.solvable_tolerance)
        f = self.split_fractions
        if len(f) != 3 or min(f) < 0 or abs(sum(f) - 1.0) > 1e-9:
            raise TrainingDataError(f"split_fractions must be 3 shares summing to 1, got {f}")
        if self.strategy.dct.n_coeffs != self.condition.dct.n_coeffs:
            raise TrainingDataError("strategy and condition must keep the same DCT coefficients")

    def to_dict(self) -> dict[str, Any]:
        return {
            "tolerance": self.tolerance,
            "solvable_tolerance": self.solvable_tolerance,
            "replan_dt_s": self.windows.replan_dt_s,
            "min_remaining_s": self.windows.min_remaining_s,
            "dt_s": self.windows.dt_s,
            "n_coeffs": self.strategy.dct.n_coeffs,
            "preview": self.condition.preview,
            "split_fractions": list(self.split_fractions),
            "split_seed": self.split_seed,
        }


@dataclass(kw_only=True, eq=False)
class StrategyDataset:
    """Examples of (strategy code, condition) with their origin (n examples).

    Attributes:
        x: (n, 128) strategy codes (float32).
        c: (n, 201) conditions (float32).
        episode: (n,) episode index of each example.
        candidate: (n,) candidate index within its episode.
        t0_s: (n,) replan time of the window [s].
        n_samples: (n,) window length in 50 ms samples.
        split: the episode split.
        dataset_id: sha256 over the manifest and the episode files used.
        home: the robot's home frame the codes are relative to.
        cfg: how the examples were made.
        source: the dataset folder, as given.
    """

    x: np.ndarray
    c: np.ndarray
    episode: np.ndarray
    candidate: np.ndarray
    t0_s: np.ndarray
    n_samples: np.ndarray
    split: Split
    dataset_id: str
    home: HomeFrame
    cfg: DatasetCfg
    source: str = ""

    def __len__(self) -> int:
        return len(self.x)

    def mask(self, name: str) -> np.ndarray:
        """Boolean mask (n,) of the examples of split ``name`` (train, val, test)."""
        if name not in SPLITS:
            raise TrainingDataError(f"unknown split {name!r}; splits: {', '.join(SPLITS)}")
        return np.isin(self.episode, getattr(self.split, name))

    def arrays(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """(x, c) of one split."""
        m = self.mask(name)
        return self.x[m], self.c[m]

    def normalizers(self) -> tuple[Normalizer, Normalizer]:
        """Normalisers of codes and conditions fitted on the train split only."""
        x, c = self.arrays("train")
        if len(x) == 0:
            raise TrainingDataError("the train split has no example")
        return Normalizer.fit(x), Normalizer.fit(c)

    def summary(self) -> dict[str, Any]:
        return {
            "id": self.dataset_id,
            "source": self.source,
            "examples": {s: int(self.mask(s).sum()) for s in SPLITS},
            "episodes": {s: len(getattr(self.split, s)) for s in SPLITS},
            "cfg": self.cfg.to_dict(),
        }

    def __repr__(self) -> str:
        ex = {s: int(self.mask(s).sum()) for s in SPLITS}
        return f"StrategyDataset(n={len(self)}, {ex}, id={self.dataset_id[:12]}...)"


def episode_examples(
    result: EpisodeResult,
    task: Task,
    home: HomeFrame,
    cfg: DatasetCfg,
) -> dict[str, np.ndarray]:
    """The examples of one episode: arrays ``x`` (m, 128), ``c`` (m, 201), ``candidate``,
    ``t0_s``, ``n_samples`` (m,) over the candidates valid at ``cfg.tolerance`` and every
    replan time."""
    s_codec = StrategyCodec(cfg.strategy)
    c_codec = ConditionCodec(cfg.condition)
    valid = np.flatnonzero(result.valid[:, _tol_index(cfg.tolerance)])
    out: dict[str, list[np.ndarray]] = {k: [] for k in ("x", "c", "candidate", "t0_s", "n")}
    if len(valid) == 0:
        return {k: np.zeros((0,)) for k in ("x", "c", "candidate", "t0_s", "n_samples")}
    hands = hand_trajectory(task, home, result.t_s)  # (M, 12) on the strategy grid
    for t0 in replan_times(task.duration_s, cfg.windows):
        i0 = window_start(result.t_s, float(t0))
        n = len(result.t_s) - i0
        x = s_codec.encode(result.z_dev[valid, i0:])  # (V, 128)
        # body state at t0: the executed rollout; its plan where the rollout has no sample
        q0 = result.exec_q[valid, window_start(result.exec_t_s, float(t0))].astype(float)
        body = result.z_dev[valid, i0].copy()
        ok = np.all(np.isfinite(q0), axis=1)
        if ok.any():
            body[ok] = home.body_deviation(q0[ok])
        hand_c = c_codec.from_hands(hands[i0:], task.duration_s - float(t0), np.zeros(8))
        c = np.repeat(hand_c[None], len(valid), axis=0)
        c[:, cfg.condition.body_slice] = body
        out["x"].append(x)
        out["c"].append(c)
        out["candidate"].append(valid)
        out["t0_s"].append(np.full(len(valid), float(t0)))
        out["n"].append(np.full(len(valid), n))
    return {
        "x": np.concatenate(out["x"]),
        "c": np.concatenate(out["c"]),
        "candidate": np.concatenate(out["candidate"]),
        "t0_s": np.concatenate(out["t0_s"]),
        "n_samples": np.concatenate(out["n"]),
    }


def _check_home(result: EpisodeResult, home: HomeFrame, episode: int) -> None:
    h = result.meta.get("home", {})
    stored = np.asarray(h.get("p_world_pelvis_m", home.p_world_pelvis_home_m), dtype=float)
    if np.max(np.abs(stored - home.p_world_pelvis_home_m)) > 1e-6:
        raise TrainingDataError(
            f"episode {episode}: its home pelvis {stored.tolist()} differs from the robot's "
            f"{home.p_world_pelvis_home_m.tolist()}"
        )


def build_dataset(
    data_dir: str | os.PathLike[str],
    home: HomeFrame,
    cfg: DatasetCfg | None = None,
    *,
    shard: Shard | None = None,
    episodes: Sequence[int] | None = None,
) -> StrategyDataset:
    """Training examples of an oracle dataset folder.

    Args:
        data_dir: an oracle dataset folder (``manifest.json`` + ``episodes/``).
        home: the home frame of the dataset's robot (refused if the manifest names another).
        cfg: example selection, codecs and split.
        shard: the task shard the dataset was run on; when given, its content hash must equal
            the manifest's and each episode's task is taken from it (and checked against the
            task stored in the episode). Without it, the task stored in each episode is used.
        episodes: restrict to these episode indices (default: every episode file).

    Raises:
        TrainingDataError: another robot, another shard, no solvable episode.
    """
    from ambit_lab.oracle.dataset import done_episodes, read_episode, read_manifest

    cfg = cfg or DatasetCfg()
    root = Path(data_dir)
    manifest = read_manifest(root)
    if manifest.get("robot") != home.robot:
        raise TrainingDataError(
            f"{root}: the dataset is for robot {manifest.get('robot')!r}, not {home.robot!r}"
        )
    if shard is not None and shard.content_sha256 != manifest.get("shard_sha256"):
        raise TrainingDataError(
            f"the shard's content sha256 {shard.content_sha256[:12]}... differs from the "
            f"manifest's shard_sha256 {str(manifest.get('shard_sha256'))[:12]}...: "
            f"not the shard this dataset was run on"
        )
    files = done_episodes(root)
    if episodes is not None:
        files = {i: p for i, p in files.items() if i in set(episodes)}
    digest = hashlib.sha256(json.dumps(manifest, sort_keys=True).encode())
    solvable_i = _tol_index(cfg.solvable_tolerance)
    per_episode: dict[int, dict[str, np.ndarray]] = {}
    for ep, path in sorted(files.items()):
        digest.update(f"{ep}:".encode())
        digest.update(hashlib.sha256(path.read_bytes()).digest())
        result = read_episode(path)
        if not result.valid[:, solvable_i].any():
            continue
        _check_home(result, home, ep)
        task = task_from_dict(result.meta["task"])
        if shard is not None:
            from_shard = shard.task(ep)
            if from_shard.task_id != task.task_id or not np.isclose(
                from_shard.duration_s, task.duration_s
            ):
                raise TrainingDataError(
                    f"episode {ep}: shard task {from_shard.task_id!r} differs from the "
                    f"episode's {task.task_id!r}"
                )
            task = from_shard
        ex = episode_examples(result, task, home, cfg)
        if len(ex["x"]):
            per_episode[ep] = ex
    if not per_episode:
        raise TrainingDataError(
            f"{root}: no solvable episode with a candidate valid at {cfg.tolerance!r} "
            f"({len(files)} episode files)"
        )
    eps = sorted(per_episode)
    split = split_episodes(eps, cfg.split_fractions, cfg.split_seed)
    cat = {k: np.concatenate([per_episode[e][k] for e in eps]) for k in per_episode[eps[0]]}
    return StrategyDataset(
        x=cat["x"].astype(np.float32),
        c=cat["c"].astype(np.float32),
        episode=np.concatenate([np.full(len(per_episode[e]["x"]), e) for e in eps]),
        candidate=cat["candidate"].astype(int),
        t0_s=cat["t0_s"],
        n_samples=cat["n_samples"].astype(int),
        split=split,
        dataset_id=digest.hexdigest(),
        home=home,
        cfg=cfg,
        source=str(data_dir),
    )


def oracle_strategy_windows(
    data_dir: str | os.PathLike[str],
    tolerance: ToleranceName = "mild",
    windows: WindowCfg | None = None,
) -> list[np.ndarray]:
    """Strategy windows (N_i, 8) of every candidate valid at ``tolerance`` at every replan
    time (for the codec's round-trip figures)."""
    from ambit_lab.oracle.dataset import done_episodes, read_episode

    ti = _tol_index(tolerance)
    out = []
    for path in done_episodes(Path(data_dir)).values():
        r = read_episode(path)
        for k in np.flatnonzero(r.valid[:, ti]):
            for t0 in replan_times(float(r.meta["task"]["duration_s"]), windows):
                out.append(r.z_dev[k, window_start(r.t_s, float(t0)) :])
    return out


__all__ = [
    "SPLITS",
    "DatasetCfg",
    "Split",
    "StrategyDataset",
    "build_dataset",
    "codec_roundtrip",
    "episode_examples",
    "find_shard",
    "oracle_strategy_windows",
    "split_episodes",
]


def find_shard(
    data_dir: str | os.PathLike[str], shard_dir: str | os.PathLike[str] | None = None
) -> Shard | None:
    """The task shard of an oracle dataset: ``shard_dir`` when given (it must exist), else the
    manifest's ``shard_path`` tried as given, against the working directory, and against the
    dataset folder and its parents. None when the manifest's shard is nowhere to be found
    (each episode file stores its task, so training still works; regenerate the shard with
    ``ambit tasks make`` to check it). A shard whose hash differs from the manifest's raises
    :class:`TrainingDataError`."""
    from ambit_lab.oracle.dataset import read_manifest
    from ambit_lab.tasks import read_shard

    root = Path(data_dir)
    manifest = read_manifest(root)
    if shard_dir is not None:
        candidates = [Path(shard_dir)]
        if not candidates[0].is_dir():
            raise TrainingDataError(f"{shard_dir}: no such shard folder")
    else:
        rel = Path(str(manifest.get("shard_path", "")))
        if not str(rel):
            return None
        candidates = [rel] + [p / rel for p in [root.resolve(), *root.resolve().parents]]
    for cand in candidates:
        if cand.is_dir():
            shard = read_shard(cand)
            if shard.content_sha256 != manifest.get("shard_sha256"):
                raise TrainingDataError(
                    f"{cand}: shard content sha256 {shard.content_sha256[:12]}... differs from "
                    f"the dataset manifest's {str(manifest.get('shard_sha256'))[:12]}..."
                )
            return shard
    return None


def codec_roundtrip(
    data_dir: str | os.PathLike[str], tolerance: ToleranceName = "mild"
) -> dict[str, Any]:
    """The strategy codec's round-trip errors (mm, deg) on the oracle strategies of a dataset
    valid at ``tolerance``: over the windows at every replan time (what the models are trained
    on) and over the whole episodes (t0 = 0)."""
    from ambit_lab.codec import roundtrip_errors

    windows = oracle_strategy_windows(data_dir, tolerance)
    whole = oracle_strategy_windows(data_dir, tolerance, WindowCfg(replan_dt_s=1e3))
    return {
        "data": str(data_dir),
        "tolerance": tolerance,
        "windows_at_every_replan_time": roundtrip_errors(windows).to_dict(),
        "whole_episode_windows": roundtrip_errors(whole).to_dict(),
    }
