"""B3, a per-pose generative whole-body IK sampler replanned every 50 ms with smoothing (paper
Sec. V, after per-pose generative IK samplers): a CVAE over the pelvis and waist state
conditioned on the *current* commanded hand target only, so it is blind to the future.

Model: the project's CVAE (:class:`~ambit_lab.learn.Cvae`, the same encoder, decoder and loss as
the strategy CVAE, instantiated with other dimensions) over x = the body deviation from home (8:
pelvis position [m], rotation vector [rad], waist [rad], the strategy coordinates of
:meth:`~ambit_lab.codec.HomeFrame.body_deviation`) conditioned on c = the commanded hand pose
relative to the initial hand poses (12: per hand the position offset [m] and rotation vector
[rad], :func:`~ambit_lab.codec.hand_trajectory`). Latent 4-D (a pose has 8 numbers, not 128),
two hidden layers of 128, min-over-5 reconstruction loss, beta = 1e-2 (the paper's loss). Both
are standardised with statistics fitted on the training split and stored with the weights.

Training pairs are the *executed* states of the oracle's valid candidates (at the chosen
tolerance), every ``stride``-th 50 ms sample of every such rollout, with the target commanded
at that time. Episodes are split by :func:`~ambit_lab.learn.split_episodes` (the solvable
episodes at the tolerance, with the split seed: the same split as the strategy models'
data set at the same tolerance and seed), and training stops early on the validation split
(:func:`~ambit_lab.learn.train_model`).

Runtime: every 50 ms B3 draws ``n_samples`` poses for the current target from a generator
seeded with the run's seed, and keeps the one closest (in normalised units) to the current
filtered pose. Independent draws per step would jump between the modes of the per-pose
distribution; picking the nearest sample is what makes a per-pose sampler temporally
consistent. An exponential filter (``alpha`` per update) smooths the picks; the soft-mode
tracker follows a short reference from the current reference state to the filtered pose over
the next 50 ms, then holds it. A *switch* is an update whose picked sample jumps from the
previous pick by more than 1 cm (pelvis position) or 3 deg (pelvis rotation, or a waist
joint): the sampler changing its mind, which the filter then smooths (the filtered pose itself
moves less than 0.2 m/s, so it never jumps that far in 50 ms).

Checkpoint: a ``torch.save`` of plain types and tensors (loads with
``torch.load(weights_only=True)``) with the fields of :mod:`ambit_lab.learn.checkpoint`
(schema, kind, model config, weights, robot and home frame, dims, data set id and split,
normalisers, training history, provenance with the git revision); :meth:`B3Model.load`
refuses another kind (the former per-pose MLP, a strategy checkpoint), another robot or other
dimensions, naming the field.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import torch

from ambit_lab.codec import HomeFrame, Normalizer, hand_trajectory
from ambit_lab.control.body_reference import HoldReference, PlanReference
from ambit_lab.control.model_changes import ModelChange
from ambit_lab.control.record import RolloutRecord
from ambit_lab.control.simulation import RolloutCfg, Simulation
from ambit_lab.control.strategy import Strategy
from ambit_lab.control.tolerance import tolerance_column
from ambit_lab.learn import (
    CheckpointError,
    CheckpointMismatchError,
    Cvae,
    CvaeCfg,
    EpochStats,
    TrainCfg,
    TrainingDataError,
    split_episodes,
    train_model,
)
from ambit_lab.learn.checkpoint import CHECKPOINT_KEYS
from ambit_lab.model import Robot
from ambit_lab.provenance import provenance
from ambit_lab.tasks import Shard, Task, task_from_dict
from ambit_lab.tasks.atomic import atomic_write

B3_KIND = "b3_per_pose_cvae"
B3_SCHEMA = 1
X_DIMS = 8  # body deviation from home: pelvis position 3, rotation vector 3, waist 2
C_DIMS = 12  # commanded hand poses: per hand position offset 3, rotation vector 3
UPDATE_S = 0.05  # replanning period [s]
SWITCH_POS_M = 0.01
SWITCH_ROT_RAD = math.radians(3.0)


def _model_cfg() -> CvaeCfg:
    return CvaeCfg(latent_dims=4, hidden=128, layers=2)  # beta 1e-2, min over 5: the defaults


def _train_cfg() -> TrainCfg:
    return TrainCfg(max_epochs=200, batch_size=512, lr=1e-3, patience=20)


@dataclass(frozen=True, kw_only=True)
class B3TrainCfg:
    """Training of the per-pose CVAE: which pairs, the model and the optimisation.

    Attributes:
        tolerance: candidates valid at this tolerance give the pairs.
        stride: every stride-th 50 ms sample of each rollout (neighbouring pairs repeat).
        model: the CVAE (latent 4, 2 x 128, beta 1e-2, min over 5).
        train: minibatch Adam with early stopping on the validation split (``train.seed``:
            initialisation, batches and the loss's noise).
        split_fractions: train / validation / test shares of the episodes.
        split_seed: the episode split's seed.
    """

    tolerance: str = "mild"
    stride: int = 2
    model: CvaeCfg = field(default_factory=_model_cfg)
    train: TrainCfg = field(default_factory=_train_cfg)
    split_fractions: tuple[float, float, float] = (0.8, 0.1, 0.1)
    split_seed: int = 0

    def __post_init__(self) -> None:
        tolerance_column(self.tolerance)  # an unknown name raises, listing the valid ones
        if self.stride < 1:
            raise TrainingDataError(f"stride: must be >= 1; got {self.stride}")

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True, kw_only=True)
class B3RunCfg:
    """The runtime of B3 (50 ms updates).

    Attributes:
        n_samples: poses drawn per update; the one nearest the filtered pose is kept.
        alpha: exponential-filter gain per update [-].
    """

    n_samples: int = 8
    alpha: float = 0.3

    def __post_init__(self) -> None:
        if self.n_samples < 1:
            raise ValueError(f"n_samples: must be >= 1; got {self.n_samples}")
        if not 0.0 < self.alpha <= 1.0:
            raise ValueError(f"alpha: must be in (0, 1]; got {self.alpha}")


@dataclass(frozen=True, kw_only=True, eq=False)
class B3Pairs:
    """Training pairs of B3.

    Attributes:
        c: (M, 12) commanded hand poses relative to the initial hand poses.
        x: (M, 8) executed body deviations from home at the same times.
        episode: (M,) the episode of each pair.
        dataset_id: sha256 over the manifest and every episode file (as
            :func:`~ambit_lab.learn.build_dataset` computes it).
        source: the data set folder.
    """

    c: np.ndarray
    x: np.ndarray
    episode: np.ndarray
    dataset_id: str
    source: str

    def __len__(self) -> int:
        return len(self.x)

    def subset(self, mask: np.ndarray) -> B3Pairs:
        """The pairs selected by a boolean mask or index array (same id and source)."""
        return B3Pairs(
            c=self.c[mask],
            x=self.x[mask],
            episode=self.episode[mask],
            dataset_id=self.dataset_id,
            source=self.source,
        )


def b3_pairs(
    robot: Robot,
    data_dir: str | os.PathLike[str],
    tolerance: str = "mild",
    stride: int = 1,
    shard: Shard | None = None,
) -> B3Pairs:
    """Training pairs from an oracle data set, read one episode file at a time.

    Args:
        robot: the data set's robot (a manifest for another robot is refused).
        data_dir: the oracle data set folder.
        tolerance: candidates valid at this tolerance give pairs.
        stride: every stride-th 50 ms sample of each rollout.
        shard: the task shard the data set was run on; when given, its hash must equal the
            manifest's and each episode's task must match it.

    Raises:
        TrainingDataError: another robot or shard, or no valid candidate at ``tolerance``.
    """
    from ambit_lab.oracle.dataset import done_episodes, read_episode, read_manifest

    home = HomeFrame.from_robot(robot)
    root = Path(data_dir)
    manifest = read_manifest(root)
    if manifest.get("robot") != robot.name:
        raise TrainingDataError(
            f"{root}: the dataset is for robot {manifest.get('robot')!r}, not {robot.name!r}"
        )
    if shard is not None and shard.content_sha256 != manifest.get("shard_sha256"):
        raise TrainingDataError(
            f"the shard's content sha256 {shard.content_sha256[:12]}... differs from the "
            f"manifest's shard_sha256 {str(manifest.get('shard_sha256'))[:12]}..."
        )
    col = tolerance_column(tolerance)
    digest = hashlib.sha256(json.dumps(manifest, sort_keys=True).encode())
    cs, xs, eps = [], [], []
    files = done_episodes(root)
    for ep, path in sorted(files.items()):
        digest.update(f"{ep}:".encode())
        digest.update(hashlib.sha256(path.read_bytes()).digest())
        result = read_episode(path)
        valid = np.flatnonzero(result.valid[:, col])
        if not len(valid):
            continue
        task = task_from_dict(result.meta["task"])
        if shard is not None:
            from_shard = shard.task(ep)
            if from_shard.task_id != task.task_id:
                raise TrainingDataError(
                    f"episode {ep}: shard task {from_shard.task_id!r} differs from the "
                    f"episode's {task.task_id!r}"
                )
            task = from_shard
        c_ep = hand_trajectory(task, home, result.exec_t_s)[::stride]  # (E', 12)
        for k in valid:
            q = result.exec_q[k, ::stride].astype(float)  # (E', nq)
            ok = np.all(np.isfinite(q), axis=1)
            cs.append(c_ep[ok])
            xs.append(home.body_deviation(q[ok]))
            eps.append(np.full(int(ok.sum()), ep))
    if not xs:
        raise TrainingDataError(
            f"{root}: no valid candidate at {tolerance} to train B3 on ({len(files)} episodes)"
        )
    return B3Pairs(
        c=np.concatenate(cs),
        x=np.concatenate(xs),
        episode=np.concatenate(eps),
        dataset_id=digest.hexdigest(),
        source=str(data_dir),
    )


def _check_payload(p: dict[str, Any], robot: str | None) -> None:
    """Raise :class:`CheckpointMismatchError` naming the first field that differs."""
    if p.get("kind") != B3_KIND:
        raise CheckpointMismatchError("kind", B3_KIND, p.get("kind"))
    missing = [k for k in CHECKPOINT_KEYS if k not in p]
    if missing:
        raise CheckpointError(f"not a B3 checkpoint: missing {missing}")
    if p["schema"] != B3_SCHEMA:
        raise CheckpointMismatchError("schema", B3_SCHEMA, p["schema"])
    if robot is not None and p["robot"] != robot:
        raise CheckpointMismatchError("robot", robot, p["robot"])
    home = p["home"].get("robot") if isinstance(p["home"], dict) else None
    if home != p["robot"]:
        raise CheckpointMismatchError("home.robot", p["robot"], home)
    for name, value in (("x", X_DIMS), ("condition", C_DIMS)):
        if p["dims"].get(name) != value:
            raise CheckpointMismatchError(f"dims.{name}", value, p["dims"].get(name))


class B3Model:
    """The per-pose CVAE with its normalisers and home frame (robot-free sampling).

    Attributes:
        payload: the checkpoint dict (see the module docstring).
        home: the robot's home frame.
        x_normalizer, c_normalizer: standardisation of poses (8) and targets (12).
        cvae: the network, in eval mode.
    """

    def __init__(self, payload: dict[str, Any], *, robot: str | None = None) -> None:
        _check_payload(payload, robot)
        self.payload = payload
        self.home = HomeFrame.from_dict(payload["home"])
        self.x_normalizer = Normalizer.from_dict(payload["normalizer"]["x"])
        self.c_normalizer = Normalizer.from_dict(payload["normalizer"]["c"])
        self.cvae = Cvae(X_DIMS, C_DIMS, CvaeCfg(**payload["model_cfg"]))
        self.cvae.load_state_dict(payload["state_dict"])
        self.cvae.eval()
        self._x_mean = torch.tensor(np.array(self.x_normalizer.mean), dtype=torch.float32)
        self._x_std = torch.tensor(np.array(self.x_normalizer.std), dtype=torch.float32)

    @property
    def robot(self) -> str:
        return self.home.robot

    def condition(self, task: Task, t_s: float) -> np.ndarray:
        """The commanded hand pose (12,) of ``task`` at time ``t_s``."""
        return hand_trajectory(task, self.home, np.array([t_s]))[0]

    @torch.no_grad()
    def sample(self, c: np.ndarray, n: int, generator: torch.Generator) -> np.ndarray:
        """Body deviations (B, n, 8) for commanded hand poses c (B, 12), n draws each."""
        cn = torch.as_tensor(self.c_normalizer.normalize(np.atleast_2d(c)), dtype=torch.float32)
        xn = self.cvae.sample(cn, n, generator)  # (B, n, 8), normalised
        return (xn * self._x_std + self._x_mean).double().numpy()

    def nearest(self, samples: np.ndarray, z: np.ndarray) -> int:
        """Index of the sample (n, 8) nearest to pose z (8,), in normalised units."""
        d = (np.asarray(samples) - z) / self.x_normalizer.std
        return int(np.argmin((d**2).sum(axis=-1)))

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the checkpoint atomically."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write(path, lambda tmp: torch.save(self.payload, tmp))
        return path

    @classmethod
    def load(cls, path: str | os.PathLike[str], *, robot: str | None = None) -> B3Model:
        """Read a B3 checkpoint with ``torch.load(weights_only=True)``.

        Raises:
            CheckpointError: a missing or unreadable file, or not a checkpoint dict.
            CheckpointMismatchError: another kind (e.g. the former per-pose MLP
                ``b3_per_pose_mlp``), schema, robot or dims, naming the field.
        """
        try:
            payload = torch.load(Path(path), map_location="cpu", weights_only=True)
        except FileNotFoundError:
            raise CheckpointError(f"{path}: no such B3 checkpoint file") from None
        except Exception as err:  # pickle errors, zip errors, weights_only refusals
            raise CheckpointError(
                f"{path}: unreadable B3 checkpoint ({type(err).__name__}: {err})"
            ) from None
        if not isinstance(payload, dict):
            raise CheckpointError(f"{path}: not a B3 checkpoint (a {type(payload).__name__})")
        return cls(payload, robot=robot)

    def __repr__(self) -> str:
        return (
            f"B3Model(robot={self.robot!r}, latent={self.payload['model_cfg']['latent_dims']}, "
            f"pairs={self.payload['data']['pairs']}, data={self.payload['data']['id'][:12]}...)"
        )


def fit_b3(
    pairs: B3Pairs,
    home: HomeFrame,
    cfg: B3TrainCfg | None = None,
    on_epoch: Callable[[EpochStats], None] | None = None,
) -> B3Model:
    """Split the pairs by episode, standardise with the train statistics and train the CVAE
    with early stopping on the validation split (the train split when it has none);
    deterministic for ``cfg.train.seed`` and ``cfg.split_seed``."""
    cfg = cfg or B3TrainCfg()
    split = split_episodes(np.unique(pairs.episode).tolist(), cfg.split_fractions, cfg.split_seed)
    tr = np.isin(pairs.episode, split.train)
    va = np.isin(pairs.episode, split.val)
    x_norm, c_norm = Normalizer.fit(pairs.x[tr]), Normalizer.fit(pairs.c[tr])
    torch.manual_seed(cfg.train.seed)
    cvae = Cvae(X_DIMS, C_DIMS, cfg.model)
    result = train_model(
        cvae,
        x_norm.normalize(pairs.x[tr]),
        c_norm.normalize(pairs.c[tr]),
        x_norm.normalize(pairs.x[va]),
        c_norm.normalize(pairs.c[va]),
        cfg.train,
        on_epoch,
    )
    payload: dict[str, Any] = {
        "schema": B3_SCHEMA,
        "kind": B3_KIND,
        "model_cfg": cfg.model.to_dict(),
        "state_dict": {k: v.detach().cpu().clone() for k, v in cvae.state_dict().items()},
        "robot": home.robot,
        "home": home.to_dict(),
        "dims": {"x": X_DIMS, "condition": C_DIMS},
        "data": {
            "id": pairs.dataset_id,
            "source": pairs.source,
            "tolerance": cfg.tolerance,
            "stride": cfg.stride,
            "pairs": len(pairs),
            "examples": {"train": int(tr.sum()), "val": int(va.sum())},
        },
        "split": split.to_dict(),
        "normalizer": {"x": x_norm.to_dict(), "c": c_norm.to_dict()},
        "train": {"cfg": cfg.train.to_dict(), **result.to_dict()},
        "provenance": provenance(seed=cfg.train.seed, b3=cfg.to_dict()),
    }
    return B3Model(payload)


def train_b3(
    robot: Robot,
    data_dir: str | os.PathLike[str],
    cfg: B3TrainCfg | None = None,
    *,
    shard: Shard | None = None,
    on_epoch: Callable[[EpochStats], None] | None = None,
) -> B3Model:
    """The pairs of an oracle data set (:func:`b3_pairs`), then :func:`fit_b3`."""
    cfg = cfg or B3TrainCfg()
    pairs = b3_pairs(robot, data_dir, cfg.tolerance, cfg.stride, shard)
    return fit_b3(pairs, HomeFrame.from_robot(robot), cfg, on_epoch)


def run_b3(
    robot: Robot,
    task: Task,
    model: B3Model,
    *,
    run: B3RunCfg | None = None,
    seed: int = 0,
    cfg: RolloutCfg | None = None,
    changes: tuple[ModelChange, ...] = (),
) -> tuple[RolloutRecord, dict[str, Any]]:
    """Execute ``task`` with B3 in full dynamics (soft mode); the record and its counts.

    Deterministic for ``seed``: the samples come from a generator seeded with it.
    """
    if model.robot != robot.name:
        raise CheckpointMismatchError("robot", robot.name, model.robot)
    run = run or B3RunCfg()
    gen = torch.Generator().manual_seed(seed)
    sim = Simulation(robot, "soft", executor="torque", cfg=cfg, changes=changes)
    sim.reset(task)
    dt = sim.dt_s
    home = model.home
    every = max(1, round(UPDATE_S / dt))
    ref: Any = HoldReference(sim.ik.body_state(robot.q_home))
    z_f = np.zeros(8)  # the filtered pose
    z_ref = np.zeros(8)  # the reference's pose at the update time
    updates = switches = 0
    last_pick = np.zeros(8)
    R_home = np.asarray(home.R_world_pelvis_home)
    args = (np.asarray(home.p_world_pelvis_home_m), R_home, np.asarray(home.waist_home_rad))
    while not sim.done:
        k = sim.k
        t = float(sim.t[k])
        if k % every == 0:
            samples = model.sample(model.condition(task, t), run.n_samples, gen)[0]  # (n, 8)
            pick = samples[model.nearest(samples, z_f)]
            z_f = z_f + run.alpha * (pick - z_f)
            if updates and (
                np.linalg.norm(pick[:3] - last_pick[:3]) > SWITCH_POS_M
                or np.linalg.norm(pick[3:6] - last_pick[3:6]) > SWITCH_ROT_RAD
                or np.abs(pick[6:8] - last_pick[6:8]).max() > SWITCH_ROT_RAD
            ):
                switches += 1
            last_pick = pick
            updates += 1
            state = ref.at(t)
            z_ref[:3] = state.T_world_pelvis[:3, 3] - args[0]
            z_ref[3:6] = pin.log3(state.T_world_pelvis[:3, :3] @ R_home.T)
            z_ref[6:8] = state.waist_rad - args[2]
            ts = t + UPDATE_S * np.arange(3)
            plan = Strategy(ts, np.stack([z_ref, z_f, z_f]), *args)
            ref = PlanReference(plan, dt, t_end_s=ts[-1] + dt, t_start_s=t)
        sim.step(ref)
    info = {
        "updates": updates,
        "switches": switches,
        "plans": updates,
        "fallbacks": 0,
        "samples_per_update": run.n_samples,
        "seed": seed,
    }
    return sim.record(baseline="b3", b3=info), info


__all__ = [
    "B3_KIND",
    "B3Model",
    "B3Pairs",
    "B3RunCfg",
    "B3TrainCfg",
    "b3_pairs",
    "fit_b3",
    "run_b3",
    "train_b3",
]
