"""The home frame: body deviations of configurations, SO(3) helpers, storage."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from ambit_lab.codec import HomeFrame, log_so3, rotvec_angle_between
from ambit_lab.model import Robot
from ambit_lab.oracle.episode import EpisodeResult


def test_home_configuration_has_zero_deviation(r1: Robot, r1_home: HomeFrame) -> None:
    """The home posture is the origin of the strategy coordinates."""
    np.testing.assert_allclose(r1_home.body_deviation(r1.q_home), 0.0, atol=1e-12)


def test_executed_start_matches_the_plan(r1_home: HomeFrame, demo_episode: EpisodeResult) -> None:
    """An executed configuration converts to the strategy coordinates the plan uses: at t = 0
    the executed state is (almost) the plan's start."""
    q0 = demo_episode.exec_q[:, 0].astype(float)
    np.testing.assert_allclose(r1_home.body_deviation(q0), demo_episode.z_dev[:, 0], atol=5e-3)


def test_so3_helpers_match_scipy() -> None:
    """log_so3 and the angle between rotation vectors agree with scipy's Rotation."""
    r = Rotation.random(200, random_state=0)
    s = Rotation.random(200, random_state=1)
    np.testing.assert_allclose(log_so3(r.as_matrix()), r.as_rotvec(), atol=1e-9)
    np.testing.assert_allclose(
        rotvec_angle_between(r.as_rotvec(), s.as_rotvec()), (r * s.inv()).magnitude(), atol=1e-9
    )


def test_round_trip_through_dict(r1_home: HomeFrame) -> None:
    """Stored as plain lists, reloaded identical."""
    h = HomeFrame.from_dict(r1_home.to_dict())
    assert h.robot == "r1"
    np.testing.assert_array_equal(h.T_world_hand0, r1_home.T_world_hand0)
