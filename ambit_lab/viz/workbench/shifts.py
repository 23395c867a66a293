"""Test-time shifts as presets (paper E3): the four strategy-space shifts of
:func:`ambit_lab.experiments.e3.e3_shifts` (constraints the tab adds to its list) and wrist
payloads (0.5 / 0.75 / 1.0 kg per wrist, E3's sweep), with the state of the payload's check.

A payload is not a geometric constraint: the planner applies it in verification, as the
quasi-static CoM check (:class:`~ambit_lab.planner.verify.PayloadComCheck`: the CoM of the
robot plus the payload masses at the hand frames inside the home support polygon shrunk by
``payload_com_margin_m``). The workbench applies it the same way:

- an oracle candidate is removed when its executed motion (the episode's ``exec_q``, 50 ms)
  fails the check at some step (as E3's shift binding and B4 check executed tracks);
- a sample is removed when the selector's verification pass (arms-only, from home at t0 = 0,
  over its horizon) with that payload and no hand tolerance fails the check;
- the selector's verification of the samples carries the payload (:class:`Verifier`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from ambit_lab.control.hands import HandReferences
from ambit_lab.experiments.e3 import PAYLOAD_KG, PAYLOAD_SWEEP_KG, SHIFT_LABELS, e3_shifts
from ambit_lab.model import Robot
from ambit_lab.oracle.episode import EpisodeResult
from ambit_lab.planner import ConstraintSet
from ambit_lab.planner.selector import Candidates
from ambit_lab.planner.verify import PayloadComCheck, Verifier, VerifyCfg
from ambit_lab.tasks import Task

NO_PAYLOAD = "no payload (0 kg)"


@dataclass(frozen=True, kw_only=True)
class ShiftPreset:
    """One preset of the Constraints folder.

    Attributes:
        label: the dropdown's label.
        constraints: the constraints it adds (empty for a payload).
        payload_kg: the payload it sets on each wrist [kg] (None: leaves the payload as is).
    """

    label: str
    constraints: ConstraintSet = field(default_factory=ConstraintSet)
    payload_kg: float | None = None


def shift_presets(robot: Robot) -> dict[str, ShiftPreset]:
    """The presets by label: E3's four strategy-space shifts, its 0.75 kg payload, the payload
    sweep and "no payload"."""
    shifts = e3_shifts(robot)
    out = [ShiftPreset(label=f"E3: {SHIFT_LABELS[k]}", constraints=cs) for k, cs in shifts.items()]
    for kg in PAYLOAD_SWEEP_KG:
        e3 = " (E3)" if kg == PAYLOAD_KG else ""
        out.append(ShiftPreset(label=f"payload {kg:g} kg per wrist{e3}", payload_kg=kg))
    out.append(ShiftPreset(label=NO_PAYLOAD, payload_kg=0.0))
    return {p.label: p for p in out}


@dataclass(kw_only=True, eq=False)
class ShiftState:
    """The shift presets' state (the payload itself is ``WorkbenchState.payload_kg``).

    Attributes:
        preset: the preset chosen in the dropdown.
        fan_ok: (K,) oracle candidates whose executed motion passes the payload check, for
            the episode ``fan_ok_of`` at ``fan_ok_kg`` (None: not checked).
        samples_ok: (K,) samples of draw ``samples_ok_run`` that pass it at ``samples_ok_kg``.
    """

    preset: str = ""
    fan_ok: np.ndarray | None = None
    fan_ok_of: EpisodeResult | None = None
    fan_ok_kg: float = 0.0
    samples_ok: np.ndarray | None = None
    samples_ok_run: int = 0
    samples_ok_kg: float = 0.0

    def fan_checked(self, ep: EpisodeResult | None, payload_kg: float) -> bool:
        """The fan's payload mask is that of ``ep`` at ``payload_kg`` (or nothing to check)."""
        if payload_kg <= 0 or ep is None:
            return True
        return self.fan_ok is not None and self.fan_ok_of is ep and self.fan_ok_kg == payload_kg

    def samples_checked(self, run: int, n: int, payload_kg: float) -> bool:
        """The samples' payload mask is that of draw ``run`` (n samples) at ``payload_kg`` (or
        nothing to check)."""
        if payload_kg <= 0:
            return True
        ok = self.samples_ok
        return (
            ok is not None
            and len(ok) == n
            and self.samples_ok_run == run
            and self.samples_ok_kg == payload_kg
        )

    def fan_mask(self, ep: EpisodeResult | None, n: int, payload_kg: float) -> np.ndarray:
        """(n,) candidates of ``ep`` the payload keeps (all while unchecked or unloaded)."""
        if payload_kg > 0 and self.fan_checked(ep, payload_kg) and self.fan_ok is not None:
            return self.fan_ok
        return np.ones(n, dtype=bool)

    def samples_mask(self, run: int, n: int, payload_kg: float) -> np.ndarray:
        """(n,) samples of draw ``run`` the payload keeps (all while unchecked or unloaded)."""
        if payload_kg > 0 and self.samples_checked(run, n, payload_kg):
            assert self.samples_ok is not None
            return self.samples_ok
        return np.ones(n, dtype=bool)


def payload_check(robot: Robot, payload_kg: float, cfg: VerifyCfg | None = None) -> PayloadComCheck:
    """The planner's quasi-static CoM check with ``payload_kg`` on each wrist."""
    margin = (cfg or VerifyCfg()).payload_com_margin_m
    return PayloadComCheck(robot, (payload_kg, payload_kg), margin)


def payload_fan_ok(robot: Robot, ep: EpisodeResult, payload_kg: float) -> np.ndarray:
    """(K,) oracle candidates whose executed motion (``exec_q``, its finite steps) passes the
    payload CoM check at every step (about 90 ms for 41 candidates)."""
    check = payload_check(robot, payload_kg)
    return np.array([check.ok_trajectory(q[np.isfinite(q[:, 0])]) for q in ep.exec_q], dtype=bool)


def com_only_verifier(robot: Robot, payload_kg: float, cfg: VerifyCfg | None = None) -> Verifier:
    """The selector's verification pass (``cfg``: its configuration) with ``payload_kg`` on each
    wrist and no hand tolerance: it fails only on the payload's CoM check."""
    com_only = dataclasses.replace(cfg or VerifyCfg(), pos_tol_m=math.inf)
    return Verifier(robot, com_only, (payload_kg, payload_kg))


def payload_samples_ok(
    verifier: Verifier, cands: Candidates, task: Task, hands: HandReferences
) -> np.ndarray:
    """(K,) samples whose verification pass by ``verifier`` (:func:`com_only_verifier`; from
    home at t0 = 0, as the Sample panel's selection) passes (about 15 ms a sample)."""
    q0 = verifier.robot.q_home
    return np.array(
        [verifier.verify(s, task, hands, 0.0, q0).passed for s in cands.strategies], dtype=bool
    )


__all__ = [
    "NO_PAYLOAD",
    "ShiftPreset",
    "ShiftState",
    "com_only_verifier",
    "payload_check",
    "payload_fan_ok",
    "payload_samples_ok",
    "shift_presets",
]
