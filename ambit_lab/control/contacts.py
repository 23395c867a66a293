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
        foot_of_body = {model.body(f.body).id: i for i, f in enumerate(robot.cfg.feet)}
        # per geom: the foot it belongs to (0 left, 1 right) or -1
        self._foot_of_geom = np.array(
            [foot_of_body.get(int(b), -1) for b in model.geom_bodyid], dtype=int
        )
        self._body_of_geom = model.geom_bodyid.astype(int)
        self._f6 = np.zeros(6)

    def body_name(self, body: int) -> str:
        return str(self.model.body(body).name)

    def scan(self, data: mujoco.MjData) -> ContactScan:
        """Per-foot forces, robot-robot pairs and floor touches of the current contacts
        (array operations over MuJoCo's contact list; forces only for the foot contacts)."""
        f_feet = np.zeros((2, 3))
        n = data.ncon
        if n == 0:
            return ContactScan(f_feet, [], False)
        con = data.contact
        geom = con.geom[:n]  # (n, 2)
        g1_floor = geom[:, 0] == self.floor
        on_floor = g1_floor | (geom[:, 1] == self.floor)
        other = np.where(g1_floor, geom[:, 1], geom[:, 0])
        foot = self._foot_of_geom[other]
        non_foot_floor = bool(np.any(on_floor & (foot < 0)))
        idx = np.flatnonzero(on_floor & (foot >= 0))
        if len(idx):
            f_local = np.empty((len(idx), 3))
            for j, i in enumerate(idx):
                mujoco.mj_contactForce(self.model, data, int(i), self._f6)
                f_local[j] = self._f6[:3]
            frames = con.frame[idx].reshape(-1, 3, 3)
            f_world = np.einsum("kji,kj->ki", frames, f_local)  # geom1 on geom2, world axes
            sign = np.where(g1_floor[idx], 1.0, -1.0)  # the force on the foot
            np.add.at(f_feet, foot[idx], sign[:, None] * f_world)
        pairs: list[tuple[int, int, float]] = []
        robot = np.flatnonzero(~on_floor)
        if len(robot):
            deepest: dict[tuple[int, int], float] = {}
            bodies = np.sort(self._body_of_geom[geom[robot]], axis=1)
            for (a, b), dist in zip(bodies.tolist(), con.dist[robot].tolist(), strict=True):
                deepest[a, b] = max(deepest.get((a, b), -np.inf), -dist)
            pairs = [(a, b, d) for (a, b), d in deepest.items()]
        return ContactScan(f_feet, pairs, non_foot_floor)
