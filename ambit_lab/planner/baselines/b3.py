"""B3, a per-pose whole-body IK model replanned every 50 ms with smoothing (paper Sec. V,
after per-pose generative IK samplers): blind to the future, it maps the *current* commanded
hand target to a pelvis and waist state.

Model: an MLP (12 -> 128 -> 128 -> 8, SiLU) from the commanded hand pose relative to the
initial hand poses at time t (12: per hand the position offset [m] and rotation vector
[rad], :func:`~ambit_lab.codec.hand_trajectory`) to the body deviation from home (8: the strategy
coordinates). A deterministic regressor, not a CVAE: the project's choice for a baseline that
only needs one pose per step (its mean is what a per-pose sampler's smoothing converges to).
Training pairs are the *executed* states of the oracle's valid candidates (at the chosen
tolerance), every 50 ms sample of every such rollout, with the target commanded at that time.

Runtime: every 50 ms the model predicts the body pose for the current target; an exponential
filter (``alpha`` per update) smooths the predictions; the soft-mode tracker follows a short
reference from the current reference state to the filtered pose over the next 50 ms, then
holding it. An update whose filtered pose moves more than 1 cm or 3 deg from the previous one
counts as a switch.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import torch
from torch import nn

from ambit_lab.codec import HomeFrame, hand_trajectory
from ambit_lab.control.body_reference import HoldReference, PlanReference
from ambit_lab.control.model_changes import ModelChange
from ambit_lab.control.record import RolloutRecord
from ambit_lab.control.simulation import RolloutCfg, Simulation
from ambit_lab.control.strategy import Strategy
from ambit_lab.control.tolerance import tolerance_column
from ambit_lab.model import Robot
from ambit_lab.oracle.dataset import load_dataset
from ambit_lab.planner.exceptions import PlannerError
from ambit_lab.tasks import task_from_dict

B3_KIND = "b3_per_pose_mlp"
UPDATE_S = 0.05  # replanning period [s]
SWITCH_POS_M = 0.01
SWITCH_ROT_RAD = math.radians(3.0)


@dataclass(frozen=True, kw_only=True)
class B3TrainCfg:
    """Training of the per-pose model."""

    tolerance: str = "mild"  # candidates valid at this tolerance give the pairs
    hidden: int = 128
    epochs: int = 300
    lr: float = 3e-3
    stride: int = 2  # every stride-th 50 ms sample of each rollout (pairs this close repeat)
    seed: int = 0


def _mlp(hidden: int) -> nn.Module:
    return nn.Sequential(
        nn.Linear(12, hidden),
        nn.SiLU(),
        nn.Linear(hidden, hidden),
        nn.SiLU(),
        nn.Linear(hidden, 8),
    )


class B3Model:
    """The per-pose MLP with its normalisation and home frame."""

    def __init__(self, payload: dict[str, Any]) -> None:
        if payload.get("kind") != B3_KIND:
            raise PlannerError(f"not a B3 model (kind {payload.get('kind')!r}, expected {B3_KIND})")
        self.payload = payload
        self.home = HomeFrame.from_dict(payload["home"])
        self.net = _mlp(int(payload["hidden"]))
        self.net.load_state_dict(payload["state_dict"])
        self.net.eval()
        self._stats = [torch.as_tensor(payload[k]) for k in ("x_mean", "x_std", "y_mean", "y_std")]

    @torch.no_grad()
    def predict(self, x: np.ndarray) -> np.ndarray:
        """Body deviations (M, 8) for commanded hand poses x (M, 12)."""
        xm, xs, ym, ys = self._stats
        y = self.net((torch.as_tensor(x, dtype=torch.float32) - xm) / xs)
        return (y * ys + ym).double().numpy()

    def save(self, path: str | os.PathLike[str]) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        torch.save(self.payload, path)
        return path

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> B3Model:
        try:
            payload = torch.load(Path(path), map_location="cpu", weights_only=True)
        except FileNotFoundError:
            raise PlannerError(f"{path}: no such B3 model file") from None
        except Exception as err:
            raise PlannerError(f"{path}: unreadable B3 model ({type(err).__name__})") from None
        if not isinstance(payload, dict):
            raise PlannerError(f"{path}: not a B3 model")
        return cls(payload)

    def __repr__(self) -> str:
        return f"B3Model(robot={self.home.robot!r}, pairs={self.payload['n_pairs']})"


def b3_pairs(
    robot: Robot, data_dir: str | os.PathLike[str], tolerance: str = "mild"
) -> tuple[np.ndarray, np.ndarray]:
    """Training pairs from an oracle data set: commanded hand poses (M, 12) and the executed
    body deviations (M, 8) of the valid candidates at the same times."""
    home = HomeFrame.from_robot(robot)
    _, episodes = load_dataset(data_dir)
    col = tolerance_column(tolerance)
    xs, ys = [], []
    for ep in episodes.values():
        task = task_from_dict(ep.meta["task"])
        t = ep.exec_t_s
        x = hand_trajectory(task, home, t)  # (E, 12)
        for k in np.flatnonzero(ep.valid[:, col]):
            q = ep.exec_q[k].astype(float)
            ok = np.all(np.isfinite(q), axis=1)
            xs.append(x[ok])
            ys.append(home.body_deviation(q[ok]))
    if not xs:
        raise PlannerError(f"{data_dir}: no valid candidate at {tolerance} to train B3 on")
    return np.concatenate(xs), np.concatenate(ys)


def train_b3(
    robot: Robot, data_dir: str | os.PathLike[str], cfg: B3TrainCfg | None = None
) -> B3Model:
    """Fit the per-pose MLP (full-batch Adam on normalised MSE); deterministic for a seed."""
    cfg = cfg or B3TrainCfg()
    x, y = b3_pairs(robot, data_dir, cfg.tolerance)
    x, y = x[:: cfg.stride], y[:: cfg.stride]
    torch.manual_seed(cfg.seed)
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # small dense layers: one thread is as fast and deterministic
    xm, xs = x.mean(0), x.std(0) + 1e-6
    ym, ys = y.mean(0), y.std(0) + 1e-6
    X = torch.as_tensor((x - xm) / xs, dtype=torch.float32)
    Y = torch.as_tensor((y - ym) / ys, dtype=torch.float32)
    net = _mlp(cfg.hidden)
    opt = torch.optim.Adam(net.parameters(), lr=cfg.lr)
    loss = torch.zeros(())
    for _ in range(cfg.epochs):
        opt.zero_grad()
        loss = ((net(X) - Y) ** 2).mean()
        loss.backward()
        opt.step()
    torch.set_num_threads(threads)
    payload = {
        "kind": B3_KIND,
        "hidden": cfg.hidden,
        "state_dict": {k: v.detach().clone() for k, v in net.state_dict().items()},
        "x_mean": torch.as_tensor(xm, dtype=torch.float32),
        "x_std": torch.as_tensor(xs, dtype=torch.float32),
        "y_mean": torch.as_tensor(ym, dtype=torch.float32),
        "y_std": torch.as_tensor(ys, dtype=torch.float32),
        "home": HomeFrame.from_robot(robot).to_dict(),
        "n_pairs": len(x),
        "train_loss": float(loss.detach()),
        "data": str(data_dir),
        "tolerance": cfg.tolerance,
        "seed": cfg.seed,
    }
    return B3Model(payload)


def run_b3(
    robot: Robot,
    task: Any,
    model: B3Model,
    *,
    alpha: float = 0.3,
    cfg: RolloutCfg | None = None,
    changes: tuple[ModelChange, ...] = (),
) -> tuple[RolloutRecord, dict[str, Any]]:
    """Execute ``task`` with B3 in full dynamics (soft mode); the record and its counts."""
    sim = Simulation(robot, "soft", executor="torque", cfg=cfg, changes=changes)
    sim.reset(task)
    dt = sim.dt_s
    home = model.home
    every = max(1, round(UPDATE_S / dt))
    ref: Any = HoldReference(sim.ik.body_state(robot.q_home))
    z_f = np.zeros(8)  # the filtered pose
    z_ref = np.zeros(8)  # the reference's pose at the update time
    updates = switches = 0
    R_home = np.asarray(home.R_world_pelvis_home)
    args = (np.asarray(home.p_world_pelvis_home_m), R_home, np.asarray(home.waist_home_rad))
    while not sim.done:
        k = sim.k
        t = float(sim.t[k])
        if k % every == 0:
            x = hand_trajectory(task, home, np.array([t]))
            prev = z_f.copy()
            z_f = z_f + alpha * (model.predict(x)[0] - z_f)
            updates += 1
            if (
                np.linalg.norm(z_f[:3] - prev[:3]) > SWITCH_POS_M
                or np.linalg.norm(z_f[3:6] - prev[3:6]) > SWITCH_ROT_RAD
            ):
                switches += 1
            state = ref.at(t)
            z_ref[:3] = state.T_world_pelvis[:3, 3] - args[0]
            z_ref[3:6] = pin.log3(state.T_world_pelvis[:3, :3] @ R_home.T)
            z_ref[6:8] = state.waist_rad - args[2]
            ts = t + UPDATE_S * np.arange(3)
            plan = Strategy(ts, np.stack([z_ref, z_f, z_f]), *args)
            ref = PlanReference(plan, dt, t_end_s=ts[-1] + dt, t_start_s=t)
        sim.step(ref)
    info = {"updates": updates, "switches": switches, "plans": updates, "fallbacks": 0}
    return sim.record(baseline="b3", b3=info), info


__all__ = ["B3Model", "B3TrainCfg", "b3_pairs", "run_b3", "train_b3"]
