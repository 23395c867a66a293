"""B3, the per-pose CVAE replanned every 50 ms: training on the demo oracle data (real torch),
sampling, the checkpoint and its refusals, and closed-loop runs in full MuJoCo dynamics."""

from __future__ import annotations

import dataclasses
import json
import math
import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
import torch

from ambit_lab.codec import HomeFrame
from ambit_lab.learn import CheckpointError, CheckpointMismatchError, TrainCfg, load_checkpoint
from ambit_lab.model import Robot
from ambit_lab.oracle.dataset import done_episodes, read_episode
from ambit_lab.planner.baselines.b3 import (
    B3_KIND,
    B3Model,
    B3Pairs,
    B3TrainCfg,
    b3_pairs,
    fit_b3,
)
from ambit_lab.planner.methods import MethodCfg, run_method
from ambit_lab.tasks import Task, save_task_file, task_from_dict
from tests.planner.conftest import CKPT

DEMO = Path(__file__).resolve().parents[2] / "data" / "r1_demo"
AMBIT = str(Path(sys.executable).parent / "ambit")


@pytest.fixture(scope="module", autouse=True)
def _one_thread() -> Iterator[None]:
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


@pytest.fixture(scope="module")
def pairs(r1: Robot) -> B3Pairs:
    return b3_pairs(r1, DEMO, "mild", stride=4)


@pytest.fixture(scope="module")
def model(r1: Robot, pairs: B3Pairs) -> B3Model:
    """B3 trained on the demo pairs with the default episode split (a second or two)."""
    train = TrainCfg(max_epochs=20, batch_size=256, lr=3e-3, patience=5)
    return fit_b3(pairs, HomeFrame.from_robot(r1), B3TrainCfg(stride=4, train=train))


@pytest.fixture(scope="module")
def ckpt(model: B3Model, tmp_path_factory: pytest.TempPathFactory) -> Path:
    return model.save(tmp_path_factory.mktemp("b3") / "b3.pt")


def _task(episode: int) -> Task:
    return task_from_dict(read_episode(done_episodes(DEMO)[episode]).meta["task"])


def test_b3_pairs_are_executed_states_of_valid_candidates(pairs: B3Pairs) -> None:
    """Pairs come from the demo episodes that have a candidate valid at mild (8 of 9: not
    episode 1), are finite, and start at home: at t = 0 target and body deviation are zero."""
    assert pairs.c.shape == (len(pairs), 12) and pairs.x.shape == (len(pairs), 8)
    assert sorted(set(pairs.episode.tolist())) == [0, 5, 7, 8, 11, 16, 18, 19]
    assert np.all(np.isfinite(pairs.c)) and np.all(np.isfinite(pairs.x))
    at_start = np.all(pairs.c == 0.0, axis=1)
    assert at_start.any() and np.abs(pairs.x[at_start]).max() < 0.01
    assert len(pairs.dataset_id) == 64


def test_b3_cvae_overfits_a_tiny_data_set(r1: Robot, pairs: B3Pairs) -> None:
    """On 200 pairs of one episode, trained on all of them, the min-over-5 loss with beta
    1e-2 falls by more than 10x (the CVAE can fit what it is given)."""
    tiny = pairs.subset(np.flatnonzero(pairs.episode == 0)[:200])
    cfg = B3TrainCfg(
        split_fractions=(1.0, 0.0, 0.0),
        train=TrainCfg(max_epochs=200, batch_size=256, lr=3e-3, patience=200),
    )
    fitted = fit_b3(tiny, HomeFrame.from_robot(r1), cfg)
    loss = fitted.payload["train"]["train_loss"]
    assert len(loss) == 200
    assert loss[-1] < loss[0] / 10, (loss[0], loss[-1])
    assert fitted.payload["model_cfg"] == {
        "latent_dims": 4,
        "hidden": 128,
        "layers": 2,
        "beta": 1e-2,
        "n_recon_samples": 5,
    }


def test_b3_splits_by_episode_and_stops_on_validation(model: B3Model, pairs: B3Pairs) -> None:
    """Train, validation and test episodes are disjoint and cover the data; the examples are
    counted per split; the kept weights are those of the best validation epoch."""
    split = model.payload["split"]
    tr, va, te = (set(split[k]) for k in ("train", "val", "test"))
    assert tr and va and te and not (tr & va or tr & te or va & te)
    assert tr | va | te == set(pairs.episode.tolist())
    ex = model.payload["data"]["examples"]
    assert ex["train"] == np.isin(pairs.episode, list(tr)).sum()
    assert ex["val"] == np.isin(pairs.episode, list(va)).sum()
    t = model.payload["train"]
    assert t["best_val_loss"] == min(t["val_loss"])
    assert t["val_loss"][t["best_epoch"]] == t["best_val_loss"]
    assert t["stopped_early"] or t["epochs"] == 20


def test_b3_sampling_is_deterministic_for_a_seed(model: B3Model) -> None:
    """The same seed draws the same poses; another seed draws other ones."""
    c = model.condition(_task(0), 1.0)

    def draw(seed: int) -> np.ndarray:
        return model.sample(c, 8, torch.Generator().manual_seed(seed))

    a, b, other = draw(3), draw(3), draw(4)
    assert a.shape == (1, 8, 8)
    assert np.array_equal(a, b) and not np.allclose(a, other)


def test_b3_different_targets_give_different_poses(model: B3Model) -> None:
    """The hands at home and the hands 20 cm forward and 15 cm down give body poses that
    differ by centimetres (the mean of 32 samples, same noise)."""
    home = np.zeros(12)
    reach = np.zeros(12)
    reach[[0, 6]] = 0.2  # both hands forward [m]
    reach[[2, 8]] = -0.15  # and down [m]
    a = model.sample(home, 32, torch.Generator().manual_seed(0))[0].mean(0)
    b = model.sample(reach, 32, torch.Generator().manual_seed(0))[0].mean(0)
    assert np.linalg.norm(a[:3] - b[:3]) > 0.01, (a, b)


def test_b3_checkpoint_round_trips_and_refuses_a_mismatch(
    model: B3Model, ckpt: Path, tmp_path: Path
) -> None:
    """The checkpoint loads with weights_only and samples the same; it records robot, dims,
    kind, normalisation, data set id and git revision; another robot, the former MLP kind,
    a strategy checkpoint and other dims are refused naming the field; the strategy loader
    refuses a B3 checkpoint."""
    raw = torch.load(ckpt, map_location="cpu", weights_only=True)
    assert raw["kind"] == B3_KIND and raw["robot"] == "r1"
    assert raw["dims"] == {"x": 8, "condition": 12}
    assert len(raw["normalizer"]["x"]["mean"]) == 8 and len(raw["normalizer"]["c"]["std"]) == 12
    assert raw["data"]["id"] == model.payload["data"]["id"] and len(raw["data"]["id"]) == 64
    assert "git_revision" in raw["provenance"]
    loaded = B3Model.load(ckpt, robot="r1")
    c = np.full(12, 0.05)
    a = model.sample(c, 4, torch.Generator().manual_seed(1))
    b = loaded.sample(c, 4, torch.Generator().manual_seed(1))
    assert np.array_equal(a, b)

    with pytest.raises(CheckpointMismatchError, match="'robot'") as err:
        B3Model.load(ckpt, robot="g1")
    assert err.value.field == "robot"
    old = tmp_path / "mlp.pt"
    torch.save({"kind": "b3_per_pose_mlp", "hidden": 128, "state_dict": {}}, old)
    with pytest.raises(CheckpointMismatchError, match="b3_per_pose_mlp") as err:
        B3Model.load(old)
    assert err.value.field == "kind"
    with pytest.raises(CheckpointMismatchError, match="'cvae'") as err:
        B3Model.load(CKPT)
    assert err.value.field == "kind"
    bad = tmp_path / "dims.pt"
    torch.save({**raw, "dims": {"x": 8, "condition": 201}}, bad)
    with pytest.raises(CheckpointMismatchError) as err:
        B3Model.load(bad)
    assert err.value.field == "dims.condition"
    with pytest.raises(CheckpointError, match="unknown model kind"):
        load_checkpoint(ckpt)


def test_run_method_b3_replans_every_50_ms_and_reports_switches(
    r1: Robot, model: B3Model, ckpt: Path
) -> None:
    """On the demo's held-out test episode, ``run_method(method="b3")`` samples 8 poses every
    50 ms, executes in full dynamics and reports its updates and switches; the same seed gives
    the same rollout, bit for bit."""
    task = _task(model.payload["split"]["test"][0])
    cfg = MethodCfg(method="b3", ckpt=ckpt, seed=7)
    rec, s = run_method(r1, task, cfg)
    steps = len(rec) - 1  # 10 ms control steps; an update every fifth
    assert steps > 400 and s["method"] == "b3"
    assert s["updates"] == s["plans"] == math.ceil(steps / 5)
    assert s["samples_per_update"] == 8 and s["seed"] == 7
    assert 0 <= s["switches"] <= s["updates"] and s["fallbacks"] == 0
    assert "validity" in s and "success_mild" in s
    rec2, s2 = run_method(r1, task, dataclasses.replace(cfg))
    assert s2["switches"] == s["switches"] and np.array_equal(rec2.q, rec.q)


def test_cli_train_b3_and_rollout_b3(tmp_path: Path) -> None:
    """`ambit train-b3` writes a checkpoint and its JSON summary; `ambit rollout --mode b3
    --ckpt` runs it and prints the switches (real subprocesses)."""
    env = {**os.environ, "COLUMNS": "200"}
    out = tmp_path / "b3.pt"
    args = ["--data", str(DEMO), "--out", str(out), "--epochs", "2", "--stride", "8", "--json"]
    done = subprocess.run(
        [AMBIT, "train-b3", *args], capture_output=True, text=True, timeout=300, env=env
    )
    assert done.returncode == 0, done.stderr
    info = json.loads(done.stdout)
    assert info["epochs"] == 2 and info["pairs"] > 1000 and "epoch    1" in done.stderr
    summary = json.loads(out.with_suffix(".json").read_text())
    assert summary["kind"] == B3_KIND and summary["provenance"]["git_revision"]
    task_file = tmp_path / "task.json"
    save_task_file(_task(19), task_file)
    rollout = ["--mode", "b3", "--ckpt", str(out), "--task-file", str(task_file), "--json"]
    done = subprocess.run(
        [AMBIT, "rollout", *rollout],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
    )
    assert done.returncode == 0, done.stderr
    d = json.loads(done.stdout)
    assert d["method"] == "b3" and d["updates"] > 0 and "switches" in d
