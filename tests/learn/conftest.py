"""Fixtures of the learning tests: the R1 home frame, the examples of data/r1_demo and a tiny
normalised training set (16 examples) for overfitting checks."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from ambit_lab.codec import HomeFrame
from ambit_lab.learn import StrategyDataset, build_dataset
from ambit_lab.model import Robot

DEMO = Path(__file__).resolve().parents[2] / "data" / "r1_demo"


@pytest.fixture(autouse=True, scope="session")
def _one_thread() -> None:
    torch.set_num_threads(1)


@pytest.fixture(scope="session")
def r1_home(r1: Robot) -> HomeFrame:
    return HomeFrame.from_robot(r1)


@pytest.fixture(scope="session")
def demo_dataset(r1_home: HomeFrame) -> StrategyDataset:
    return build_dataset(DEMO, r1_home)


@pytest.fixture(scope="session")
def tiny(demo_dataset: StrategyDataset) -> tuple[np.ndarray, np.ndarray]:
    """16 normalised training examples (x (16, 128), c (16, 201)), float32."""
    x_norm, c_norm = demo_dataset.normalizers()
    x, c = demo_dataset.arrays("train")
    idx = np.random.default_rng(0).choice(len(x), 16, replace=False)
    return (
        x_norm.normalize(x[idx]).astype(np.float32),
        c_norm.normalize(c[idx]).astype(np.float32),
    )


def sample_error(model: torch.nn.Module, x: np.ndarray, c: np.ndarray, k: int = 8) -> float:
    """Mean squared distance of k samples per condition to that condition's training code."""
    with torch.no_grad():
        s = model.sample(torch.tensor(c), k, torch.Generator().manual_seed(0))  # type: ignore[operator]
    return float(((s - torch.tensor(x)[:, None]) ** 2).mean())


@pytest.fixture(scope="session")
def small_ckpt(demo_dataset: StrategyDataset, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A small CVAE trained for 2 epochs on the demo data, written to a file."""
    from ambit_lab.learn import TrainCfg, save_checkpoint, train_on_dataset

    ckpt, _ = train_on_dataset(
        demo_dataset,
        "cvae",
        model_cfg={"hidden": 32, "layers": 1},
        cfg=TrainCfg(max_epochs=2, batch_size=512),
    )
    return save_checkpoint(ckpt, tmp_path_factory.mktemp("ckpt") / "cvae.pt")
