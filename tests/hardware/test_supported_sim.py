"""The supported-robot simulation: the physics the paper reports (a PD joint holding gravity
settles at tau / kp), feed-forward removes it, the support carries the weight."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from ambit_lab.hardware import (
    CommandFile,
    GateRefusedError,
    SupportedRobot,
    SupportedSimCfg,
    simulate_supported,
)
from ambit_lab.model import Robot


@pytest.fixture(scope="module")
def hold(make_bump: Callable[..., CommandFile]) -> CommandFile:
    """The home pose held for 1.5 s (arms bent in front of the torso: loaded by gravity)."""
    return make_bump({}, duration_s=1.5)


def _steady_offsets(r1: Robot, sim: SupportedRobot, cmd: CommandFile, ff: bool) -> tuple:
    log = SupportedRobot(r1, SupportedSimCfg(feedforward=ff)).run(cmd)
    tail = log.t_s > log.t_s[-1] - 0.3
    observed = (log.q_cmd_rad - log.q_rad)[tail].mean(axis=0)
    predicted = sim.gravity_torque_nm(log.q_rad[tail]).mean(axis=0) / log.kp_nm_per_rad[0]
    return observed, predicted, log


def test_steady_state_arm_offset_is_tau_over_kp(r1: Robot, hold: CommandFile) -> None:
    """At rest, each gravity-loaded arm joint's offset q_cmd - q matches tau_g / kp within 15%
    (tau_g from pinocchio at the measured pose, kp the hardware gain)."""
    sim = SupportedRobot(r1)
    observed, predicted, log = _steady_offsets(r1, sim, hold, ff=False)
    arm = [i for g in ("left_arm", "right_arm") for i in r1.index.groups[g]]
    loaded = [j for j in arm if abs(predicted[j]) > 0.005]  # > 5 mrad: well above the encoder
    assert len(loaded) >= 6
    for j in loaded:
        assert observed[j] == pytest.approx(predicted[j], rel=0.15), r1.index.joint_names[j]
    assert log.header.simulated and log.header.supported


def test_gravity_feedforward_removes_the_offset(r1: Robot, hold: CommandFile) -> None:
    """With the model's gravity torque as feed-forward the arm offsets shrink at least 5x."""
    sim = SupportedRobot(r1)
    without, _, _ = _steady_offsets(r1, sim, hold, ff=False)
    with_ff, _, log = _steady_offsets(r1, sim, hold, ff=True)
    arm = [i for g in ("left_arm", "right_arm") for i in r1.index.groups[g]]
    assert np.abs(with_ff[arm]).max() < 0.2 * np.abs(without[arm]).max()
    assert log.header.meta["feedforward"] is True


def test_support_carries_the_weight(r1: Robot, hold: CommandFile) -> None:
    """Held by the support, the ankles carry only the feet (< 1 N m) and the pelvis stays level
    (< 0.02 rad)."""
    log = SupportedRobot(r1).run(hold)
    ankle = [i for i, n in enumerate(r1.index.joint_names) if "ankle_pitch" in n]
    assert np.abs(log.tau_est_nm[:, ankle]).max() < 1.0
    tilt = 2 * np.arcsin(np.linalg.norm(log.imu_quat_wxyz[:, 1:3], axis=1))
    assert tilt.max() < 0.02


def test_simulation_gates_first(make_bump: Callable[..., CommandFile], r1: Robot) -> None:
    """A file the gate refuses is never simulated."""
    with pytest.raises(GateRefusedError, match="position"):
        simulate_supported(r1, make_bump({"left_elbow_joint": 0.7}))
