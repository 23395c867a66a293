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
        # per geom: the foot it belongs to (0 left, 1 right) or -1; plain lists, because a scan
        # visits a handful of contacts and numpy's per-call cost dominates at that size
        self._foot_of_geom = [foot_of_body.get(int(b), -1) for b in model.geom_bodyid]
        self._body_of_geom = [int(b) for b in model.geom_bodyid]
        self._f6 = np.zeros((16, 6))  # contact wrenches, one row per foot contact

    def body_name(self, body: int) -> str:
        return str(self.model.body(body).name)

    def scan(self, data: mujoco.MjData) -> ContactScan:
        """Per-foot forces, robot-robot pairs and floor touches of the current contacts
        (forces only for the foot contacts, rotated to world axes in one product)."""
        n = data.ncon
        if n == 0:
            return ContactScan(np.zeros((2, 3)), [], False)
        con, floor, foot_of = data.contact, self.floor, self._foot_of_geom
        rows: list[int] = []
        signed_onehot: list[tuple[float, float]] = []  # (left, right) weight of each row
        pairs: dict[tuple[int, int], float] = {}
        non_foot_floor = False
        for i, (g1, g2) in enumerate(con.geom[:n].tolist()):
            if g1 == floor or g2 == floor:
                foot = foot_of[g2 if g1 == floor else g1]
                if foot < 0:
                    non_foot_floor = True
                    continue
                sign = 1.0 if g1 == floor else -1.0  # the force of geom1 on geom2, on the foot
                rows.append(i)
                signed_onehot.append((sign, 0.0) if foot == 0 else (0.0, sign))
            else:
                a, b = sorted((self._body_of_geom[g1], self._body_of_geom[g2]))
                depth = -float(con.dist[i])
                if depth > pairs.get((a, b), -np.inf):
                    pairs[a, b] = depth
        if rows:
            if len(rows) > len(self._f6):
                self._f6 = np.zeros((len(rows), 6))
            for j, i in enumerate(rows):  # written into contiguous rows of the buffer
                mujoco.mj_contactForce(self.model, data, i, self._f6[j])
            f_local = self._f6[: len(rows), :3]
            frames = con.frame[rows].reshape(-1, 3, 3)  # rows: the contact frame's axes
            f_world = np.einsum("kji,kj->ki", frames, f_local)
            f_feet = np.array(signed_onehot).T @ f_world  # (2, 3)
        else:
            f_feet = np.zeros((2, 3))
        return ContactScan(f_feet, [(a, b, d) for (a, b), d in pairs.items()], non_foot_floor)
