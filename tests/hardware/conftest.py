"""Shared fixtures of the hardware tests: small command files built without the planner."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from ambit_lab.hardware import CommandFile, RampCfg, build_command_file
from ambit_lab.model import Robot

FAST_RAMP = RampCfg(hold_s=0.1, ramp_min_s=0.3)


def bump_plan(robot: Robot, delta_rad: np.ndarray, duration_s: float) -> tuple:
    """A joint plan (t (N,), q (N, 24)) that goes from home by ``delta_rad`` (24,) and back,
    smoothly (sin of a minimum-jerk phase), at 100 Hz."""
    t = np.arange(0.0, duration_s + 1e-9, 0.01)
    s = t / duration_s
    phase = 10 * s**3 - 15 * s**4 + 6 * s**5
    q_home = robot.q_home[robot.index.pin_q]
    return t, q_home[None] + np.outer(np.sin(np.pi * phase), delta_rad)


@pytest.fixture(scope="session")
def make_bump(r1: Robot) -> Callable[..., CommandFile]:
    """Factory: a sealed command file of a bump by named joint offsets [rad]."""

    def make(offsets: dict[str, float], duration_s: float = 1.0, **kw: object) -> CommandFile:
        delta = np.zeros(len(r1.index.joint_names))
        for name, value in offsets.items():
            delta[r1.index.joint_names.index(name)] = value
        t, q = bump_plan(r1, delta, duration_s)
        return build_command_file(
            r1,
            t,
            q,
            source_episode="test",
            source_strategy="bump",
            source_kind="manual",
            control_period_s=0.01,
            ramp=FAST_RAMP,
            **kw,  # type: ignore[arg-type]
        )

    return make


@pytest.fixture(scope="session")
def arm_bump(make_bump: Callable[..., CommandFile]) -> CommandFile:
    """A file that respects every margin: both arms lift and come back in 1 s."""
    return make_bump(
        {
            "left_shoulder_pitch_joint": -0.3,
            "right_shoulder_pitch_joint": -0.3,
            "left_elbow_joint": -0.3,
            "right_elbow_joint": -0.3,
        }
    )
