"""The selector (paper Sec. IV-C, IV-D): K samples -> strategy-space filters -> cost ->
verification in cost order -> commitment with hysteresis.

One replan at time t0 from the measured configuration q:

1. **sample**: K plans over the remaining window [t0, T] from the model, conditioned on the
   task's preview and the measured body deviation (:class:`~ambit_lab.learn.Sampler`). A
   decoded plan rarely starts at the measured body state (the demo CVAE's start 2-3 cm and
   4 deg off home at t = 0), so each sample is *anchored* (:func:`anchor`): the offset at t0
   is removed and fades out with a smoothstep over ``anchor_s`` (0.5 s); the incumbent's
   remaining segment (resampled on the same window) is appended as a candidate;
2. **filter**: the hard constraints' strategy-space checks (:class:`ConstraintSet`) strike
   candidates out, the incumbent included;
3. **cost**: :class:`~ambit_lab.planner.cost.CostModel` on the survivors;
4. **verify and commit** (:func:`commit`): survivors are verified in cost order
   (:class:`~ambit_lab.planner.verify.Verifier`), at most ``max_verify`` challengers tried.
   The first challenger that passes is taken at once when there is no incumbent, when the
   incumbent was struck out or failed, or when it is more than ``switch_margin`` (15%)
   cheaper than the incumbent; otherwise the incumbent is verified (in addition to the
   challengers, when it comes later in cost order) and kept if it passes. Nothing passes:
   fallback (the runtime holds home until the next replan).

Every stage reports its counts and wall time (:class:`Selection`).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ambit_lab.codec import HomeFrame, window_times
from ambit_lab.control.hands import HandReferences
from ambit_lab.control.strategy import STRATEGY_DT_S, Strategy
from ambit_lab.learn.sampler import Sampler
from ambit_lab.model import Robot
from ambit_lab.planner.constraints import ConstraintSet
from ambit_lab.planner.cost import CostCfg, CostModel, CostTerms
from ambit_lab.planner.verify import Verdict, Verifier, VerifyCfg
from ambit_lab.tasks import Task

SOURCES: tuple[str, ...] = ("sample", "incumbent", "home")


@dataclass(frozen=True, kw_only=True)
class SelectorCfg:
    """The selector (paper defaults)."""

    k: int = 16  # samples per replan
    max_verify: int = 6  # challengers verified at most, in cost order
    switch_margin: float = 0.15  # a challenger must be this much cheaper to displace [-]
    anchor_s: float = 0.5  # a sample's start offset to the measured body fades over this [s]
    cost: CostCfg = field(default_factory=CostCfg)
    verify: VerifyCfg = field(default_factory=VerifyCfg)


@dataclass(frozen=True, kw_only=True)
class Commit:
    """The decision of :func:`commit`.

    Attributes:
        index: the chosen candidate (None: fallback).
        switched: a challenger replaced the incumbent (or the first plan was taken).
        verdicts: (candidate index, verdict) of every pass run, in order.
    """

    index: int | None
    switched: bool
    verdicts: tuple[tuple[int, Verdict], ...]


def commit(
    costs: np.ndarray,
    feasible: np.ndarray,
    incumbent: int | None,
    verify: Callable[[int], Verdict],
    *,
    max_verify: int = 6,
    switch_margin: float = 0.15,
) -> Commit:
    """Verification in cost order with hysteresis (see the module docstring).

    Args:
        costs: (K,) cost of each candidate.
        feasible: (K,) survivors of the strategy-space filter.
        incumbent: index of the incumbent's remaining segment among the candidates, or None.
        verify: runs the pass of candidate i.
        max_verify: challengers verified at most.
        switch_margin: relative improvement a challenger needs to displace a valid incumbent.
    """
    order = [int(i) for i in np.argsort(costs, kind="stable") if feasible[i]]
    inc_ok = incumbent is not None and bool(feasible[incumbent])
    verdicts: list[tuple[int, Verdict]] = []
    best: int | None = None  # the cheapest passing challenger that did not clear the margin
    tried = 0
    for i in order:
        if i == incumbent:
            v = verify(i)  # the incumbent is verified whenever reached, beyond max_verify too
            verdicts.append((i, v))
            if v.passed:
                return Commit(index=i, switched=False, verdicts=tuple(verdicts))
            inc_ok = False
            if best is not None:
                break
            continue
        if best is not None or tried >= max_verify:
            continue
        tried += 1
        v = verify(i)
        verdicts.append((i, v))
        if not v.passed:
            continue
        assert incumbent is not None or not inc_ok
        if not inc_ok or costs[i] < (1.0 - switch_margin) * costs[incumbent]:
            return Commit(index=i, switched=True, verdicts=tuple(verdicts))
        best = i
    if best is not None:  # the incumbent, verified after it, failed
        return Commit(index=best, switched=True, verdicts=tuple(verdicts))
    return Commit(index=None, switched=False, verdicts=tuple(verdicts))


@dataclass(frozen=True, kw_only=True, eq=False)
class Candidates:
    """The candidates of one replan over one window.

    Attributes:
        t_s: (N,) window times [s] (50 ms from t0).
        strategies: K candidate strategies over the window.
        z_dev: (K, N, 8) their deviations from home.
        incumbent: index of the incumbent's remaining segment (None: no incumbent).
    """

    t_s: np.ndarray
    strategies: tuple[Strategy, ...]
    z_dev: np.ndarray
    incumbent: int | None = None

    def __len__(self) -> int:
        return len(self.strategies)


@dataclass(frozen=True, kw_only=True, eq=False)
class Selection:
    """The outcome of one replan, with the counts and wall times of every stage.

    Attributes:
        t0_s: replan time [s].
        chosen: the committed strategy (the incumbent's own object when kept; None: fallback).
        index: its candidate index; source: ``sample``, ``incumbent`` or ``home``.
        switched: a new plan replaces the incumbent (or the first plan is taken).
        fallback: nothing passed: hold home until the next replan.
        terms: cost terms of every candidate (nan where struck out).
        feasible: (K,) survivors of the filter.
        verdicts: (index, verdict) of each pass, in order.
        counts: ``sampled``, ``candidates``, ``struck_out``, ``survivors``, ``verified``,
            ``passed``.
        timings_ms: ``sample``, ``filter``, ``cost``, ``verify``, ``total`` [ms].
    """

    t0_s: float
    chosen: Strategy | None
    index: int | None
    source: str
    switched: bool
    fallback: bool
    terms: CostTerms
    feasible: np.ndarray
    verdicts: tuple[tuple[int, Verdict], ...]
    counts: dict[str, int]
    timings_ms: dict[str, float]

    @property
    def cost(self) -> float | None:
        return None if self.index is None else float(self.terms.total[self.index])

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (no strategies)."""
        chosen: dict[str, Any] = {"source": self.source, "index": self.index, "cost": self.cost}
        if self.chosen is not None and self.index is not None:
            z = self.chosen.z_dev
            chosen["peak_pelvis_translation_m"] = float(np.linalg.norm(z[:, :3], axis=1).max())
            chosen["peak_waist_deg"] = float(np.degrees(np.abs(z[:, 6:8]).max()))
            chosen["final_dev"] = [float(x) for x in z[-1]]
        return {
            "t0_s": self.t0_s,
            "chosen": chosen,
            "switched": self.switched,
            "fallback": self.fallback,
            "counts": self.counts,
            "timings_ms": self.timings_ms,
            "verdicts": [
                {
                    "index": i,
                    "passed": v.passed,
                    "worst_pos_err_m": v.worst_pos_err_m,
                    "reason": v.reason,
                    "steps": v.steps,
                }
                for i, v in self.verdicts
            ],
        }


def anchor(z_dev: np.ndarray, t_s: np.ndarray, body_dev: np.ndarray, anchor_s: float) -> np.ndarray:
    """Plans (K, N, 8) moved to start at ``body_dev`` (8,): ``z + (body_dev - z(t0)) (1 - s)``
    with ``s`` the smoothstep of ``(t - t0) / anchor_s`` (0: unchanged)."""
    if anchor_s <= 0.0:
        return z_dev
    u = np.clip((t_s - t_s[0]) / anchor_s, 0.0, 1.0)
    fade = 1.0 - u * u * (3.0 - 2.0 * u)  # (N,)
    return z_dev + (body_dev - z_dev[:, :1, :]) * fade[None, :, None]


def remaining_segment(strategy: Strategy, t_s: np.ndarray) -> Strategy:
    """``strategy`` resampled on the window times ``t_s`` (held past its own end)."""
    z, _ = strategy.coords(t_s)
    return Strategy(
        t_s,
        z,
        strategy.p_world_pelvis_home_m,
        strategy.R_world_pelvis_home,
        strategy.waist_home_rad,
    )


class FixedPlans:
    """A fixed set of plans as the candidate source (tests, B4): at every replan each plan's
    remaining segment on the window is a candidate."""

    def __init__(self, strategies: Sequence[Strategy]) -> None:
        if not strategies:
            raise ValueError("FixedPlans: no strategies")
        self.strategies = tuple(strategies)

    def __len__(self) -> int:
        return len(self.strategies)

    def __repr__(self) -> str:
        return f"FixedPlans(n={len(self.strategies)})"


class Selector:
    """The non-learned selection of one robot under one set of test-time constraints.

    Args:
        robot: the robot (the controller's model).
        sampler: the learned model (any kind; a regressor gives the same plan K times, so use
            K = 1 for B2), or :class:`FixedPlans`. None: candidates must be given
            (:meth:`select`).
        cfg: the selector configuration.
        constraints: hard constraints (strategy-space filter).
        soft_constraints: constraints that only add to ``C_constraint``.
        payload_kg: wrist payloads (left, right) [kg]: verification adds the CoM check.
    """

    def __init__(
        self,
        robot: Robot,
        sampler: Sampler | FixedPlans | None,
        cfg: SelectorCfg | None = None,
        *,
        constraints: ConstraintSet | None = None,
        soft_constraints: ConstraintSet | None = None,
        payload_kg: tuple[float, float] = (0.0, 0.0),
    ) -> None:
        self.robot = robot
        self.sampler = sampler
        self.cfg = cfg or SelectorCfg()
        self.constraints = constraints or ConstraintSet()
        self.soft_constraints = soft_constraints or ConstraintSet()
        self.cost_model = CostModel(robot, self.cfg.cost)
        self.verifier = Verifier(robot, self.cfg.verify, payload_kg)
        self._T_hand0 = np.stack(
            [robot.T_world_frame(robot.q_home, f) for f in robot.cfg.hand_frames]
        )
        self.last_candidates: Candidates | None = None  # of the latest plan()
        self.home = sampler.home if isinstance(sampler, Sampler) else HomeFrame.from_robot(robot)

    def __repr__(self) -> str:
        n = len(self.constraints)
        return f"Selector(robot={self.robot.name!r}, k={self.cfg.k}, constraints={n})"

    def window(self, task: Task, t0_s: float) -> np.ndarray:
        """The window times (N,) [s] of a replan at t0."""
        return window_times(task.duration_s, t0_s, STRATEGY_DT_S)

    def candidates(
        self,
        task: Task,
        t0_s: float,
        q: np.ndarray,
        incumbent: Strategy | None = None,
        seed: int = 0,
    ) -> Candidates:
        """K samples at t0 from the measured configuration q, plus the incumbent's remaining
        segment."""
        if self.sampler is None:
            raise ValueError("Selector.candidates: no sampler; give the candidates to select()")
        if isinstance(self.sampler, FixedPlans):
            t_s = self.window(task, t0_s)
            strategies = [remaining_segment(p, t_s) for p in self.sampler.strategies]
            z = [np.stack([p.z_dev for p in strategies])]
        else:
            body_dev = self.home.body_deviation(q)
            batch = self.sampler.sample(task, self.cfg.k, t0_s=t0_s, seed=seed, body_dev=body_dev)
            t_s = batch.t_s
            batch = dataclasses.replace(
                batch, z_dev=anchor(batch.z_dev, t_s, body_dev, self.cfg.anchor_s)
            )
            strategies = list(self.sampler.strategies(batch))
            z = [batch.z_dev]
        inc = None
        if incumbent is not None:
            seg = remaining_segment(incumbent, t_s)
            strategies.append(seg)
            z.append(seg.z_dev[None])
            inc = len(strategies) - 1
        return Candidates(
            t_s=t_s, strategies=tuple(strategies), z_dev=np.concatenate(z), incumbent=inc
        )

    def hand_targets(self, task: Task, t_s: np.ndarray) -> np.ndarray:
        """Commanded hand positions (N, 2, 3) [m] at times t_s."""
        T = task.targets_world(self._T_hand0[0], self._T_hand0[1], t_s)
        return np.stack([T[0][:, :3, 3], T[1][:, :3, 3]], axis=1)

    def select(
        self,
        cands: Candidates,
        task: Task,
        hands: HandReferences,
        t0_s: float,
        q: np.ndarray,
        *,
        costs: np.ndarray | None = None,
        incumbent_strategy: Strategy | None = None,
        timings_ms: dict[str, float] | None = None,
        n_sampled: int | None = None,
    ) -> Selection:
        """Filter, cost, verify and commit among ``cands`` (``costs`` overrides the cost).

        ``incumbent_strategy``, when given, is returned as ``chosen`` when the incumbent is
        kept (so the runtime keeps executing the same object, not its resampled segment).
        """
        timings = dict(timings_ms or {})
        t = time.perf_counter()
        K = len(cands)
        feasible = (
            self.constraints.filter(cands.strategies) if len(self.constraints) else np.ones(K, bool)
        )
        timings["filter"] = 1e3 * (time.perf_counter() - t)
        t = time.perf_counter()
        viol = (
            self.soft_constraints.violations(cands.strategies)
            if len(self.soft_constraints)
            else None
        )
        terms = self.cost_model.terms(
            cands.z_dev, STRATEGY_DT_S, self.hand_targets(task, cands.t_s), viol
        )
        if costs is not None:
            terms = terms._replace(total=np.asarray(costs, dtype=float))
        nan = np.where(feasible, 1.0, np.nan)
        terms = CostTerms(*(a * nan for a in terms))
        timings["cost"] = 1e3 * (time.perf_counter() - t)
        t = time.perf_counter()
        decision = commit(
            np.where(feasible, terms.total, np.inf),
            feasible,
            cands.incumbent,
            lambda i: self.verifier.verify(
                cands.strategies[i], task, hands, t0_s, q, blend=i != cands.incumbent
            ),
            max_verify=self.cfg.max_verify,
            switch_margin=self.cfg.switch_margin,
        )
        timings["verify"] = 1e3 * (time.perf_counter() - t)
        timings["total"] = sum(timings.get(s, 0.0) for s in ("sample", "filter", "cost", "verify"))
        i = decision.index
        if i is None:
            chosen, source = None, "home"
        elif i == cands.incumbent:
            chosen, source = incumbent_strategy or cands.strategies[i], "incumbent"
        else:
            chosen, source = cands.strategies[i], "sample"
        counts = {
            "sampled": K - (cands.incumbent is not None) if n_sampled is None else n_sampled,
            "candidates": K,
            "struck_out": int((~feasible).sum()),
            "survivors": int(feasible.sum()),
            "verified": len(decision.verdicts),
            "passed": sum(v.passed for _, v in decision.verdicts),
        }
        return Selection(
            t0_s=t0_s,
            chosen=chosen,
            index=i,
            source=source,
            switched=decision.switched,
            fallback=i is None,
            terms=terms,
            feasible=feasible,
            verdicts=decision.verdicts,
            counts=counts,
            timings_ms=timings,
        )

    def plan(
        self,
        task: Task,
        hands: HandReferences,
        t0_s: float,
        q: np.ndarray,
        incumbent: Strategy | None = None,
        seed: int = 0,
    ) -> Selection:
        """One replan: sample, filter, cost, verify, commit."""
        t = time.perf_counter()
        cands = self.candidates(task, t0_s, q, incumbent, seed)
        self.last_candidates = cands
        sample_ms = 1e3 * (time.perf_counter() - t)
        return self.select(
            cands,
            task,
            hands,
            t0_s,
            q,
            incumbent_strategy=incumbent,
            timings_ms={"sample": sample_ms},
        )


def stack_candidates(
    strategies: Sequence[Strategy], t_s: np.ndarray, incumbent: int | None = None
) -> Candidates:
    """Candidates from strategies resampled on one window ``t_s`` (tests, baselines)."""
    segs = tuple(remaining_segment(s, t_s) for s in strategies)
    return Candidates(
        t_s=t_s, strategies=segs, z_dev=np.stack([s.z_dev for s in segs]), incumbent=incumbent
    )


__all__ = [
    "SOURCES",
    "Candidates",
    "Commit",
    "FixedPlans",
    "Selection",
    "Selector",
    "SelectorCfg",
    "commit",
    "remaining_segment",
    "stack_candidates",
]
