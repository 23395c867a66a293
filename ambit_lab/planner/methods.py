"""The closed-loop methods of E3/E4 as one call: the planner (``ambit``) and the baselines
``b1`` (with a shift as QP bounds), ``b2`` (the regressor's single output through the same
runtime), ``b3`` (per-pose CVAE, 50 ms replanning) and ``b4`` (16 restarts), each executed in
full dynamics and summarised in one JSON-ready dict (what ``ambit rollout --mode ...`` prints).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

from ambit_lab.control.model_changes import ModelChange, WristPayload
from ambit_lab.control.record import RolloutRecord
from ambit_lab.control.simulation import RolloutCfg, StepHook
from ambit_lab.control.track import frozen_body_t_sat_s
from ambit_lab.control.validity import rollout_summary
from ambit_lab.learn.sampler import Sampler
from ambit_lab.model import Robot
from ambit_lab.planner.constraints import ConstraintSet
from ambit_lab.planner.exceptions import PlannerError
from ambit_lab.planner.latency import LatencyCfg
from ambit_lab.planner.runtime import Execution, Runtime, RuntimeCfg, executed_constraints
from ambit_lab.planner.selector import Selector, SelectorCfg
from ambit_lab.tasks import Task

Method = Literal["ambit", "b1", "b2", "b3", "b4"]
METHODS: tuple[str, ...] = ("ambit", "b1", "b2", "b3", "b4")


@dataclass(frozen=True, kw_only=True)
class MethodCfg:
    """One closed-loop method and its variant.

    Attributes:
        method: ``ambit``, ``b1``, ``b2``, ``b3`` or ``b4``.
        ckpt: the model checkpoint (ambit: any kind; b2: a regressor; b3: a per-pose CVAE
            from ``ambit train-b3``).
        sampler_kind: refuse a checkpoint of another kind (None: any).
        k: samples per replan (b2: forced to 1; b3 draws its own 8 per 50 ms update, see
            :class:`~ambit_lab.planner.baselines.b3.B3RunCfg`).
        replan_s: replan period [s]; None: a single plan at t = 0.
        latency: zero, measured or fixed.
        execution: soft or hard.
        fallback: hold home when nothing passes verification.
        constraints: the test-time shift (filters; B1: bounds where expressible).
        payload_kg: wrist payload on each wrist [kg] (0: none).
        seed: the run's seed (b3: seeds its sampling generator).
    """

    method: Method = "ambit"
    ckpt: Path | None = None
    sampler_kind: str | None = None
    k: int = 16
    replan_s: float | None = 0.5
    latency: LatencyCfg = field(default_factory=LatencyCfg)
    execution: Execution = "soft"
    fallback: bool = True
    constraints: ConstraintSet = field(default_factory=ConstraintSet)
    payload_kg: float = 0.0
    verify_pos_tol_m: float | None = None
    w_strategy: float | None = None
    bounds_in_tracker: bool = False
    pelvis_speed_cap_mps: float | None = None
    seed: int = 0

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise PlannerError(f"method: {self.method!r} is not one of {', '.join(METHODS)}")
        if self.k < 1:
            raise PlannerError(f"k: must be >= 1; got {self.k}")

    def changes(self) -> tuple[ModelChange, ...]:
        return (WristPayload(mass_kg=self.payload_kg),) if self.payload_kg > 0 else ()


def _sampler(cfg: MethodCfg, robot: Robot, kind: str | None) -> Sampler:
    if cfg.ckpt is None:
        raise PlannerError(f"method {cfg.method}: needs a checkpoint (--ckpt)")
    sampler = Sampler.from_path(cfg.ckpt, robot=robot.name)
    want = kind or cfg.sampler_kind
    if want is not None and sampler.ckpt.kind != want:
        raise PlannerError(
            f"method {cfg.method}: {cfg.ckpt} is a {sampler.ckpt.kind} checkpoint, not {want}"
        )
    return sampler


def run_method(
    robot: Robot,
    task: Task,
    cfg: MethodCfg,
    *,
    t_sat_s: float | None = None,
    on_step: StepHook | None = None,
) -> tuple[RolloutRecord, dict[str, Any]]:
    """Run one method on one task in full dynamics; the record and a JSON-ready summary
    (validity per tolerance, the runtime's counts and latencies, the executed constraints).
    ``t_sat_s``: the task's frozen-body t_sat when the caller has it (else computed here).
    ``on_step``: called after each control step of the executed run (ambit, b1, b2: progress,
    and what it raises, e.g. a cancel, stops the run and propagates).

    Raises:
        PlannerError: a bad checkpoint, or ``on_step`` for b3 or b4 (no hook there).
    """
    if on_step is not None and cfg.method in ("b3", "b4"):
        raise PlannerError(f"method {cfg.method}: on_step is supported for ambit, b1 and b2")
    changes = cfg.changes()
    extra: dict[str, Any] = {"method": cfg.method}
    if cfg.method in ("ambit", "b2"):
        sampler = _sampler(cfg, robot, "regressor" if cfg.method == "b2" else None)
        k = 1 if cfg.method == "b2" else cfg.k
        payload = (cfg.payload_kg, cfg.payload_kg)
        scfg = SelectorCfg(k=k)
        if cfg.verify_pos_tol_m is not None:
            scfg = replace(scfg, verify=replace(scfg.verify, pos_tol_m=cfg.verify_pos_tol_m))
        selector = Selector(robot, sampler, scfg, constraints=cfg.constraints, payload_kg=payload)
        rollout_cfg = RolloutCfg()
        if cfg.w_strategy is not None:
            rollout_cfg = replace(
                rollout_cfg, wbik=replace(rollout_cfg.wbik, w_strategy=cfg.w_strategy)
            )
        rcfg = RuntimeCfg(
            execution=cfg.execution,
            replan_s=cfg.replan_s,
            fallback=cfg.fallback,
            latency=cfg.latency,
            seed=cfg.seed,
            rollout=rollout_cfg,
            bounds_in_tracker=cfg.bounds_in_tracker,
        )
        res = Runtime(robot, selector, rcfg, changes).run(task, on_step=on_step)
        rec = res.record
        extra |= res.summary() | {
            "sampler": sampler.ckpt.kind,
            "preview": sampler.ckpt.preview,
            "k": k,
            "replan_s": cfg.replan_s,
            "latency": cfg.latency.label(),
            "execution": cfg.execution,
            "fallback_enabled": cfg.fallback,
            "verify_pos_tol_m": scfg.verify.pos_tol_m,
            "w_strategy": rollout_cfg.wbik.w_strategy,
            "bounds_in_tracker": cfg.bounds_in_tracker,
        }
    elif cfg.method == "b1":
        from ambit_lab.planner.baselines.b1 import run_b1

        rcfg_b1 = None
        if cfg.pelvis_speed_cap_mps is not None:
            base = RolloutCfg()
            rcfg_b1 = replace(
                base, wbik=replace(base.wbik, v_pelvis_max_mps=cfg.pelvis_speed_cap_mps)
            )
            extra["pelvis_speed_cap_mps"] = cfg.pelvis_speed_cap_mps
        rec = run_b1(robot, task, cfg.constraints, cfg=rcfg_b1, changes=changes, on_step=on_step)
        extra["qp_bounds"] = rec.meta["qp_bounds"]
    elif cfg.method == "b4":
        from ambit_lab.planner.baselines.b4 import B4

        b4 = B4(robot, constraints=cfg.constraints, payload_kg=(cfg.payload_kg, cfg.payload_kg))
        rec, plan = b4.run(task, cfg.seed, changes)
        extra |= {
            "plans": 1,
            "switches": 0,
            "fallbacks": int(plan.chosen is None),
            "plan_latency_ms_median": 1e3 * plan.wall_s,
            "plan_latency_ms_p95": 1e3 * plan.wall_s,
            "b4": plan.to_dict(),
        }
    else:
        from ambit_lab.planner.baselines.b3 import B3Model, run_b3

        if cfg.ckpt is None:
            raise PlannerError("method b3: needs a per-pose CVAE (--ckpt, from ambit train-b3)")
        model = B3Model.load(cfg.ckpt, robot=robot.name)
        rec, info = run_b3(robot, task, model, seed=cfg.seed, changes=changes)
        extra |= info
    t_sat = frozen_body_t_sat_s(robot, task)[0] if t_sat_s is None else t_sat_s
    summary = rollout_summary(rec, robot, t_sat)
    summary["constraints"] = executed_constraints(rec, robot, cfg.constraints) | {
        "n": len(cfg.constraints)
    }
    for tol, v in summary["validity"].items():
        summary[f"success_{tol}"] = bool(v["valid"] and summary["constraints"]["satisfied"])
    summary |= extra
    return rec, {
        k: (None if isinstance(v, float) and not math.isfinite(v) else v)
        for k, v in summary.items()
    }


__all__ = ["METHODS", "Method", "MethodCfg", "run_method"]
