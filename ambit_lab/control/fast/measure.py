"""The simulation's per-step kinematic measurement in one compiled call."""

from __future__ import annotations

import numpy as np

from ambit_lab.control.fast.extension import check_same_model, extension, model_text
from ambit_lab.model import Robot

MEASURE_SIZE = 14  # CoM (3), hand position (2) and orientation (2) errors, feet (6), cos tilt


class FastMeasure:
    """CoM, hand errors, feet positions and the cosine of the pelvis tilt at ``q``, computed by
    pinocchio's C++ API on the extension's own model and data (what
    ``Simulation._measure`` computes with the Python bindings, to round-off)."""

    def __init__(self, robot: Robot) -> None:
        hands = [robot.frame_id(h) for h in robot.cfg.hand_frames]
        feet = [robot.frame_id(f.body) for f in robot.cfg.feet]
        self._fast = extension().Measure(model_text(robot.pin_model), hands, feet)
        check_same_model(self._fast, robot.pin_model)
        self.out = np.zeros(MEASURE_SIZE)

    def __call__(
        self, q: np.ndarray, T_world_hand: np.ndarray, quat_ref_xyzw: np.ndarray
    ) -> np.ndarray:
        """The 14 values (see ``MEASURE_SIZE``) in a buffer reused by the next call."""
        self._fast.measure(q, T_world_hand, quat_ref_xyzw, self.out)
        return self.out
