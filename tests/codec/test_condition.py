"""The condition codec: layout, the no-preview ablation, and the hand trajectory it encodes."""

from __future__ import annotations

import numpy as np

from ambit_lab.codec import ConditionCfg, ConditionCodec, HomeFrame, hand_trajectory, window_times
from ambit_lab.oracle.episode import EpisodeResult
from ambit_lab.tasks import task_from_dict


def test_condition_has_201_numbers_in_documented_layout(
    r1_home: HomeFrame, demo_episode: EpisodeResult
) -> None:
    """192 hand DCT coefficients, the remaining duration, then the 8-D body deviation."""
    task = task_from_dict(demo_episode.meta["task"])
    body = np.arange(8) * 0.01
    c = ConditionCodec().encode(task, r1_home, 1.0, body)
    assert c.shape == (201,)
    assert c[192] == task.duration_s - 1.0
    np.testing.assert_allclose(c[193:], body)


def test_hand_block_reconstructs_the_commanded_hands(
    r1_home: HomeFrame, demo_episode: EpisodeResult
) -> None:
    """The DCT block decodes to the hand trajectory relative to the initial hand poses within
    a few millimetres (smooth minimum-jerk targets)."""
    task = task_from_dict(demo_episode.meta["task"])
    codec = ConditionCodec()
    t = window_times(task.duration_s, 0.5)
    hands = hand_trajectory(task, r1_home, t)
    rec = codec.decode_hands(codec.encode(task, r1_home, 0.5), len(t))
    assert np.abs(rec - hands).max() < 5e-3


def test_hands_start_at_zero_offset(r1_home: HomeFrame, demo_episode: EpisodeResult) -> None:
    """At t = 0 both hands sit at their initial poses: the relative trajectory starts at 0."""
    task = task_from_dict(demo_episode.meta["task"])
    np.testing.assert_allclose(hand_trajectory(task, r1_home, np.array([0.0])), 0.0, atol=1e-9)


def test_no_preview_condition_is_the_current_target_repeated(
    r1_home: HomeFrame, demo_episode: EpisodeResult
) -> None:
    """Without preview the hand block is the DCT of the target at t0 held over the window; the
    duration and body parts are unchanged."""
    task = task_from_dict(demo_episode.meta["task"])
    t0 = 1.0
    t = window_times(task.duration_s, t0)
    no_prev = ConditionCodec(ConditionCfg(preview=False))
    c = no_prev.encode(task, r1_home, t0)
    current = hand_trajectory(task, r1_home, np.array([t0]))
    np.testing.assert_allclose(
        no_prev.decode_hands(c, len(t)), np.repeat(current, len(t), axis=0), atol=1e-12
    )
    with_prev = ConditionCodec().encode(task, r1_home, t0)
    np.testing.assert_array_equal(c[192:], with_prev[192:])
    assert not np.allclose(c[:192], with_prev[:192])
