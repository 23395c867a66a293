"""Waist curves: for each candidate, the path of the chest point (between the shoulder joints),
which the pelvis pose and the two waist angles move, drawn beside the pelvis curves.

The chest point is placed by exact forward kinematics of the pelvis + waist chain, vectorised
over the fan: ``p = p_pelvis + R_pelvis (t_A + R_A rot_A(q_A) (t_B + R_B rot_B(q_B) c))`` with
the waist joints' placements ``(R, t)`` and axes read from the pinocchio model (the R1: waist
roll, then waist yaw) and ``c`` the mean of the shoulder joints' placements in the last waist
joint's frame (the R1: 0.197 m above the waist yaw joint, about 0.25 m above the pelvis origin).
No per-sample pinocchio call: the fan's (K, N) samples cost a few array products.

Drawn like the pelvis curves (:class:`~ambit_lab.viz.fan.FanView`, the same colours), magnified
about the home chest point by the view's magnification.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin
import viser

from ambit_lab.model import Robot
from ambit_lab.planner.samples import BodySamples
from ambit_lab.viz.fan import FanView

_AXES = {"RX": (1.0, 0.0, 0.0), "RY": (0.0, 1.0, 0.0), "RZ": (0.0, 0.0, 1.0)}


def _axis(joint: pin.JointModel) -> np.ndarray:
    """Unit rotation axis (3,) of a revolute pinocchio joint, in its own frame."""
    name = joint.shortname().removeprefix("JointModel")
    if name in _AXES:
        return np.array(_AXES[name])
    if hasattr(joint, "axis"):  # JointModelRevoluteUnaligned
        a = np.asarray(joint.axis, dtype=float)
        return a / np.linalg.norm(a)
    raise ValueError(f"waist joint of type {joint.shortname()} is not revolute")


def _rotations(axis: np.ndarray, angle_rad: np.ndarray) -> np.ndarray:
    """Rotations (..., 3, 3) about a fixed unit ``axis`` (3,) by angles (...) [rad]."""
    K = pin.skew(axis)
    s, c = np.sin(angle_rad)[..., None, None], np.cos(angle_rad)[..., None, None]
    return np.eye(3) + s * K + (1.0 - c) * (K @ K)


class ChestKinematics:
    """The chest point of body samples by forward kinematics of the pelvis + waist chain.

    Reads only the model's constant joint placements (never ``robot.pin_data``): safe on any
    thread.

    Args:
        robot: the robot (its waist group: two revolute joints in a chain from the pelvis).
    """

    def __init__(self, robot: Robot) -> None:
        model = robot.pin_model
        names = [robot.index.joint_names[i] for i in robot.index.groups["waist"]]
        self.joint_ids = [model.getJointId(n) for n in names]
        parents = [model.parents[j] for j in self.joint_ids]
        if parents[0] != 1 or any(
            p != j for p, j in zip(parents[1:], self.joint_ids, strict=False)
        ):
            raise ValueError(f"the waist joints {names} are not a chain from the pelvis")
        self._placements = [
            (model.jointPlacements[j].rotation.copy(), model.jointPlacements[j].translation.copy())
            for j in self.joint_ids
        ]
        self._axes = [_axis(model.joints[j]) for j in self.joint_ids]
        last = self.joint_ids[-1]
        children = [j for j in range(1, model.njoints) if model.parents[j] == last]
        if not children:
            raise ValueError("no joint hangs from the last waist joint (no shoulders)")
        self.p_torso_chest_m = np.mean(
            [model.jointPlacements[j].translation for j in children], axis=0
        )  # (3,) the chest point in the last waist joint's frame [m]

    def __repr__(self) -> str:
        return f"ChestKinematics(joints={self.joint_ids}, chest={self.p_torso_chest_m.round(3)})"

    def chest_points(
        self, p_world_pelvis: np.ndarray, R_world_pelvis: np.ndarray, waist_rad: np.ndarray
    ) -> np.ndarray:
        """World chest points (..., 3) [m] of pelvis positions (..., 3) [m], rotations
        (..., 3, 3) and waist angles (..., n_waist) [rad] (the waist group's order)."""
        p = np.broadcast_to(self.p_torso_chest_m, np.shape(p_world_pelvis)).copy()
        for i in range(len(self.joint_ids) - 1, -1, -1):  # from the torso down to the pelvis
            R_place, t_place = self._placements[i]
            R_joint = _rotations(self._axes[i], np.asarray(waist_rad)[..., i])
            p = t_place + np.einsum("ij,...jk,...k->...i", R_place, R_joint, p)
        return np.asarray(p_world_pelvis) + np.einsum("...ij,...j->...i", R_world_pelvis, p)

    def fan_chest(self, samples: BodySamples) -> np.ndarray:
        """Chest paths (K, N, 3) [m] of a fan's stacked body samples."""
        return self.chest_points(*samples)


class WaistCurves:
    """The waist curves of a fan in a viser scene: one clickable tube per candidate (a
    :class:`FanView` under ``/waist``), magnified about the home chest point, shown or hidden.

    Args:
        api: the server or one client.
        robot: the robot (chest kinematics and the home pose).
    """

    def __init__(self, api: viser.ViserServer | viser.ClientHandle, robot: Robot) -> None:
        self.kinematics = ChestKinematics(robot)
        q = robot.q_home
        R_home = pin.Quaternion(q[3:7]).toRotationMatrix()  # (x, y, z, w) in pinocchio's q
        self.p_home_chest_m = self.kinematics.chest_points(
            q[:3], R_home, q[robot.index.waist_q]
        )  # (3,) [m]
        self.view = FanView(api, prefix="/waist", radius_m=0.002)
        self.visible = True
        self.magnification = 1.0
        self._p: np.ndarray | None = None  # (K, N, 3) true-scale chest paths
        self._style: tuple[np.ndarray, np.ndarray] | None = None

    def __repr__(self) -> str:
        n = 0 if self._p is None else len(self._p)
        return f"WaistCurves(curves={n}, visible={self.visible}, x{self.magnification:g})"

    @property
    def paths_m(self) -> np.ndarray | None:
        """True-scale chest paths (K, N, 3) [m] of the fan shown (None: none)."""
        return self._p

    def on_pick(self, callback: Callable[[int], None]) -> None:
        """Call ``callback(k)`` when candidate k's waist curve is clicked."""
        self.view.on_pick(callback)

    def magnify(self, p_world: np.ndarray) -> np.ndarray:
        """Points (..., 3) [m] as drawn: scaled by the magnification about the home chest."""
        return self.p_home_chest_m + self.magnification * (
            np.asarray(p_world) - self.p_home_chest_m
        )

    def show(self, samples: BodySamples) -> None:
        """Replace the curves by the chest paths of a fan's body samples."""
        self._p, self._style = self.kinematics.fan_chest(samples), None
        self._draw()

    def restyle(self, rgb: np.ndarray, opacity: np.ndarray, violating: np.ndarray | None) -> None:
        """The pelvis curves' colours (K, 3) and opacities (K,); ``violating`` (K, N) is not
        drawn again here (the pelvis curves show it in red, and a second violation mesh per
        edit cost about 20 ms of the painter's batch)."""
        del violating
        self._style = (rgb, opacity)
        if self.visible and self.view.tubes:
            self.view.restyle(rgb, opacity)

    def set_magnification(self, m: float) -> None:
        self.magnification = float(m)
        self._draw()

    def set_visible(self, visible: bool) -> None:
        self.visible = bool(visible)
        self._draw()

    def _draw(self) -> None:
        if self._p is None or not self.visible:
            self.view.clear()
            return
        self.view.show_curves(self.magnify(self._p))
        if self._style is not None:
            self.view.restyle(*self._style)


__all__ = ["ChestKinematics", "WaistCurves"]
