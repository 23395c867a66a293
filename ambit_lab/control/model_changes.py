"""Changes to the executed model that the controller does not know about (test-time shifts),
applied to a copy of the robot's MjSpec."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import mujoco

from ambit_lab.model import Robot


@dataclass(frozen=True, kw_only=True)
class WristPayload:
    """A point mass rigidly attached at a hand frame (the palm) of the executed robot."""

    mass_kg: float
    side: Literal["left", "right", "both"] = "both"

    def __post_init__(self) -> None:
        if not (self.mass_kg > 0.0 and self.mass_kg < 20.0):
            raise ValueError(f"WristPayload.mass_kg: expected 0 < mass < 20 kg, got {self.mass_kg}")
        if self.side not in ("left", "right", "both"):
            raise ValueError(f"WristPayload.side: expected left, right or both, got {self.side!r}")

    def apply(self, robot: Robot, spec: mujoco.MjSpec) -> None:
        """Add the payload body (a 3 cm sphere of the given mass) under each chosen hand."""
        for hand in robot.cfg.hands:
            if self.side not in (hand.side, "both"):
                continue
            parent = spec.body(hand.parent)
            body = parent.add_body(name=f"payload_{hand.side}", pos=list(hand.offset_m))
            body.add_geom(
                type=mujoco.mjtGeom.mjGEOM_SPHERE,
                size=[0.03, 0, 0],
                mass=self.mass_kg,
                contype=0,
                conaffinity=0,
                rgba=[0.9, 0.6, 0.1, 1],
            )


ModelChange = WristPayload


def executed_model(robot: Robot, changes: tuple[ModelChange, ...] = ()) -> mujoco.MjModel:
    """The MuJoCo model that executes: the robot's own, or a copy with the changes applied."""
    if not changes:
        return robot.mj_model
    spec = robot.spec.copy()
    for change in changes:
        change.apply(robot, spec)
    model = spec.compile()
    model.key_qpos[model.key("home").id] = robot.qpos_home
    return model
