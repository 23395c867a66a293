"""Contact bookkeeping of one MuJoCo model: foot forces, self-collisions by body, floor touches."""

from __future__ import annotations

from typing import NamedTuple

import mujoco
import numpy as np

from ambit_lab.model import Robot


class ContactScan(NamedTuple):
    """Contacts at one instant.

    Attributes:
        f_feet_n: contact force on each foot (2, 3) [N], world axes, left then right.
        self_pairs: robot-robot contacts, one per pair of bodies: (body a, body b, deepest
            penetration [m]) with a < b (MuJoCo body ids; :meth:`ContactScanner.body_name`
            names them).
        non_foot_floor: a geom other than a foot touches the floor.
    """

    f_feet_n: np.ndarray
    self_pairs: list[tuple[int, int, float]]
    non_foot_floor: bool


class ContactScanner:
    """Which geoms are feet, floor and robot in one MuJoCo model, and a scan of ``data``."""

    def __init__(self, robot: Robot, model: mujoco.MjModel) -> None:
        self.model = model
        self.floor = model.geom("floor").id
        feet = {model.body(f.body).id for f in robot.cfg.feet}
        self.foot_of_body = {model.body(f.body).id: i for i, f in enumerate(robot.cfg.feet)}
        self.foot_geoms = {g for g in range(model.ngeom) if model.geom_bodyid[g] in feet}
        self._f6 = np.zeros(6)

    def body_name(self, body: int) -> str:
        return str(self.model.body(body).name)

    def scan(self, data: mujoco.MjData) -> ContactScan:
        """Per-foot forces, robot-robot pairs and floor touches of the current contacts."""
        f_feet = np.zeros((2, 3))
        pairs: dict[tuple[int, int], float] = {}
        non_foot_floor = False
        body_of = self.model.geom_bodyid
        for i in range(data.ncon):
            c = data.contact[i]
            g1, g2 = int(c.geom1), int(c.geom2)
            if self.floor in (g1, g2):
                other = g2 if g1 == self.floor else g1
                if other not in self.foot_geoms:
                    non_foot_floor = True
                    continue
                mujoco.mj_contactForce(self.model, data, i, self._f6)
                f_world = c.frame.reshape(3, 3).T @ self._f6[:3]  # geom1 on geom2, world axes
                sign = 1.0 if g2 == other else -1.0
                f_feet[self.foot_of_body[int(body_of[other])]] += sign * f_world
            else:
                a, b = sorted((int(body_of[g1]), int(body_of[g2])))
                pairs[a, b] = max(pairs.get((a, b), -np.inf), -float(c.dist))
        return ContactScan(f_feet, [(a, b, d) for (a, b), d in pairs.items()], non_foot_floor)
