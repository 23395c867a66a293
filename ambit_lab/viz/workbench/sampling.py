"""The Sample panel's computation: K strategies from a checkpoint for the current task, then the
selector's stages on them (paper Sec. IV-C), as the planner's first replan does it (t0 = 0,
from the home posture).

:class:`SamplePlanner` holds one tab's :class:`~ambit_lab.planner.Selector` (built once per
checkpoint) and the task's hand references; :meth:`SamplePlanner.draw` samples (fast: the
samples can be drawn at once; :meth:`SamplePlanner.draw_ahead` makes the next click's draw
before the click), :meth:`SamplePlanner.select` filters, costs and verifies them
under the tab's constraints (re-run when the constraints change, without resampling).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ambit_lab.control.hands import HandReferences, hand_references
from ambit_lab.learn.sampler import Sampler
from ambit_lab.model import Robot
from ambit_lab.planner import (
    BodySamples,
    ConstraintSet,
    Selection,
    Selector,
    SelectorCfg,
    body_samples,
)
from ambit_lab.planner.selector import Candidates
from ambit_lab.planner.verify import Verifier
from ambit_lab.tasks import Task

CONTROL_DT_S = 0.01  # the verifier's control grid [s] (100 Hz, as the runtime's)


@dataclass(frozen=True, kw_only=True, eq=False)
class SampleResult:
    """One draw of K samples and, once run, the selector's stages on them.

    Attributes:
        run: the tab's draw number (1, 2, ...); seed, k, ckpt: how it was drawn.
        task_id: the task it was drawn for.
        candidates: the K anchored samples over the window [0, T].
        samples: their body samples, stacked once (:func:`~ambit_lab.planner.body_samples`):
            the live filter checks them without restacking them on every edit, as the
            oracle's :class:`~ambit_lab.planner.fan.Fan` holds its own.
        sample_ms: wall time of the draw [ms] (made ahead of the click when it was).
        selection: the selector's stages (None until :meth:`SamplePlanner.select` ran).
    """

    run: int
    seed: int
    k: int
    ckpt: str
    task_id: str
    candidates: Candidates
    samples: BodySamples
    sample_ms: float
    selection: Selection | None = None

    @property
    def n_samples(self) -> int:
        return len(self.candidates)

    @property
    def p_world_pelvis(self) -> np.ndarray:
        """The samples' pelvis curves (K, N, 3) [m], for drawing."""
        return self.samples.p_world_pelvis

    def stages(self) -> dict[str, Any]:
        """The stages as data: counts, timings [ms], the cost of each survivor, the verdict of
        each tried candidate, the chosen one (None before selection or on fallback)."""
        out: dict[str, Any] = {"sampled": self.n_samples, "sample_ms": self.sample_ms}
        sel = self.selection
        if sel is None:
            return out
        costs = sel.terms.total
        out |= {
            "counts": dict(sel.counts),
            "timings_ms": dict(sel.timings_ms),
            "costs": {int(i): float(costs[i]) for i in np.flatnonzero(sel.feasible)},
            "verdicts": [(int(i), bool(v.passed), v.reason) for i, v in sel.verdicts],
            "chosen": sel.index,
            "fallback": sel.fallback,
        }
        return out


class SamplePlanner:
    """Sampling and selection for one tab (call from one thread at a time).

    Args:
        robot: the robot.
        sampler_for: the shared sampler of a checkpoint path (loaded once per server).
    """

    def __init__(self, robot: Robot, sampler_for: Callable[[str], Sampler]) -> None:
        self.robot = robot
        self.sampler_for = sampler_for
        self._selector: Selector | None = None
        self._ckpt = ""
        self._hands: tuple[Task, HandReferences] | None = None
        self._verifiers: dict[float, Verifier] = {}  # by wrist payload [kg]
        self._ahead: tuple[Task, tuple[str, int, int], SampleResult] | None = None

    def __repr__(self) -> str:
        return f"SamplePlanner(robot={self.robot.name!r}, ckpt={self._ckpt!r})"

    def selector(self, ckpt: str, k: int) -> Selector:
        """The tab's selector for ``ckpt`` drawing ``k`` samples (rebuilt on a new checkpoint)."""
        if self._selector is None or ckpt != self._ckpt:
            self._selector = Selector(self.robot, self.sampler_for(ckpt), SelectorCfg(k=k))
            self._ckpt = ckpt
            self._verifiers = {0.0: self._selector.verifier}
        if self._selector.cfg.k != k:
            cfg = self._selector.cfg
            self._selector.cfg = SelectorCfg(
                k=k,
                max_verify=cfg.max_verify,
                switch_margin=cfg.switch_margin,
                anchor_s=cfg.anchor_s,
                cost=cfg.cost,
                verify=cfg.verify,
            )
        return self._selector

    def hands(self, task: Task) -> HandReferences:
        """The task's hand references on the control grid, from home (cached per task object:
        an edited task keeps no stale references)."""
        if self._hands is None or self._hands[0] is not task:
            t = task.control_times_s(CONTROL_DT_S)
            self._hands = (task, hand_references(self.robot, task, t, self.robot.q_home))
        return self._hands[1]

    def draw(self, task: Task, ckpt: str, k: int, seed: int, run: int) -> SampleResult:
        """K anchored samples for ``task`` at t0 = 0 from home (no filter, no verification):
        the draw made ahead for these arguments (:meth:`draw_ahead`, taken once), else a new one."""
        ahead, self._ahead = self._ahead, None
        if ahead is not None and ahead[0] is task and ahead[1] == (ckpt, k, seed):
            return dataclasses.replace(ahead[2], run=run)
        return self._draw(task, ckpt, k, seed, run)

    def ready(self, ckpt: str) -> bool:
        """The selector for ``ckpt`` is built (its model loaded): a draw now takes its own time."""
        return self._selector is not None and ckpt == self._ckpt

    @property
    def ahead(self) -> SampleResult | None:
        """The draw made ahead and not taken yet (None: none)."""
        ahead = self._ahead
        return None if ahead is None else ahead[2]

    def draw_ahead(self, task: Task, ckpt: str, k: int, seed: int) -> SampleResult:
        """Draw now (run 0) what the next :meth:`draw` with these arguments returns: the same
        samples a draw then would give (the sampler is seeded), so a click only shows them."""
        result = self._draw(task, ckpt, k, seed, run=0)
        self._ahead = (task, (ckpt, k, seed), result)
        return result

    def _draw(self, task: Task, ckpt: str, k: int, seed: int, run: int) -> SampleResult:
        t0 = time.perf_counter()
        cands = self.selector(ckpt, k).candidates(task, 0.0, self.robot.q_home, None, seed)
        return SampleResult(
            run=run,
            seed=seed,
            k=k,
            ckpt=ckpt,
            task_id=task.task_id,
            candidates=cands,
            samples=body_samples(cands.strategies),
            sample_ms=1e3 * (time.perf_counter() - t0),
        )

    def select(
        self,
        result: SampleResult,
        task: Task,
        constraints: ConstraintSet,
        payload_kg: float = 0.0,
    ) -> SampleResult:
        """The selector's stages on a draw under ``constraints``: filter, cost, verification
        in cost order (at most 6 tried; with ``payload_kg`` [kg] on each wrist it adds the
        quasi-static CoM check), the chosen one."""
        selector = self.selector(result.ckpt, result.k)
        selector.constraints = constraints
        kg = float(payload_kg)
        if kg not in self._verifiers:
            self._verifiers[kg] = Verifier(self.robot, selector.cfg.verify, (kg, kg))
        selector.verifier = self._verifiers[kg]
        sel = selector.select(
            result.candidates,
            task,
            self.hands(task),
            0.0,
            self.robot.q_home,
            timings_ms={"sample": result.sample_ms},
        )
        return dataclasses.replace(result, selection=sel)


def feasible_samples(result: SampleResult | None, constraints: ConstraintSet) -> np.ndarray:
    """The filter stage, live: (K,) samples of ``result`` that pass ``constraints``."""
    if result is None:
        return np.zeros(0, dtype=bool)
    if not len(constraints):
        return np.ones(result.n_samples, dtype=bool)
    return constraints.check_samples(*result.samples)


__all__ = ["CONTROL_DT_S", "SamplePlanner", "SampleResult", "feasible_samples"]
