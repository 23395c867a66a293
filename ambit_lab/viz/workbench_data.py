"""What the workbench computes, shared by all tabs: the dataset's episodes and fans (read-only,
cached), the samplers of checkpoints (cached), live oracle episodes for new tasks, fresh
rollouts, and the plotted series.

Every call that touches the robot's pinocchio data holds :attr:`WorkbenchData.lock`, so tabs
that compute at the same time do not corrupt each other's kinematics.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ambit_lab.control.record import RolloutRecord
from ambit_lab.control.rollout import rollout
from ambit_lab.control.simulation import StepHook
from ambit_lab.control.strategy import Strategy
from ambit_lab.learn.sampler import Sampler
from ambit_lab.model import Robot
from ambit_lab.oracle.candidates import CandidateCfg
from ambit_lab.oracle.dataset import done_episodes, read_episode, read_manifest
from ambit_lab.oracle.episode import EpisodeResult, OracleCfg, run_episode
from ambit_lab.planner.fan import Fan
from ambit_lab.tasks import FAMILY_NAMES, Task, TaskSuiteCfg, sample_task, task_from_dict
from ambit_lab.viz.playback import Execution, Series, execution_series
from ambit_lab.viz.task_draw import hand_target_poses

#: The quick oracle of a new task in the app: 5 candidates (one per family), a few seconds.
QUICK_CANDIDATES = CandidateCfg(n_warp=1, n_nullspace=1, n_sobol=1, n_offset=1)


class WorkbenchData:
    """The robot, the dataset (if any) and the shared computations of the workbench.

    Args:
        robot: the robot every tab shows.
        data_dir: an oracle dataset folder (``manifest.json`` + ``episodes/``), or None.

    Raises:
        ValueError: the dataset is for another robot.
        FileNotFoundError: ``data_dir`` has no manifest.
    """

    def __init__(self, robot: Robot, data_dir: str | Path | None = None) -> None:
        self.robot = robot
        self.data_dir = Path(data_dir) if data_dir is not None else None
        self.lock = threading.Lock()  # robot.pin_data and rollouts: one at a time
        self._cache_lock = threading.Lock()
        self.manifest: dict[str, Any] = {}
        self._paths: dict[int, Path] = {}
        if self.data_dir is not None:
            self.manifest = read_manifest(self.data_dir)
            if self.manifest.get("robot") != robot.name:
                raise ValueError(
                    f"{self.data_dir}: the dataset is for robot {self.manifest.get('robot')!r}, "
                    f"not {robot.name!r}"
                )
            self._paths = done_episodes(self.data_dir)
        self._episodes: dict[int, EpisodeResult] = {}
        self._fans: dict[int, Fan] = {}
        self._samplers: dict[str, Sampler] = {}
        self.q_home = robot.q_home.copy()
        with self.lock:
            self.support_polygon_xy = robot.support_polygon(self.q_home)  # (P, 2) [m]

    @property
    def episode_indices(self) -> list[int]:
        """The dataset's episode indices, ascending."""
        return sorted(self._paths)

    def episode(self, i: int) -> EpisodeResult:
        """Dataset episode ``i`` (read once, then cached; read-only for callers)."""
        with self._cache_lock:
            if i not in self._episodes:
                if i not in self._paths:
                    raise KeyError(f"episode {i} is not in {self.data_dir}")
                self._episodes[i] = read_episode(self._paths[i])
            return self._episodes[i]

    def fan(self, i: int) -> Fan:
        """The fan of dataset episode ``i`` (body samples stacked once, cached)."""
        ep = self.episode(i)
        with self._cache_lock:
            if i not in self._fans:
                self._fans[i] = Fan.from_episode(ep)
            return self._fans[i]

    def sampler(self, ckpt: str | Path) -> Sampler:
        """The sampler of a checkpoint (loaded once, shared by the tabs; checked to be for this
        server's robot)."""
        key = str(Path(ckpt).expanduser().resolve())
        with self._cache_lock:
            if key not in self._samplers:
                self._samplers[key] = Sampler.from_path(key, robot=self.robot.name)
            return self._samplers[key]

    def episode_label(self, i: int) -> str:
        """``"ep 000003 forward_reach 17/41"`` (loose-valid / total)."""
        ep = self.episode(i)
        return f"ep {i:06d} {ep.meta['family']} {int(ep.valid[:, 2].sum())}/{ep.n_candidates}"

    @staticmethod
    def task_of(ep: EpisodeResult) -> Task:
        """The task of an episode."""
        return task_from_dict(ep.meta["task"])

    @staticmethod
    def new_task(family: str, seed: int) -> Task:
        """A new task of ``family`` drawn from the main suite's ranges with ``seed``."""
        if family not in FAMILY_NAMES:
            raise ValueError(f"unknown family {family!r}; families: {', '.join(FAMILY_NAMES)}")
        rng = np.random.default_rng(seed)
        return sample_task(TaskSuiteCfg(), family, rng, task_id=f"new-{family}-{seed}", seed=seed)

    def generate(
        self,
        task: Task,
        seed: int,
        quick: bool = True,
        progress: Callable[[float], None] | None = None,
        on_step: StepHook | None = None,
    ) -> EpisodeResult:
        """Run the oracle on a new task (all candidates, full dynamics, labels, dedup).

        Args:
            task: the task.
            seed: oracle seed of the episode.
            quick: 5 candidates instead of the 41 of the paper.
            progress: called with the fraction done in [0, 1]: 0.1 once the candidates are
                generated (kinematic QP runs), then after each candidate's rollout.
            on_step: called after each control step of each rollout (what it raises, e.g. a
                cancel, stops the generation and propagates).
        """
        cfg = OracleCfg(candidates=QUICK_CANDIDATES if quick else CandidateCfg())

        def hook(done: int, total: int) -> None:
            if progress is not None:
                progress(0.1 + 0.9 * done / max(total, 1))

        with self.lock:
            return run_episode(self.robot, task, seed, cfg, progress=hook, on_step=on_step)

    def run(
        self,
        task: Task,
        strategy: Strategy | None,
        label: str,
        on_step: StepHook | None = None,
    ) -> Execution:
        """Execute anew in full dynamics (torque executor): B1 without a strategy, else the
        soft mode following ``strategy`` (``on_step``: after each control step; what it
        raises stops the run)."""
        with self.lock:
            rec: RolloutRecord = rollout(
                self.robot,
                task,
                "b1" if strategy is None else "soft",
                strategy=strategy,
                measure_bare_physics=False,
                on_step=on_step,
            )
            return Execution.from_record(rec, self.robot, label)

    def series(self, task: Task, ex: Execution) -> Series:
        """The plotted series of an execution."""
        with self.lock:
            return execution_series(self.robot, task, ex)

    def hand_targets(self, task: Task) -> np.ndarray:
        """World hand targets (n, 2, 4, 4) of a task for drawing."""
        with self.lock:
            return hand_target_poses(self.robot, task)[1]


__all__ = ["QUICK_CANDIDATES", "WorkbenchData"]
